#!/usr/bin/env bash
# TTPI on planar pushing (thesis 5.4.1): success from 100 random starts (uniform over the whole
# state domain, 2000 steps) after 0, 10, 20 and 30 iterations, the training resumed from the
# checkpoint between evaluations. Writes OUT/push.ttm (+ push.value.ttm) and OUT/*.json and
# prints one line per stage. Usage: scripts/ttpi_pushing.sh [OUT] (default target/ttpi-pushing).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT="${1:-target/ttpi-pushing}"
mkdir -p "$OUT"
cargo build --release -p tt-cli >/dev/null
TT=target/release/tt
for it in 0 10 20 30; do
  resume=()
  if [ "$it" -gt 0 ]; then resume=(--resume); fi
  "$TT" ttpi train --system pushing --iterations "$it" --test-starts 0 --seed 0 \
        --output "$OUT/push.ttm" "${resume[@]}" --json | tail -1 > "$OUT/train-$it.json"
  "$TT" ttpi eval --policy "$OUT/push.ttm" --starts 100 --seed 1 --json | tail -1 > "$OUT/eval-$it.json"
  python3 - "$OUT/train-$it.json" "$OUT/eval-$it.json" <<'PY'
import json, sys
t = json.load(open(sys.argv[1])); e = json.load(open(sys.argv[2]))
eff = e["mean_path_efficiency"]
print(f"iterations {t['iterations']:2d}: training {t['seconds']:6.1f} s, success {100*e['success_rate']:5.1f}%, "
      f"path efficiency {'-' if eff is None else f'{eff:.3f}'}, mean return {e['mean_return']:.0f}, "
      f"act {1e6*e['seconds_per_step']:.1f} us/step, V ranks {t['value_ranks']}, A ranks {t['advantage_ranks']}")
PY
done
