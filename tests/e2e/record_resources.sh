#!/bin/sh
# A program of the resources test: it records what it was given (its job line's resources, its
# environment's CUDA_VISIBLE_DEVICES, MCSWEEP_CPUS and OMP_NUM_THREADS, the cores the kernel lets
# it run on) and when it ran, in LOGDIR/job-ID.txt, then reports its episodes a little apart so
# that jobs that may run at once do.
#   rec=sh tests/e2e/record_resources.sh LOGDIR
logdir=$1
read -r job
field() { printf '%s\n' "$job" | sed -n "s/.*\"$1\": *\(-\{0,1\}[0-9.eE+-]*\).*/\1/p"; }
id=$(field job_id)
episodes=$(field episodes)
out="$logdir/job-$id.txt"
{
  echo "start $(date +%s.%N)"
  echo "gpus ${CUDA_VISIBLE_DEVICES-unset}"
  echo "cores $(sed -n 's/^Cpus_allowed_list:[[:space:]]*//p' /proc/self/status)"
  echo "mcsweep_cpus ${MCSWEEP_CPUS-unset}"
  echo "omp ${OMP_NUM_THREADS-unset}"
  echo "line $job"
} > "$out.tmp"
i=0
while [ "$i" -lt "$episodes" ]; do
  sleep 0.1
  printf '{"episode": %d, "reward": %d, "steps": 1}\n' "$i" "$i"
  i=$((i + 1))
done
echo "end $(date +%s.%N)" >> "$out.tmp"
mv "$out.tmp" "$out"
