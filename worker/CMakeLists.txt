add_library(mcsweep_worker
  qlearning.cc
  trainer.cc
)
add_library(mcsweep::worker ALIAS mcsweep_worker)
mcsweep_target_defaults(mcsweep_worker)
target_link_libraries(mcsweep_worker PUBLIC mcsweep::common)
