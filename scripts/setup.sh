#!/usr/bin/env bash
# Installs every Debian 12 package that paxsense's build, main job and tests need.
# Idempotent and non-interactive; run as root (or with sudo available).
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git ca-certificates
  libboost1.81-dev libssl-dev openssl
  libsqlite3-dev sqlite3
  libeigen3-dev libfftw3-dev nlohmann-json3-dev catch2
  libprotobuf-dev protobuf-compiler libsystemd-dev
  clang libclang-rt-14-dev
  curl procps
  chromium
)
# Node.js and npm run the browser tests and bundle the web pages' libraries; a machine that
# already has them (any source) keeps its own.
if ! command -v node >/dev/null 2>&1; then PACKAGES+=(nodejs); fi
if ! command -v npm >/dev/null 2>&1; then PACKAGES+=(npm); fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
