#!/usr/bin/env bash
# CI for issue 6: installs what the firmware comparison needs, then runs compare.sh.
# The whole nominal recording is compared (about 25 s of QEMU on these machines); set
# FW_MAX_CYCLES=N (>= 5000) to compare only the first N minor cycles.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

if ! rustup target list --installed | grep -qx thumbv7em-none-eabihf; then
    rustup target add thumbv7em-none-eabihf
fi

missing=()
command -v qemu-system-arm >/dev/null || missing+=(qemu-system-arm)
if ! command -v llvm-size >/dev/null && ! command -v arm-none-eabi-size >/dev/null; then
    missing+=(binutils-arm-none-eabi)
elif ! command -v llvm-nm >/dev/null && ! command -v arm-none-eabi-nm >/dev/null; then
    missing+=(binutils-arm-none-eabi)
fi
if [[ ${#missing[@]} -gt 0 ]]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update
    apt-get install -y --no-install-recommends "${missing[@]}"
fi

exec "$here/compare.sh"
