#!/usr/bin/env bash
# Runs one mcsweep worker per allocated node, each using the CPUs Slurm gives it, against a coordinator
# that runs elsewhere:  sbatch --nodes=4 deploy/slurm/workers.sbatch tcp://coordinator-host:5555
#SBATCH --job-name=mcsweep-workers
#SBATCH --ntasks-per-node=1
#SBATCH --exclusive
#SBATCH --time=04:00:00
set -euo pipefail
endpoint=${1:?usage: sbatch workers.sbatch tcp://HOST:PORT}
srun --kill-on-bad-exit=0 mcsweep worker --connect "$endpoint"
