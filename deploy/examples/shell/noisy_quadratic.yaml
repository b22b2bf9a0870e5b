# The shell program's sweep (noisy_quadratic.sh): x over a grid, three seeds each.
# Run it (from the repository's root):
#   mcsweep run deploy/examples/shell/noisy_quadratic.yaml \
#     --program quadratic="sh $PWD/deploy/examples/shell/noisy_quadratic.sh"
name: noisy-quadratic
algorithm: program
program: quadratic
episodes: 50
seeds: [1, 2, 3]
timeout: 10
parameters:
  x: [0, 1.5, 3, 4.5]
