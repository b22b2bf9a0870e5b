# The one binary, mcsweep, and its commands by role. The views (report/, dashboard/) and the
# query side (query/) read a database or a coordinator and link no coordinator code and no
# trainer (what they need of an algorithm is common/algorithms/'s data; a model is
# worker/'s mcsweep_agent): only the commands that start a coordinator (service/: coordinator,
# worker, run) link the coordinator, and only they, one run's (tools/: train, verify) and the
# agents' (agents/: evaluate, play, export-model) link the trainers. CheckNoTrainer() below
# holds the query side to that.
add_subdirectory(report)
add_subdirectory(dashboard)

find_package(fmt REQUIRED)

# What every command shares: option checks, error exits, the progress line.
add_library(mcsweep_client_base
  command_util.cc
  output_cells.cc
  progress.cc
)
mcsweep_target_defaults(mcsweep_client_base)
target_link_libraries(mcsweep_client_base
  PUBLIC mcsweep::algorithms mcsweep::common PRIVATE fmt::fmt)

# The query side: submit, status, watch, cancel, results, export, report, dashboard.
add_library(mcsweep_client_query
  query/best_command.cc
  query/config_format.cc
  query/dashboard_command.cc
  query/episode_export.cc
  query/lineage.cc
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
  PUBLIC mcsweep_client_base mcsweep::database mcsweep::worker PRIVATE fmt::fmt)

# An agent's episode and maps drawn on a page (agent_view/agent_view.js, compiled in): for play and
# the dashboard's job page.
find_package(nlohmann_json REQUIRED)
set(AGENT_ASSETS_CC "${CMAKE_CURRENT_BINARY_DIR}/agent_assets.cc")
add_custom_command(
  OUTPUT "${AGENT_ASSETS_CC}"
  COMMAND ${CMAKE_COMMAND} -DOUT=${AGENT_ASSETS_CC} -DHEADER=client/agent_view/agent_view.h
          "-DINPUTS=AgentViewJs=${CMAKE_CURRENT_SOURCE_DIR}/agent_view/agent_view.js;PlayPageTemplate=${CMAKE_CURRENT_SOURCE_DIR}/agent_view/play_page.html"
          -P "${CMAKE_CURRENT_SOURCE_DIR}/dashboard/embed.cmake"
  DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/dashboard/embed.cmake"
          "${CMAKE_CURRENT_SOURCE_DIR}/agent_view/agent_view.js"
          "${CMAKE_CURRENT_SOURCE_DIR}/agent_view/play_page.html"
  COMMENT "Embedding the agent view"
  VERBATIM)
add_library(mcsweep_agent_view
  agent_view/agent_run.cc agent_view/agent_view.cc agent_view/job_model.cc "${AGENT_ASSETS_CC}")
add_library(mcsweep::agent_view ALIAS mcsweep_agent_view)
mcsweep_target_defaults(mcsweep_agent_view)
target_link_libraries(mcsweep_agent_view
  PUBLIC mcsweep::agent mcsweep::algorithms mcsweep::database
  PRIVATE nlohmann_json::nlohmann_json fmt::fmt)

# A sweep's stored agents: evaluate, play, export-model (ONNX through Debian's libonnx-dev: its
# protobuf messages and its checker).
find_package(Protobuf REQUIRED)  # for ONNX's targets, which name protobuf::libprotobuf
find_package(ONNX REQUIRED)
find_package(ZLIB REQUIRED)
add_library(mcsweep_client_agents
  agents/agent_source.cc
  agents/evaluation_store.cc
  agents/evaluate_command.cc
  agents/export_model_command.cc
  agents/model_export.cc
  agents/play_command.cc
  agents/trained_model_size.cc
)
mcsweep_target_defaults(mcsweep_client_agents)
target_link_libraries(mcsweep_client_agents
  PUBLIC mcsweep_client_query mcsweep::database mcsweep::agent_view mcsweep::worker
  PRIVATE onnx onnx_proto ZLIB::ZLIB fmt::fmt)

# The service's roles: coordinator, worker, keygen, and the embedded run of them all.
add_library(mcsweep_client_service
  service/embedded.cc
  service/model_check.cc
  service/ask_command.cc
  service/run_command.cc
  service/service_commands.cc
  service/worker_offer.cc
)
mcsweep_target_defaults(mcsweep_client_service)
find_package(spdlog REQUIRED)
target_link_libraries(mcsweep_client_service
  PUBLIC mcsweep_client_query mcsweep_client_agents mcsweep::coordinator mcsweep::worker
  PRIVATE spdlog::spdlog fmt::fmt)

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

# The query side links no trainer: every library mcsweep_client_query reaches, directly or
# through others, is walked, and configuring fails when mcsweep_worker is among them.
function(mcsweep_reached_libraries target out)
  set(seen "")
  set(todo "${target}")
  while(todo)
    list(POP_FRONT todo t)
    if(TARGET "${t}")
      get_target_property(aliased "${t}" ALIASED_TARGET)
      if(aliased)
        set(t "${aliased}")
      endif()
    endif()
    if(t IN_LIST seen OR NOT TARGET "${t}")
      continue()
    endif()
    list(APPEND seen "${t}")
    get_target_property(type "${t}" TYPE)
    set(deps "")
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(direct "${t}" LINK_LIBRARIES)
      if(direct)
        list(APPEND deps ${direct})
      endif()
    endif()
    get_target_property(interface "${t}" INTERFACE_LINK_LIBRARIES)
    if(interface)
      list(APPEND deps ${interface})
    endif()
    list(APPEND todo ${deps})
  endwhile()
  set(${out} "${seen}" PARENT_SCOPE)
endfunction()
foreach(query_side mcsweep_client_query mcsweep_client_base mcsweep_report mcsweep_dashboard
                   mcsweep_agent_view)
  mcsweep_reached_libraries(${query_side} reached)
  if(mcsweep_worker IN_LIST reached OR mcsweep_coordinator IN_LIST reached)
    message(FATAL_ERROR "${query_side} links the trainers or the coordinator: ${reached}")
  endif()
endforeach()
