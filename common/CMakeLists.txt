find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
# libzmq by its header and library. Its pkg-config file's cflags carry an -isystem path of a
# private dependency (mit-krb5) that CMake's PkgConfig target places differently on the first
# configure and on every later one, so each `cmake -S . -B build` after the first recompiled
# every object; zmq.h needs none of it.
find_path(ZMQ_INCLUDE_DIR zmq.h REQUIRED)
find_library(ZMQ_LIBRARY zmq REQUIRED)
add_library(mcsweep_zmq INTERFACE IMPORTED GLOBAL)
set_target_properties(mcsweep_zmq PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${ZMQ_INCLUDE_DIR}"
  INTERFACE_LINK_LIBRARIES "${ZMQ_LIBRARY}")
add_library(mcsweep_common
  distribution.cc
  episode.cc
  eta.cc
  file_system.cc
  job_status.cc
  nsga2.cc
  objective.cc
  pareto.cc
  params.cc
  records.cc
  resources.cc
  model_retention.cc
  score.cc
  sweep_expansion.cc
  sweep_identity.cc
  sweep_spec.cc
  sweep_spec_objective.cc
  sweep_spec_pbt.cc
  sweep_spec_search.cc
  sweep_spec_conditions.cc
  cmaes.cc
  text.cc
  tpe.cc
  transport.cc
  yaml_guard.cc
  wire_records.cc
  yaml_nodes.cc
  program_params.cc
)
add_library(mcsweep::common ALIAS mcsweep_common)
mcsweep_target_defaults(mcsweep_common)
target_link_libraries(mcsweep_common
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json fmt::fmt PUBLIC mcsweep::proto mcsweep_zmq)
add_subdirectory(database)
add_subdirectory(algorithms)
