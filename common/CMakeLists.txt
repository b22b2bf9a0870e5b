find_package(yaml-cpp REQUIRED)
add_library(mcsweep_common
  params.cc
  sweep_spec.cc
  text.cc
)
add_library(mcsweep::common ALIAS mcsweep_common)
mcsweep_target_defaults(mcsweep_common)
target_link_libraries(mcsweep_common PRIVATE yaml-cpp)
