#!/usr/bin/env bash
# Side-by-side comparison of `tt cross` with teneva's cross/truncate and tntorch's cross on the
# same functions, grids and tolerances. Installs the peers with pip into a private venv (the
# project itself never needs Python). Usage: scripts/compare_peers.sh [--quick] [--out FILE]
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${PEER_VENV:-target/peer-venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q numpy teneva tntorch
fi
cargo build --release -p tt-cli >/dev/null
exec "$VENV/bin/python" scripts/compare_peers.py --tt target/release/tt "$@"
