#!/usr/bin/env bash
# Installs granlab's build dependencies from Debian 12's registry when any is missing.
# Used by the README's two commands and by .ci/run; safe to run again.
set -euo pipefail
pkgs=(build-essential cmake libeigen3-dev libhdf5-dev catch2 nlohmann-json3-dev libcli11-dev gnuplot-nox libnlopt-cxx-dev voro++-dev libbenchmark-dev python3 libopenmpi-dev openmpi-bin)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
