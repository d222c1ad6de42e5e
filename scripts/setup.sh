#!/usr/bin/env bash
# One-step set-up of a fresh Debian 12 machine for foothold (run as root or with sudo):
# system packages, LCM's multicast route on loopback, and the Python virtualenv the
# interop tests and benchmarks use. Idempotent.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

as_root() { if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi; }

packages=(
  build-essential pkg-config
  liblcm-dev liblcm-bin liblcm-java libglib2.0-dev
  libbullet-dev
  libclang-dev clang
  default-jdk-headless libjchart2d-java
  python3 python3-venv python3-dev
  iproute2 procps util-linux
  fonts-dejavu-core libfontconfig1-dev
  hyperfine
)

echo "setup: installing system packages"
as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null

# LCM's advice for one-machine use: keep its multicast group on loopback, so no test,
# benchmark or demo traffic leaves this host (all URLs also use ttl=0).
echo "setup: routing 239.255.0.0/16 to loopback"
as_root ip link set lo multicast on
if ! ip route show | grep -q '^239\.255\.0\.0/16 dev lo'; then
  as_root ip route add 239.255.0.0/16 dev lo
fi

# Fragmented LCM messages (terrain maps, long plans) arrive as bursts of 64 kB datagrams;
# the lcm crate asks for an 8 MiB receive buffer, which the kernel caps at rmem_max.
as_root sysctl -q -w net.core.rmem_max=8388608 || echo "setup: could not raise net.core.rmem_max (large messages have less margin)"

if [ -x "$here/scripts/python-env.sh" ] || [ -f "$here/scripts/python-env.sh" ]; then
  echo "setup: python virtualenv in $here/.venv"
  bash "$here/scripts/python-env.sh"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found: install Rust with rustup (https://rustup.rs) first" >&2
  exit 1
fi
echo "setup: done"
