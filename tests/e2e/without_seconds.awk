# The CSV of `mcsweep export` (run with -F, -v OFS=,) with its seconds column emptied: the
# episodes' wall-clock time, which two runs never share. For the shell tests that compare runs.
NR == 1 { for (i = 1; i <= NF; i++) if ($i == "seconds") s = i }
{ $s = ""; print }
