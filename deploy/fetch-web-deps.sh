#!/usr/bin/env bash
# Fetches what the dashboard's page embeds that Debian does not package: uPlot (MIT), a small
# chart library, from the npm registry, pinned by version and by the registry's own integrity
# hash (sha512 of the tarball). The build embeds the files in the binary; nothing is fetched at
# run time. Safe to run again: a verified copy is kept.
set -euo pipefail
cd "$(dirname "$0")/.."

name=uplot
version=1.6.32
integrity=sha512-KIMVnG68zvu5XXUbC4LQEPnhwOxBuLyW1AHtpm6IKTXImkbLgkMy+jabjLgSLMasNuGGzQm/ep3tOkyTxpiQIw==
url="https://registry.npmjs.org/${name}/-/${name}-${version}.tgz"
dest="third_party/${name}-${version}"

if [ -f "$dest/.verified" ]; then
  echo "fetch-web-deps: ${name} ${version} already there"
  exit 0
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
curl -fsSL --retry 3 -o "$tmp/pkg.tgz" "$url"
# The registry's integrity is base64 of the sha512; coreutils alone (no Python on a bare machine).
want="$(printf '%s' "${integrity#sha512-}" | base64 -d | od -An -v -tx1 | tr -d ' \n')"
got="$(sha512sum "$tmp/pkg.tgz" | cut -d' ' -f1)"
if [ "$got" != "$want" ]; then
  echo "fetch-web-deps: ${url}: sha512 ${got}, expected ${want} (${integrity})" >&2
  exit 1
fi
mkdir -p "$tmp/x"
tar -xzf "$tmp/pkg.tgz" -C "$tmp/x" package/dist/uPlot.iife.min.js package/dist/uPlot.min.css \
  package/LICENSE
rm -rf "$dest"
mkdir -p "$dest"
cp "$tmp/x/package/dist/uPlot.iife.min.js" "$tmp/x/package/dist/uPlot.min.css" \
  "$tmp/x/package/LICENSE" "$dest/"
touch "$dest/.verified"
echo "fetch-web-deps: ${name} ${version} verified into ${dest}"
