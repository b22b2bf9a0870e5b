add_library(mcsweep_client
  episode_csv.cc
  progress.cc
  report.cc
  results_format.cc
  rollout_command.cc
  service_commands.cc
  stats.cc
  svg_plot.cc
  train_command.cc
)
add_library(mcsweep::client ALIAS mcsweep_client)
mcsweep_target_defaults(mcsweep_client)
find_package(fmt REQUIRED)
target_link_libraries(mcsweep_client PUBLIC mcsweep::coordinator mcsweep::worker mcsweep::common
  PRIVATE fmt::fmt)

find_package(CLI11 CONFIG REQUIRED)
add_executable(mcsweep main.cc)
mcsweep_target_defaults(mcsweep)
target_link_libraries(mcsweep PRIVATE mcsweep::client)
find_package(spdlog REQUIRED)
target_link_libraries(mcsweep PRIVATE CLI11::CLI11 spdlog::spdlog)
