#!/usr/bin/env bash
# Installs, on a fresh Debian 12 machine (as root), what the ROS 2 tests need
# beyond Rust: a Python 3.11 with venv and headers (for the rosidl build of
# msg/), a C/C++ toolchain, and iproute2 + unshare for the private network
# namespace. Installs only what is missing; does nothing on a prepared machine.
set -euo pipefail
need=()
py="$(command -v python3.11 || command -v python3 || true)"
if [[ -z "$py" ]] || ! "$py" -c 'import venv, ensurepip' 2>/dev/null; then need+=(python3-venv); fi
if [[ -z "$py" ]] || [[ ! -f "$("$py" -c 'import sysconfig; print(sysconfig.get_paths()["include"])' 2>/dev/null)/Python.h" ]]; then
  need+=(python3-dev)
fi
command -v c++ >/dev/null && command -v make >/dev/null || need+=(build-essential)
command -v ip >/dev/null || need+=(iproute2)
command -v unshare >/dev/null || need+=(util-linux)
if ((${#need[@]})); then
  echo "ros_ci_deps: installing ${need[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}"
fi
