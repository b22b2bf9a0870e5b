find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# What acts: a trained agent's model (model.h), the networks it and the trainers run (mlp.h,
# their products in kernels/) and the checkpoint format they are saved in. No trainer: the
# query side's views (a report's maps, the dashboard's agent page) link this alone.
add_library(mcsweep_agent
  checkpoint.cc
  kernels/avx2.cc
  kernels/avx512.cc
  kernels/dispatch.cc
  kernels/sse2.cc
  mlp.cc
  model.cc
  models/actor_critic.cc
  models/program_artifact.cc
  models/qnetwork.cc
  models/qtable.cc
)
add_library(mcsweep::agent ALIAS mcsweep_agent)
mcsweep_target_defaults(mcsweep_agent)
target_link_libraries(mcsweep_agent PUBLIC mcsweep::common mcsweep::algorithms Eigen3::Eigen
  PRIVATE fmt::fmt)
# Eigen's fast-math shortcuts (approximate reciprocals and square roots whose last bits differ
# between CPU vendors) are off, so results replay on any x86-64 machine.
target_compile_definitions(mcsweep_agent PUBLIC EIGEN_FAST_MATH=0)

# The trainers, a user's program's run, and the worker loop.
add_library(mcsweep_worker
  a2c.cc
  child_process.cc
  dqn.cc
  param_schedule.cc
  program_protocol.cc
  program_run.cc
  worker_loop_programs.cc
  qlearning.cc
  replay_buffer.cc
  trainer.cc
  worker_loop.cc
)
add_library(mcsweep::worker ALIAS mcsweep_worker)
mcsweep_target_defaults(mcsweep_worker)
target_link_libraries(mcsweep_worker PUBLIC mcsweep::agent
  PRIVATE fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json)
# The kernels' wider builds: each unit's code runs only after dispatch.cc has checked the CPU.
# No FMA on any of them (it rounds once where a multiply and an add round twice).
set_source_files_properties(kernels/avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mno-fma;-Wno-psabi")
set_source_files_properties(kernels/avx512.cc PROPERTIES COMPILE_OPTIONS "-mavx512f;-mno-fma;-Wno-psabi")
# Each kernel unit defines the macros gemm_impl.h is built with: a unit of its own, never batched
# with other files (the wider ones are not, having flags of their own).
set_source_files_properties(kernels/sse2.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
