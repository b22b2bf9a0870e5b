#!/usr/bin/env bash
# Installs mcsweep's dependencies from Debian's packages.
#   bash deploy/install-deps.sh          what building and running mcsweep needs
#   bash deploy/install-deps.sh --tests  that, and what the tests and benchmarks need too
# Safe to run again: apt-get skips what is already there. Needs root or sudo.
set -euo pipefail

with_tests=0
for arg in "$@"; do
  case "$arg" in
    --tests) with_tests=1 ;;
    *) echo "install-deps: unknown option ${arg} (expected --tests)" >&2; exit 2 ;;
  esac
done

# Building and running: the compiler, the libraries the binary links, and curl for the chart
# library the dashboard embeds.
packages=(
  cmake ninja-build g++ pkg-config
  libzmq3-dev cppzmq-dev
  protobuf-compiler libprotobuf-dev
  libeigen3-dev                 # the networks' matrices and elementwise activations (no products)
  libboost-math-dev             # Student's t quantiles of the confidence intervals
  libspdlog-dev libfmt-dev
  libsqlite3-dev
  libyaml-cpp-dev
  libcli11-dev
  libcpp-httplib-dev            # the dashboard's HTTP server
  nlohmann-json3-dev
  libonnx-dev zlib1g-dev        # export-model: ONNX graphs (its protobuf definitions, its checker), npz
  curl ca-certificates          # fetch-web-deps.sh: the dashboard's chart library from npm
)
# The tests and benchmarks: real peers (Python, Chromium, Slurm, podman) and the fuzzers.
test_packages=(
  libgtest-dev libgmock-dev libbenchmark-dev
  sqlite3                       # the database read back by hand in shell tests
  clang-14 libclang-rt-14-dev libfuzzer-14-dev  # the fuzz targets (libFuzzer, ASan, UBSan)
  python3-zmq python3-protobuf python3-pandas  # the Python client (client/python) and its tests
  python3-pip python3-setuptools  # client/python installed from the checkout in its test
  python3-onnx python3-numpy    # the exported models read back in their test
  chromium                      # renders the HTML report in its test
  chromium-driver               # drives chromium in the dashboard's browser test
  iproute2                      # network namespaces in the tests
  slurm-wlm munge               # a one-node Slurm cluster in the tests (workers.sbatch)
  systemd                       # systemd-analyze checks the units in deploy/systemd/
  podman runc mmdebstrap uidmap # the container image from Debian packages, and its test
  catatonit                     # the pause process of the pods `podman kube play` makes
)
if [ "$with_tests" -eq 1 ]; then packages+=("${test_packages[@]}"); fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
else
  echo "install-deps: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  # Package lists this script fetched in the last hour (the build's install, just before the
  # tests') serve again.
  stamp=/var/lib/apt/mcsweep-install-deps.stamp
  if ! find "$stamp" -mmin -60 2>/dev/null | grep -q .; then
    $sudo apt-get update -qq
    $sudo touch "$stamp"
  fi
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The dashboard's chart library, from the npm registry (pinned, hash-checked; embedded at build).
bash "$(dirname "$0")/fetch-web-deps.sh"
