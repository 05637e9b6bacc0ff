#!/usr/bin/env bash
# Installs what uampc needs from Debian 12 packages, when it is missing. Safe to run
# twice: packages already installed are left alone and apt is not touched at all.
set -euo pipefail

packages=(
  cmake ninja-build g++ git pkg-config
  libeigen3-dev libyaml-cpp-dev libcli11-dev libfmt-dev
  liburdfdom-dev liburdfdom-headers-dev libtinyxml-dev libssl-dev
  catch2 liborocos-kdl-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy python3-mpmath python3-cvxopt parallel time
  slurm-wlm munge
  libmujoco-dev pybind11-dev python3-dev python3-pytest python3-pandas
  python3-yaml python3-markdown python3-pil chromium
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all packages present"
  exit 0
fi

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  sudo=(sudo)
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
