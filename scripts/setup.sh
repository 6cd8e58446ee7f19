#!/usr/bin/env bash
# make setup: idempotent installation of everything ilcrig's build and tests need
# on a fresh Debian 12 machine. Each step checks first and does nothing when its
# work is already done, so a second run takes a few seconds and changes nothing.
# Usage: scripts/setup.sh [apt] [venv] [vm]   (no argument: all three, in order;
# `make test` and `make demo` run apt first, then venv and vm beside the build,
# which needs only the apt packages)
set -euo pipefail
cd "$(dirname "$0")/.."
top=$(pwd)

step() { printf 'setup: %s\n' "$*" >&2; }
# The failed step also goes to .setup-failed, which `make setup-then-build`
# prints again at the end (the build beside it would bury the line).
fail() {
  printf 'setup: FAILED at step "%s"\n' "$current" | tee "$top/.setup-failed" >&2
  exit 1
}
current=start
trap fail ERR
steps=" ${*:-apt venv vm} "
for a in $steps; do
  case $a in apt|venv|vm) ;; *) printf 'setup: unknown step "%s" (apt, venv, vm)\n' "$a" >&2; exit 2;; esac
done
want() { [[ $steps == *" $1 "* ]]; }

# ---------------------------------------------------------------- apt packages
current="apt packages"
if want apt; then
APT_PACKAGES=(
  build-essential cmake pkg-config git
  libcmocka-dev libeigen3-dev can-utils iproute2
  gcc-arm-none-eabi libnewlib-arm-none-eabi binutils-arm-none-eabi
  qemu-system-x86 qemu-system-arm busybox-static cpio kmod
  valgrind clang libclang-rt-14-dev clang-format
  python3-venv
)
missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]})); then
  step "installing apt packages: ${missing[*]}"
  SUDO=; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
fi

# ---------------------------------------------------------------- virtualenv
current="python virtualenv (.venv)"
PY=${PYTHON:-python3}
stamp_in=$(cat host/pyproject.toml host/constraints.txt | sha256sum | cut -c1-16)
if want venv && { [ ! -x .venv/bin/python ] || [ "$(cat .venv/.ilcrig-stamp 2>/dev/null)" != "$stamp_in" ]; }; then
  step "creating .venv with pinned dependencies (host/constraints.txt)"
  [ -x .venv/bin/python ] || "$PY" -m venv .venv
  .venv/bin/python -m pip install -q --upgrade pip >/dev/null
  .venv/bin/python -m pip install -q -c host/constraints.txt -e 'host[test]'
  echo "$stamp_in" > .venv/.ilcrig-stamp
fi

# ---------------------------------------------------------------- VM image for vcan
current="vcan VM image (kernel + initramfs)"
if want vm; then hil/vm/build-image >/dev/null; fi

rm -f "$top/.setup-failed"
step "ok ($(echo $steps))"
