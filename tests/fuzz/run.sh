#!/usr/bin/env bash
# Runs each fuzz target for SECONDS from its seed corpus (tests/fuzz/corpus/TARGET, copied, so
# the run's finds stay out of the tree), two at a time, then replays the regression corpus
# (tests/fuzz/regressions/TARGET: every input that ever crashed one). Exit 1 on any finding;
# a crashing input is left in ARTIFACTS (default: a temporary directory, named on stderr).
# Usage: tests/fuzz/run.sh FUZZ_BUILD_DIR [SECONDS] [ARTIFACTS]
set -uo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$1"
seconds="${2:-60}"
artifacts="${3:-$(mktemp -d)}"
mkdir -p "$artifacts"
targets=(sweep_spec checkpoint coordinator dashboard model)
# Findings are crashes, sanitizer reports, timeouts (10 s an input) and over 2 GiB of memory;
# for a model, any one allocation over 64 MiB (an input of at most 4 KiB claiming a network its
# bytes do not hold).
limits() {
  if [ "$1" = model ]; then echo "-rss_limit_mb=2048 -malloc_limit_mb=64"
  else echo "-rss_limit_mb=2048 -malloc_limit_mb=2048"; fi
}
options=(-max_total_time="$seconds" -timeout=10 -print_final_stats=1)
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=0:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

run_one() {
  local t="$1" work
  work="$(mktemp -d)"
  cp -r "$here/corpus/$t/." "$work/"
  # shellcheck disable=SC2046
  "$build/tests/fuzz/${t}_fuzz" "${options[@]}" $(limits "$t") -artifact_prefix="$artifacts/$t-" "$work" \
    > "$artifacts/$t.log" 2>&1
  local rc=$?
  local execs
  execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$artifacts/$t.log" | grep -o '[0-9]*$')"
  echo "fuzz $t: ${seconds} s, ${execs:-?} inputs, corpus $(ls "$work" | wc -l) files, exit $rc"
  rm -rf "$work"
  return $rc
}

failed=0
for ((i = 0; i < ${#targets[@]}; i += 2)); do
  pids=()
  for t in "${targets[@]:i:2}"; do
    run_one "$t" &
    pids+=($!)
  done
  for p in "${pids[@]}"; do wait "$p" || failed=1; done
done
for t in "${targets[@]}"; do
  if [ -d "$here/regressions/$t" ] && [ -n "$(ls -A "$here/regressions/$t")" ]; then
    # shellcheck disable=SC2046
    if ! "$build/tests/fuzz/${t}_fuzz" $(limits "$t") "$here/regressions/$t/"* > "$artifacts/$t-regressions.log" 2>&1; then
      echo "fuzz $t: a regression input crashes again (see $artifacts/$t-regressions.log)"
      failed=1
    else
      echo "fuzz $t: $(ls "$here/regressions/$t" | wc -l) regression inputs replayed"
    fi
  fi
done
if [ "$failed" -ne 0 ]; then
  echo "fuzzing found something: inputs and logs in $artifacts" >&2
  for t in "${targets[@]}"; do tail -n 40 "$artifacts/$t.log" 2>/dev/null | grep -E "ERROR|SUMMARY|Test unit written|runtime error" >&2; done
fi
exit "$failed"
