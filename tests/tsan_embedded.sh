#!/usr/bin/env bash
# ThreadSanitizer over the embedded run, where the coordinator, the worker's I/O thread and its
# trainer threads share one process: builds mcsweep with -fsanitize=thread in build-tsan/ and
# runs the embedded-run tests of build/ (the plain build; built here when missing) against it
# (MCSWEEP_TEST_BINARY): what runs instrumented is mcsweep, not the test's own process. A race
# makes mcsweep stop at its first report with a non-zero exit, which fails them.
# tests/tsan.supp says what is suppressed and why (only ZeroMQ's own handover of message
# buffers).
set -euo pipefail
cd "$(dirname "$0")/.."
# GCC 12's -Wmaybe-uninitialized misfires on std::variant moves once -fsanitize=thread changes
# its inlining (common/program_params.cc's ParamValue, never read uninitialised); the other
# builds keep the warning.
cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS=-fsanitize=thread -Wno-maybe-uninitialized" \
  -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=thread \
  -DMCSWEEP_BUILD_TESTS=OFF -DMCSWEEP_BUILD_BENCH=OFF > /dev/null
cmake --build build-tsan -j2 --target mcsweep
[ -x build/tests/e2e_test ] || { cmake -S . -B build -G Ninja -DMCSWEEP_BUILD_TESTS=ON > /dev/null &&
  cmake --build build -j2 --target e2e_test; }
# The README's tutorial (27 jobs of 2,000 episodes) takes many minutes under TSan and runs no
# path the other embedded runs do not: left out here, run in the plain suite.
MCSWEEP_TEST_BINARY=$PWD/build-tsan/client/mcsweep \
TSAN_OPTIONS="halt_on_error=1 suppressions=$PWD/tests/tsan.supp" \
  build/tests/e2e_test \
  --gtest_filter='EmbeddedRunTest.*:-EmbeddedRunTest.TheReadmeTutorialPrintsWhatTheReadmeShows'
