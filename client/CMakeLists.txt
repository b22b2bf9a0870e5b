add_subdirectory(report)
add_subdirectory(dashboard)

find_package(fmt REQUIRED)
add_library(mcsweep_client
  command_util.cc
  dashboard_command.cc
  embedded.cc
  episode_csv.cc
  progress.cc
  query_commands.cc
  report_command.cc
  results_format.cc
  rollout_command.cc
  run_command.cc
  server_commands.cc
  source.cc
  train_command.cc
)
add_library(mcsweep::client ALIAS mcsweep_client)
mcsweep_target_defaults(mcsweep_client)
target_link_libraries(mcsweep_client
  PUBLIC mcsweep::coordinator mcsweep::worker mcsweep::report mcsweep::dashboard mcsweep::common
  PRIVATE fmt::fmt)

find_package(CLI11 CONFIG REQUIRED)
add_executable(mcsweep main.cc)
mcsweep_target_defaults(mcsweep)
target_link_libraries(mcsweep PRIVATE mcsweep::client)
find_package(spdlog REQUIRED)
target_link_libraries(mcsweep PRIVATE CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(mcsweep PRIVATE MCSWEEP_VERSION="${PROJECT_VERSION}")
