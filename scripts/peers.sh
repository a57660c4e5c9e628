#!/usr/bin/env bash
# Runs one of the peer comparisons (scripts/SCRIPT.py) against a release build of `tt`, with
# the peers (numpy, teneva, tntorch) installed by pip into a private venv, so that the project
# itself never needs Python. PEER_VENV chooses the venv (default target/peer-venv).
# Usage: scripts/peers.sh SCRIPT.py [ARGS...]
set -euo pipefail
cd "$(dirname "$0")/.."
script="$1"; shift
VENV="${PEER_VENV:-target/peer-venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q numpy teneva tntorch
fi
cargo build --release -p tt-cli >/dev/null
exec "$VENV/bin/python" "scripts/$script" --tt target/release/tt "$@"
