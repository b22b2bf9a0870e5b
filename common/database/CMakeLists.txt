# The results database's file and its read model: what the query commands, the report and the
# dashboard read through, and what the coordinator's store writes beside.
find_package(SQLite3 REQUIRED)
find_package(fmt REQUIRED)
add_library(mcsweep_database
  database_file.cc
  results_reader.cc
  lineage_reader.cc
  objective_sql.cc
  episode_blocks.cc
)
add_library(mcsweep::database ALIAS mcsweep_database)
mcsweep_target_defaults(mcsweep_database)
target_link_libraries(mcsweep_database
  PUBLIC mcsweep::common SQLite::SQLite3 PRIVATE fmt::fmt)
