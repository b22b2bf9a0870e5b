#!/usr/bin/env bash
# Builds the mcsweep container image from Debian packages alone, with no image registry:
#   1. two root file systems made with mmdebstrap and imported with `podman import`:
#      localhost/mcsweep-build-base (variant essential, plus the build dependencies) and
#      localhost/mcsweep-runtime-base (variant extract: the runtime libraries only);
#   2. deploy/container/Containerfile: a build stage FROM the first, a runtime stage FROM the
#      second with the binary.
# Base images already there are kept (delete them with `podman rmi` to make them again).
# With MCSWEEP_PREBUILT=path/to/mcsweep (a binary built on Debian 12, as the README's first
# command builds it) there is no build stage: the runtime stage takes that binary, and the build
# base is not made (CI does this: the same binary was just built and tested on the host).
#
# usage: deploy/container/build.sh [IMAGE]     (default localhost/mcsweep:latest)
set -euo pipefail
image=${1:-localhost/mcsweep:latest}
root=$(cd "$(dirname "$0")/../.." && pwd)
here=$root/deploy/container
export CONTAINERS_CONF=${CONTAINERS_CONF:-$here/containers.conf}
suite=bookworm
mirror=${MCSWEEP_DEBIAN_MIRROR:-http://deb.debian.org/debian}

build_packages=(
  cmake ninja-build g++ pkg-config
  libzmq3-dev cppzmq-dev protobuf-compiler libprotobuf-dev libeigen3-dev libspdlog-dev
  libfmt-dev libsqlite3-dev libyaml-cpp-dev libcli11-dev libcpp-httplib-dev nlohmann-json3-dev
  libboost-math-dev libonnx-dev zlib1g-dev
)
# What the binary links (ldd), by package; their dependencies come with them.
runtime_packages=(
  libc6 libstdc++6 libgcc-s1 libzmq5 libprotobuf32 libspdlog1.10 libfmt9 libsqlite3-0
  libyaml-cpp0.7 libcpp-httplib0.11 libssl3 libbrotli1 zlib1g libonnx1 ca-certificates
)

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
join() { local IFS=,; echo "$*"; }

# Each base image is tagged by its package list, so a list that changes makes a new one.
tag() { echo "$suite $*" | sha256sum | cut -c1-12; }
build_base=localhost/mcsweep-build-base:$(tag "${build_packages[@]}")
runtime_base=localhost/mcsweep-runtime-base:$(tag "${runtime_packages[@]}")
prebuilt=${MCSWEEP_PREBUILT:+$(readlink -f "$MCSWEEP_PREBUILT")}
if [ -z "$prebuilt" ] && ! podman image exists "$build_base"; then
  mmdebstrap --variant=essential --include="$(join "${build_packages[@]}")" \
    "$suite" "$work/build.tar" "$mirror"
  podman import "$work/build.tar" "$build_base"
fi
if ! podman image exists "$runtime_base"; then
  mmdebstrap --variant=extract --include="$(join "${runtime_packages[@]}")" \
    "$suite" "$work/runtime.tar" "$mirror"
  podman import "$work/runtime.tar" "$runtime_base"
fi
if [ -n "$prebuilt" ]; then
  # The runtime stage alone, its context the binary.
  cp "$prebuilt" "$work/mcsweep"
  podman build -f "$here/Containerfile.prebuilt" --build-arg RUNTIME_BASE="$runtime_base" \
    -t "$image" "$work"
else
  # The dashboard's chart library is fetched from npm (pinned) into third_party/ before a build.
  [ -d "$root/third_party" ] || bash "$root/deploy/fetch-web-deps.sh"
  podman build -f "$here/Containerfile" --build-arg BUILD_BASE="$build_base" \
    --build-arg RUNTIME_BASE="$runtime_base" -t "$image" "$root"
fi
podman image ls --format '{{.Repository}}:{{.Tag}} {{.Size}}' | grep mcsweep
