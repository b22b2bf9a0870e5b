# libFuzzer targets (clang, with AddressSanitizer and UndefinedBehaviorSanitizer: the top-level
# MCSWEEP_BUILD_FUZZ option builds every library with them). tests/fuzz/run.sh runs each for a
# bounded time from its seed corpus and replays the regression corpus; docs/development.md says
# how to run them longer.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json REQUIRED)

function(mcsweep_fuzz name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  mcsweep_target_defaults(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

mcsweep_fuzz(sweep_spec_fuzz sweep_spec_fuzz.cc LIBS mcsweep::worker)
mcsweep_fuzz(checkpoint_fuzz checkpoint_fuzz.cc LIBS mcsweep::worker)
mcsweep_fuzz(model_fuzz model_fuzz.cc LIBS mcsweep::worker mcsweep::agent_view)
mcsweep_fuzz(coordinator_fuzz coordinator_fuzz.cc LIBS mcsweep::coordinator mcsweep::worker)
mcsweep_fuzz(dashboard_fuzz dashboard_fuzz.cc
  LIBS mcsweep::dashboard mcsweep::coordinator mcsweep::worker PkgConfig::HTTPLIB
       nlohmann_json::nlohmann_json)

# Writes the seed corpora from real frames, checkpoints and requests (tests/fuzz/make_seeds.sh).
add_executable(mcsweep_fuzz_seeds make_seeds.cc)
mcsweep_target_defaults(mcsweep_fuzz_seeds)
target_link_libraries(mcsweep_fuzz_seeds PRIVATE mcsweep::worker)
target_link_options(mcsweep_fuzz_seeds PRIVATE -fsanitize=fuzzer-no-link)
