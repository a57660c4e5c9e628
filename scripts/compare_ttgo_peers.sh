#!/usr/bin/env bash
# Side-by-side comparison of `tt sample` / `tt search` with teneva's sample, sample_square and
# optima_tt on the same TTs (see scripts/peers.sh for the set-up).
# Usage: scripts/compare_ttgo_peers.sh [--quick] [--repeat N] [--out FILE]
exec "$(dirname "$0")/peers.sh" compare_ttgo_peers.py "$@"
