#!/usr/bin/env bash
# Installs srwave's build and test dependencies from Debian 12 packages.
# Idempotent: installs only what is missing, and is quiet when everything is there.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libcgal-dev libeigen3-dev libtbb-dev libgmp-dev libmpfr-dev
  libcli11-dev libfmt-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcgal-demo
  gnuplot-nox
  libdraco-dev
  libjemalloc-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
