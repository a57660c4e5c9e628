#!/usr/bin/env bash
# Side-by-side comparison of `tt sample` / `tt search` with teneva's sample, sample_square and
# optima_tt on the same TTs. Installs teneva into a private venv (the project never needs
# Python). Usage: scripts/compare_ttgo_peers.sh [--quick] [--repeat N] [--out FILE]
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${PEER_VENV:-target/peer-venv}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install -q numpy teneva tntorch
fi
cargo build --release -p tt-cli >/dev/null
exec "$VENV/bin/python" scripts/compare_ttgo_peers.py --tt target/release/tt "$@"
