#!/bin/sh
# A program of one's own in POSIX shell and awk, to show that the contract (docs/programs.md) is
# lines of JSON and nothing of any language: it reads the job from the first line of its stdin
# and reports one episode a line, each reward -(x - 3)^2 plus noise drawn from the job's seed,
# better as `x` nears 3, with two metrics: the noise and the distance from 3. It keeps no
# checkpoint: a job whose worker is lost runs again from episode 0, and mcsweep checks that
# every stored episode comes again, equal.
#   mcsweep run deploy/examples/shell/noisy_quadratic.yaml \
#     --program quadratic="sh $PWD/deploy/examples/shell/noisy_quadratic.sh"
read -r job
# The numbers of the job's line, by key (the worker writes them; no JSON tool is needed here).
field() { printf '%s\n' "$job" | sed -n "s/.*\"$1\": *\(-\{0,1\}[0-9.eE+-]*\).*/\1/p"; }
seed=$(field seed)
episodes=$(field episodes)
x=$(field x)
awk -v seed="$seed" -v episodes="$episodes" -v x="$x" 'BEGIN {
  srand(seed + 1)
  for (i = 0; i < episodes; i++) {
    noise = rand() - 0.5
    distance = x > 3 ? x - 3 : 3 - x
    printf "{\"episode\": %d, \"reward\": %.17g, \"steps\": 1, \"metrics\": {\"noise\": %.17g, \"distance\": %.17g}}\n", i, -(x - 3) ^ 2 + noise, noise, distance
    fflush()
  }
}'
