# The one binary, mcsweep, and its commands by role. The views (report/, dashboard/) and the
# query side (query/) read a database or a coordinator and link no coordinator code; only the
# commands that start a coordinator (service/: coordinator, worker, run) do.
add_subdirectory(report)
add_subdirectory(dashboard)

find_package(fmt REQUIRED)

# What every command shares: option checks, error exits, the progress line.
add_library(mcsweep_client_base
  command_util.cc
  progress.cc
)
mcsweep_target_defaults(mcsweep_client_base)
target_link_libraries(mcsweep_client_base PUBLIC mcsweep::worker mcsweep::common PRIVATE fmt::fmt)

# The query side: submit, status, watch, cancel, results, export, report, dashboard.
add_library(mcsweep_client_query
  query/best_command.cc
  query/config_format.cc
  query/dashboard_command.cc
  query/episode_export.cc
  query/lineage.cc
  query/output_cells.cc
  query/ranking.cc
  query/query_commands.cc
  query/replay_command.cc
  query/report_command.cc
  query/results_format.cc
  query/results_sort.cc
  query/score_bounds.cc
  query/source.cc
)
mcsweep_target_defaults(mcsweep_client_query)
target_link_libraries(mcsweep_client_query
  PUBLIC mcsweep_client_base mcsweep::database mcsweep::report mcsweep::dashboard
         mcsweep_agent_view
  PRIVATE fmt::fmt)

# One run: train, rollout (no database), verify (a stored job run again).
add_library(mcsweep_client_tools
  tools/episode_csv.cc
  tools/rollout_command.cc
  tools/train_command.cc
  tools/verify_command.cc
)
mcsweep_target_defaults(mcsweep_client_tools)
target_link_libraries(mcsweep_client_tools
  PUBLIC mcsweep_client_base mcsweep::database PRIVATE fmt::fmt)

# An agent's episode and maps drawn on a page (agents/agent_view.js, compiled in): for play and
# the dashboard's job page.
find_package(nlohmann_json REQUIRED)
set(AGENT_ASSETS_CC "${CMAKE_CURRENT_BINARY_DIR}/agent_assets.cc")
add_custom_command(
  OUTPUT "${AGENT_ASSETS_CC}"
  COMMAND ${CMAKE_COMMAND} -DOUT=${AGENT_ASSETS_CC} -DHEADER=client/agents/agent_view.h
          "-DINPUTS=AgentViewJs=${CMAKE_CURRENT_SOURCE_DIR}/agents/agent_view.js;PlayPageTemplate=${CMAKE_CURRENT_SOURCE_DIR}/agents/play_page.html"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/dashboard/embed.cmake"
  DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/dashboard/embed.cmake"
          "${CMAKE_CURRENT_SOURCE_DIR}/agents/agent_view.js"
          "${CMAKE_CURRENT_SOURCE_DIR}/agents/play_page.html"
  COMMENT "Embedding the agent view"
  VERBATIM)
add_library(mcsweep_agent_view agents/agent_view.cc agents/job_model.cc "${AGENT_ASSETS_CC}")
add_library(mcsweep::agent_view ALIAS mcsweep_agent_view)
mcsweep_target_defaults(mcsweep_agent_view)
target_link_libraries(mcsweep_agent_view
  PUBLIC mcsweep::worker mcsweep::database PRIVATE nlohmann_json::nlohmann_json fmt::fmt)

# A sweep's stored agents: evaluate, play, export-model (ONNX through Debian's libonnx-dev: its
# protobuf messages and its checker).
find_package(Protobuf REQUIRED)  # for ONNX's targets, which name protobuf::libprotobuf
find_package(ONNX REQUIRED)
find_package(ZLIB REQUIRED)
add_library(mcsweep_client_agents
  agents/agent_source.cc
  agents/evaluate_command.cc
  agents/export_model_command.cc
  agents/model_export.cc
  agents/play_command.cc
)
mcsweep_target_defaults(mcsweep_client_agents)
target_link_libraries(mcsweep_client_agents
  PUBLIC mcsweep_client_query mcsweep::database mcsweep::agent_view
  PRIVATE onnx onnx_proto ZLIB::ZLIB fmt::fmt)

# The service's roles: coordinator, worker, keygen, and the embedded run of them all.
add_library(mcsweep_client_service
  service/embedded.cc
  service/run_command.cc
  service/service_commands.cc
)
mcsweep_target_defaults(mcsweep_client_service)
find_package(spdlog REQUIRED)
target_link_libraries(mcsweep_client_service
  PUBLIC mcsweep_client_query mcsweep::coordinator PRIVATE spdlog::spdlog fmt::fmt)

add_library(mcsweep_client INTERFACE)
add_library(mcsweep::client ALIAS mcsweep_client)
target_link_libraries(mcsweep_client
  INTERFACE mcsweep_client_service mcsweep_client_query mcsweep_client_agents mcsweep_client_tools
            mcsweep_client_base)

find_package(CLI11 CONFIG REQUIRED)
add_executable(mcsweep main.cc)
mcsweep_target_defaults(mcsweep)
target_link_libraries(mcsweep PRIVATE mcsweep::client)
target_link_libraries(mcsweep PRIVATE CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(mcsweep PRIVATE MCSWEEP_VERSION="${PROJECT_VERSION}")
