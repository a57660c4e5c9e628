#!/usr/bin/env bash
# Side-by-side comparison of `tt cross` with teneva's cross/truncate and tntorch's cross on the
# same functions, grids and tolerances (see scripts/peers.sh for the set-up).
# Usage: scripts/compare_peers.sh [--quick] [--repeat N] [--threads N] [--out FILE]
exec "$(dirname "$0")/peers.sh" compare_peers.py "$@"
