find_package(SQLite3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
add_library(mcsweep_coordinator
  coordinator.cc
  ask_tell.cc
  fleet.cc
  query_service.cc
  sweep_planner.cc
  worker_messages.cc
  episode_validation.cc
  job_table.cc
  pbt.cc
  scheduler.cc
  search_history.cc
  store.cc
  store_checkpoints.cc
  store_pbt.cc
  store_search.cc
  store_schema.cc
  wal_checkpointer.cc
)
add_library(mcsweep::coordinator ALIAS mcsweep_coordinator)
mcsweep_target_defaults(mcsweep_coordinator)
target_link_libraries(mcsweep_coordinator
  PUBLIC mcsweep::common mcsweep::database mcsweep::proto SQLite::SQLite3 PRIVATE spdlog::spdlog fmt::fmt)
