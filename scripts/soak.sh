#!/usr/bin/env bash
# Soak test of the real-time target under its control API (issue 9; docs/testing.md, "Soak").
#
#   scripts/soak.sh DURATION [OPTIONS]     # DURATION: seconds, or 2m, 1h
#   scripts/soak.sh 2m --out out/soak      # what CI runs
#   HYDROHIL=target/debug/hydrohil scripts/soak.sh 60
#
# `hydrohil serve scenarios/fig9-hil.toml --api` with `hydrohil controller pd` over UDP,
# 50 WebSocket subscribers, a recorder and a driver (parameters, faults, junk datagrams,
# reconnects), sampled every 10 s into OUT/soak.csv and OUT/soak.png (default out/soak);
# the checks and the options: scripts/soak.py --help. Prints `soak: 1 passed, 0 failed`
# (or each failing check and `soak: 0 passed, 1 failed`) and exits non-zero on failure.
# Needs python3 and matplotlib (installed here with pip if missing); root (or CAP_NET_RAW)
# lets the junk reach the decoder spoofed from the controller's address.
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 1 ] || { echo "usage: scripts/soak.sh DURATION [scripts/soak.py options]" >&2; exit 2; }
BIN=${HYDROHIL:-target/release/hydrohil}
if [ ! -x "$BIN" ]; then
  cargo build --release -p hydrohil
fi
if ! python3 -c 'import matplotlib' 2>/dev/null; then
  python3 -m pip install --quiet --disable-pip-version-check matplotlib \
    || python3 -m pip install --quiet --disable-pip-version-check --break-system-packages matplotlib
fi
exec python3 scripts/soak.py "$@" --hydrohil "$BIN"
