#!/usr/bin/env bash
# Thesis appendix B.1 reproduced: TTGO candidates against uniform random initialization with
# the same local solver and the same number of samples N, for alpha in {0, 0.5, 0.75, 0.9}
# and N in {1, 10, 100, 1000}. Writes one JSON file per benchmark into OUT (default
# target/ttgo-b1) and prints the markdown tables. Usage: scripts/ttgo_b1.sh [OUT]
# The transforms are the thesis's (beta = 1: exp(-C^2) for Rosenbrock and the sinusoid,
# exp(-C) for Himmelblau and the mixture); BETA=auto uses the default instead (beta from the
# cost's scale), BETA=<number> another fixed scale.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-target/ttgo-b1}"
mkdir -p "$OUT"
cargo build --release -p tt-cli >/dev/null
TT=target/release/tt
BETA="${BETA:-1}"
BETA_ARGS=()
if [ "$BETA" != auto ]; then BETA_ARGS=(--beta "$BETA"); fi
run() {
  local name="$1"; shift
  echo "## $name"
  "$TT" benchmark "$@" "${BETA_ARGS[@]}" --json | tee "$OUT/$name.txt" | grep -v '^{' || true
  tail -n 1 "$OUT/$name.txt" > "$OUT/$name.json"
  echo
}
run sinusoid-2d        -f sinusoid --dim 2 --cases 10
run rosenbrock-task-4d -f rosenbrock-task --dim 4 --task-dims 2 --cases 20
run himmelblau-task-4d -f himmelblau-task --dim 4 --task-dims 2 --cases 20
run rosenbrock-task-12d -f rosenbrock-task --dim 12 --task-dims 2 --cases 10
run gmm-modes-10d      -f gmm-modes --dim 10 --cases 10
run gmm-modes-50d      -f gmm-modes --dim 50 --cases 10
