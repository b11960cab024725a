#!/usr/bin/env bash
# Installs the Debian packages optcon needs, only those that are missing.
# Used by `make bench`, `make test` and CI. Works as root or through sudo.
set -euo pipefail

# chromium and a font: the headless-browser test of the HTML reports.
PACKAGES=(build-essential pkg-config libclang-dev coinor-libipopt-dev libnlopt-dev libsuitesparse-dev chromium fonts-dejavu-core)

missing=()
for p in "${PACKAGES[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done

if [[ $(id -u) -eq 0 ]]; then
    SUDO=()
else
    SUDO=(sudo)
fi

if ((${#missing[@]})); then
    echo "installing missing Debian packages: ${missing[*]}"
    if ((${#SUDO[@]})) && ! command -v sudo >/dev/null; then
        echo "error: not root and no sudo; install as root: apt-get install ${missing[*]}" >&2
        exit 1
    fi
    export DEBIAN_FRONTEND=noninteractive
    "${SUDO[@]}" apt-get update -qq
    "${SUDO[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if ! command -v cargo >/dev/null; then
    echo "error: cargo not found. optcon needs a Rust toolchain >= 1.85 (rustup's stable)." >&2
    exit 1
fi

# The bench's CasADi peer (`bench --peer casadi`, tested by the suite):
# Python's casadi and numpy from PyPI. python3 and its pip come with
# Debian's python3-pip where the machine has no Python of its own.
if ! command -v python3 >/dev/null || ! python3 -m pip --version >/dev/null 2>&1; then
    echo "installing Debian's python3-pip for the CasADi peer"
    export DEBIAN_FRONTEND=noninteractive
    "${SUDO[@]}" apt-get update -qq
    "${SUDO[@]}" apt-get install -y -qq --no-install-recommends python3-pip
fi
bash "$(dirname "$0")/../crates/bench/peer/install.sh"
