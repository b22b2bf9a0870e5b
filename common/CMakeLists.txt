add_library(mcsweep_common
  params.cc
  text.cc
)
add_library(mcsweep::common ALIAS mcsweep_common)
mcsweep_target_defaults(mcsweep_common)
