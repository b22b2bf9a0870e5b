#!/usr/bin/env bash
# One mcsweep worker per allocated node, against a coordinator that runs elsewhere. Each worker
# offers what Slurm gives its node: its CPUs (SLURM_CPUS_ON_NODE, pinned: each job to cores of
# its own) and its GPUs (SLURM_JOB_GPUS, from --gres=gpu:N), and leaves once it has had no job
# for MCSWEEP_EXIT_WHEN_IDLE seconds (default 120), so the allocation ends when the sweeps do:
#
#   sbatch --nodes=4 --gres=gpu:4 deploy/slurm/workers.sbatch tcp://coordinator-host:5555 [worker options]
#
# Worker options (CURVE keys, say) follow the endpoint; one of --threads, --cpus, --cpu-set or
# --gpus among them takes the place of what Slurm says. `mcsweep` must be on every node's PATH,
# or MCSWEEP must name it at a path every node has (a shared file system).
#SBATCH --job-name=mcsweep-workers
#SBATCH --ntasks-per-node=1
#SBATCH --exclusive
#SBATCH --time=04:00:00
set -euo pipefail
endpoint=${1:?usage: sbatch workers.sbatch tcp://HOST:PORT [worker options]}
shift
offer=()
given=" $* "
if [[ $given != *" --threads "* && $given != *" --cpus "* && $given != *" --cpu-set "* &&
      -n ${SLURM_CPUS_ON_NODE:-} ]]; then
  offer+=(--cpus "$SLURM_CPUS_ON_NODE")
fi
if [[ $given != *" --gpus "* && -n ${SLURM_JOB_GPUS:-} ]]; then
  offer+=(--gpus "$SLURM_JOB_GPUS")
fi
srun --kill-on-bad-exit=0 "${MCSWEEP:-mcsweep}" worker --connect "$endpoint" \
  --exit-when-idle "${MCSWEEP_EXIT_WHEN_IDLE:-120}" "${offer[@]}" "$@"
