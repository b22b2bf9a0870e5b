# The built-in algorithms as data (their configs, parameters, costs and environments' constants):
# what the query side needs of an algorithm, with no trainer code (worker/ links this too).
add_library(mcsweep_algorithms
  a2c_params.cc
  dqn_params.cc
  job_cost.cc
  qlearning_params.cc
  registry.cc
)
add_library(mcsweep::algorithms ALIAS mcsweep_algorithms)
mcsweep_target_defaults(mcsweep_algorithms)
target_link_libraries(mcsweep_algorithms PUBLIC mcsweep::common PRIVATE fmt::fmt)
