find_package(benchmark REQUIRED)
add_executable(mcsweep_bench env_bench.cc)
mcsweep_target_defaults(mcsweep_bench)
target_link_libraries(mcsweep_bench PRIVATE mcsweep::worker benchmark::benchmark)

add_executable(mcsweep_trainer_bench trainer_bench.cc)
mcsweep_target_defaults(mcsweep_trainer_bench)
target_link_libraries(mcsweep_trainer_bench PRIVATE mcsweep::worker benchmark::benchmark)

add_executable(mcsweep_service_bench service_bench.cc)
mcsweep_target_defaults(mcsweep_service_bench)
find_package(spdlog REQUIRED)
target_link_libraries(mcsweep_service_bench PRIVATE mcsweep::coordinator mcsweep::worker
  benchmark::benchmark spdlog::spdlog)

# Not a timing: the hypervolume of the fronts the searches for several objectives find
# (docs/search.md), beside tests/bench/optuna_zdt.py's of Optuna's samplers.
add_executable(mcsweep_search_quality search_quality.cc)
mcsweep_target_defaults(mcsweep_search_quality)
target_link_libraries(mcsweep_search_quality PRIVATE mcsweep::common)

# Not a timing: the regret of the searches for one objective on known functions (docs/search.md),
# beside deploy/search/optuna_single.py's of Optuna's samplers.
add_executable(mcsweep_single_quality single_objective_quality.cc)
mcsweep_target_defaults(mcsweep_single_quality)
target_link_libraries(mcsweep_single_quality PRIVATE mcsweep::common)

# One coordinator at a million jobs: submit, status and results (docs/performance.md).
add_executable(mcsweep_scale_bench scale_bench.cc)
mcsweep_target_defaults(mcsweep_scale_bench)
target_link_libraries(mcsweep_scale_bench PRIVATE mcsweep::coordinator mcsweep_client_query
  mcsweep::worker benchmark::benchmark spdlog::spdlog)
target_compile_definitions(mcsweep_scale_bench PRIVATE
  MCSWEEP_FLEET_SIM="$<TARGET_FILE:mcsweep_fleet_sim>")
add_dependencies(mcsweep_scale_bench mcsweep_fleet_sim)
