# The report: a sweep's records in, one self-contained HTML page out. No I/O of its own.
find_package(fmt REQUIRED)
add_library(mcsweep_report
  layout.cc
  lineage_plot.cc
  parallel.cc
  plots.cc
  report.cc
  runs.cc
  importance.cc
  stats.cc
  svg_plot.cc
)
add_library(mcsweep::report ALIAS mcsweep_report)
mcsweep_target_defaults(mcsweep_report)
target_link_libraries(mcsweep_report PUBLIC mcsweep::common PRIVATE fmt::fmt)
