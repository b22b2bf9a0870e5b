# The dashboard: an HTTP server (Debian's cpp-httplib) over a results database, read-only, and
# its page (page.html) with uPlot embedded (fetched and verified by deploy/fetch-web-deps.sh).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json REQUIRED)

set(UPLOT_DIR "${PROJECT_SOURCE_DIR}/third_party/uplot-1.6.32")
if(NOT EXISTS "${UPLOT_DIR}/.verified")
  message(FATAL_ERROR "${UPLOT_DIR} is missing: run deploy/install-deps.sh (or "
                      "deploy/fetch-web-deps.sh), which fetches the dashboard's chart library")
endif()
set(UPLOT_FILES "${UPLOT_DIR}/uPlot.iife.min.js" "${UPLOT_DIR}/uPlot.min.css" "${UPLOT_DIR}/LICENSE")
set(ASSETS_CC "${CMAKE_CURRENT_BINARY_DIR}/assets.cc")
add_custom_command(
  OUTPUT "${ASSETS_CC}"
  COMMAND ${CMAKE_COMMAND} -DOUT=${ASSETS_CC}
          "-DINPUTS=DashboardPage=${CMAKE_CURRENT_SOURCE_DIR}/page.html;JobPage=${CMAKE_CURRENT_SOURCE_DIR}/job_page.html;UPlotJs=${UPLOT_DIR}/uPlot.iife.min.js;UPlotCss=${UPLOT_DIR}/uPlot.min.css;UPlotLicense=${UPLOT_DIR}/LICENSE"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake"
  DEPENDS ${UPLOT_FILES} "${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake"
          "${CMAKE_CURRENT_SOURCE_DIR}/page.html" "${CMAKE_CURRENT_SOURCE_DIR}/job_page.html"
  COMMENT "Embedding uPlot in the dashboard"
  VERBATIM)

add_library(mcsweep_dashboard
  bounded_server.cc
  dashboard.cc
  "${ASSETS_CC}"
)
add_library(mcsweep::dashboard ALIAS mcsweep_dashboard)
mcsweep_target_defaults(mcsweep_dashboard)
target_link_libraries(mcsweep_dashboard
  PUBLIC mcsweep::common
  PRIVATE mcsweep::database mcsweep::report mcsweep::algorithms mcsweep_agent_view PkgConfig::HTTPLIB
          nlohmann_json::nlohmann_json)
