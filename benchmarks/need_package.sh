#!/usr/bin/env bash
# benchmarks/need_package.sh -- installs Debian package NAME (apt-get) when the command
# COMMAND is not found: the side-by-side scripts' other codes (yade, liggghts).
# How: bash benchmarks/need_package.sh COMMAND NAME
set -euo pipefail
command -v "$1" >/dev/null && exit 0
sudo_cmd=""
[ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
$sudo_cmd apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "$2"
