#!/usr/bin/env bash
# Writes the fuzz seed corpora into tests/fuzz/corpus/ (committed): the frames, checkpoints and
# requests mcsweep_fuzz_seeds makes, and the shipped sweep files.
# Usage: tests/fuzz/make_seeds.sh FUZZ_BUILD_DIR
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$1"
rm -rf "$here/corpus"
"$build/tests/fuzz/mcsweep_fuzz_seeds" "$here/corpus"
mkdir -p "$here/corpus/sweep_spec"
cp "$here/../../deploy/sweeps/"*.yaml "$here/corpus/sweep_spec/"
printf 'name: q\nalgorithm: qlearning\nepisodes: 10\nparameters: &p\n  alpha: [0.1, 0.2]\n' \
  > "$here/corpus/sweep_spec/anchor.yaml"
