find_package(yaml-cpp REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
add_library(mcsweep_common
  distribution.cc
  eta.cc
  job_status.cc
  params.cc
  records.cc
  score.cc
  sweep_expansion.cc
  sweep_identity.cc
  sweep_spec.cc
  sweep_spec_pbt.cc
  text.cc
  tpe.cc
  transport.cc
  yaml_guard.cc
  yaml_nodes.cc
  program_params.cc
)
add_library(mcsweep::common ALIAS mcsweep_common)
mcsweep_target_defaults(mcsweep_common)
target_link_libraries(mcsweep_common
  PRIVATE yaml-cpp nlohmann_json::nlohmann_json fmt::fmt PUBLIC mcsweep::proto PkgConfig::ZMQ)
add_subdirectory(database)
