# The dashboard: an HTTP server (Debian's cpp-httplib) over a results database, read-only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json REQUIRED)
add_library(mcsweep_dashboard
  dashboard.cc
  page.cc
)
add_library(mcsweep::dashboard ALIAS mcsweep_dashboard)
mcsweep_target_defaults(mcsweep_dashboard)
target_link_libraries(mcsweep_dashboard
  PUBLIC mcsweep::common
  PRIVATE mcsweep::coordinator PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)
