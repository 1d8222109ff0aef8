#!/usr/bin/env bash
# Installs pcid's build and test dependencies from Debian 12 packages. Idempotent: packages that are
# already installed are left alone, and apt-get is only called when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config clang-format
  libceres-dev libeigen3-dev libboost-dev libboost-program-options-dev
  libsqlite3-dev sqlite3 libgtest-dev libgmock-dev libbenchmark-dev
  libblosc-dev nlohmann-json3-dev libtomlplusplus-dev
  chromium
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
