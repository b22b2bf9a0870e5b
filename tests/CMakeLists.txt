# Simulated workers in one process, for the fleet test (e2e/fleet_test.cc) and the fleet
# benchmarks (bench/scale_bench.cc).
if(MCSWEEP_BUILD_TESTS OR MCSWEEP_BUILD_BENCH)
  add_executable(mcsweep_fleet_sim e2e/fleet_sim.cc)
  mcsweep_target_defaults(mcsweep_fleet_sim)
  target_link_libraries(mcsweep_fleet_sim PRIVATE mcsweep::common)
endif()

if(MCSWEEP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)

  # mcsweep_test(name source... LIBS lib... LABEL unit|e2e [TIMEOUT seconds]): one GoogleTest
  # binary, its tests discovered by ctest with the label and a timeout each. `unit` is for
  # in-process tests (a program the code under test runs, such as a shell, is allowed; the
  # mcsweep binary is not): `ctest -L unit` runs the fast ones. Test code is compiled at -O1: it
  # runs little of its own, and the libraries it tests keep their own flags.
  function(mcsweep_test name)
    cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "LIBS" ${ARGN})
    if(NOT ARG_TIMEOUT)
      if(ARG_LABEL STREQUAL "unit")
        set(ARG_TIMEOUT 60)
      else()
        set(ARG_TIMEOUT 240)
      endif()
    endif()
    add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
    mcsweep_target_defaults(${name})
    target_compile_options(${name} PRIVATE -O1)
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      MCSWEEP_BINARY="$<TARGET_FILE:mcsweep>"
      MCSWEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30
      PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT})
  endfunction()

  mcsweep_test(common_test
    common/params_test.cc
    common/records_test.cc
    common/rng_test.cc
    common/eta_test.cc
    common/file_system_test.cc
    common/job_status_test.cc
    common/pareto_test.cc
    common/model_retention_test.cc
    common/score_test.cc
    common/sweep_spec_test.cc
    common/conditions_test.cc
    common/cmaes_test.cc
    common/pbt_spec_test.cc
    common/status_test.cc
    common/text_test.cc
    common/tpe_test.cc
    common/transport_test.cc
    LIBS mcsweep::common LABEL unit)
  mcsweep_test(worker_test
    worker/a2c_test.cc
    worker/checkpoint_test.cc
    worker/param_schedule_test.cc
    worker/child_process_test.cc
    worker/dqn_test.cc
    worker/kernels_lanes16.cc
    worker/kernels_test.cc
    worker/mlp_test.cc
    worker/model_test.cc
    worker/mountain_car_test.cc
    worker/param_binding_test.cc
    worker/program_protocol_test.cc
    worker/program_run_test.cc
    worker/qlearning_test.cc
    worker/replay_buffer_test.cc
    worker/trainer_test.cc
    worker/worker_loop_test.cc
    LIBS mcsweep::worker LABEL unit)
  set_source_files_properties(worker/kernels_lanes16.cc PROPERTIES COMPILE_OPTIONS "-Wno-psabi")
  mcsweep_test(coordinator_test
    coordinator/coordinator_test.cc
    coordinator/episode_blocks_test.cc
    coordinator/episode_validation_test.cc
    coordinator/fleet_test.cc
    coordinator/job_lifecycle_test.cc
    coordinator/pbt_test.cc
    coordinator/query_service_test.cc
    coordinator/scheduler_test.cc
    coordinator/store_test.cc
    coordinator/sweep_planner_test.cc
    LIBS mcsweep::coordinator LABEL unit)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
  mcsweep_test(client_test
    client/episode_csv_test.cc
    client/lineage_test.cc
    client/results_format_test.cc
    client/shipped_sweeps_test.cc
    LIBS mcsweep::client LABEL unit)
  # The commands through the built binary: its options and exit codes, the progress line on a
  # terminal, the dashboard over a database a run wrote, scores against a run's.
  mcsweep_test(cli_test
    client/cli_test.cc
    client/dashboard_test.cc
    client/progress_test.cc
    client/score_agreement_test.cc
    LIBS mcsweep::client PkgConfig::HTTPLIB LABEL e2e)
  add_dependencies(cli_test mcsweep)
  mcsweep_test(report_test
    client/report/report_test.cc
    client/report/importance_test.cc
    client/report/lineage_plot_test.cc
    client/report/stats_test.cc
    client/report/svg_plot_test.cc
    LIBS mcsweep::report LABEL unit)
  mcsweep_test(e2e_test
    e2e/agents_test.cc
    e2e/curve_test.cc
    e2e/ask_tell_test.cc
    e2e/extend_test.cc
    e2e/search_extras_test.cc
    e2e/fault_test.cc
    e2e/fleet_test.cc
    e2e/model_breach_test.cc
    e2e/netns_test.cc
    e2e/program_breach_test.cc
    e2e/program_test.cc
    e2e/resources_test.cc
    e2e/scale_test.cc
    e2e/slurm_test.cc
    e2e/report_test.cc
    e2e/pbt_test.cc
    e2e/scheduler_test.cc
    e2e/service_test.cc
    LIBS mcsweep::client PkgConfig::HTTPLIB LABEL e2e)
  add_dependencies(e2e_test mcsweep)
  add_dependencies(e2e_test mcsweep_fleet_sim)
  target_compile_definitions(e2e_test PRIVATE
    MCSWEEP_FLEET_SIM="$<TARGET_FILE:mcsweep_fleet_sim>")
  add_test(NAME PythonClientTest.SubmitsAndQueriesOverTheWireProtocol
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/python_client_test.sh
      $<TARGET_FILE:mcsweep> ${PROJECT_SOURCE_DIR})
  set_tests_properties(PythonClientTest.SubmitsAndQueriesOverTheWireProtocol PROPERTIES TIMEOUT 120
    LABELS e2e)
  add_test(NAME PythonPackageTest.SubmitsAProgramsSweepAndReadsItAsDataFrames
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e/python_package_test.py
      $<TARGET_FILE:mcsweep> ${PROJECT_SOURCE_DIR})
  set_tests_properties(PythonPackageTest.SubmitsAProgramsSweepAndReadsItAsDataFrames PROPERTIES
    TIMEOUT 120 LABELS e2e)
  add_test(NAME HeldoutCheckTest.TrainsOnTheHeldOutSeedsAndPrintsTheirFigures
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/heldout_check_test.sh
      $<TARGET_FILE:mcsweep> ${PROJECT_SOURCE_DIR})
  set_tests_properties(HeldoutCheckTest.TrainsOnTheHeldOutSeedsAndPrintsTheirFigures PROPERTIES
    TIMEOUT 120 LABELS e2e)
  add_test(NAME SystemdUnitsTest.VerifyCleanAndExposureAtMostFive
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/systemd_units_test.sh
      $<TARGET_FILE:mcsweep> ${PROJECT_SOURCE_DIR})
  set_tests_properties(SystemdUnitsTest.VerifyCleanAndExposureAtMostFive PROPERTIES
    TIMEOUT 120 SKIP_RETURN_CODE 77 LABELS e2e)
  add_test(NAME DashboardBrowserTest.ChromiumWatchesALiveSweep
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e/dashboard_browser_test.py
      $<TARGET_FILE:mcsweep>)
  set_tests_properties(DashboardBrowserTest.ChromiumWatchesALiveSweep PROPERTIES TIMEOUT 180
    LABELS browser)
  add_test(NAME ExportModelTest.OnnxAndNpzActAsPlayDoes
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e/export_model_test.py
      $<TARGET_FILE:mcsweep>)
  set_tests_properties(ExportModelTest.OnnxAndNpzActAsPlayDoes PROPERTIES TIMEOUT 300
    LABELS e2e)
  add_test(NAME AgentPageBrowserTest.ChromiumPlaysAStoredAgent
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/e2e/agent_page_browser_test.py
      $<TARGET_FILE:mcsweep>)
  set_tests_properties(AgentPageBrowserTest.ChromiumPlaysAStoredAgent PROPERTIES TIMEOUT 180
    LABELS browser)
  # Function lengths, status words outside their one mapping, and the layers' includes.
  add_test(NAME CodeShapeTest.NoLongFunctionNoStatusWordNoLayerCrossed
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/lint/code_shape.py ${PROJECT_SOURCE_DIR}
      --self-test)
  set_tests_properties(CodeShapeTest.NoLongFunctionNoStatusWordNoLayerCrossed PROPERTIES
    TIMEOUT 60 LABELS unit)
endif()

if(MCSWEEP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
