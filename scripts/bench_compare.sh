#!/usr/bin/env bash
# Before/after benchmark comparison: runs each criterion bench in an older checkout BASE and in
# this one, one after the other (so both see the same machine load), and prints one markdown
# table of medians with the ratio after/before.
#
# Usage: scripts/bench_compare.sh BASE_CHECKOUT [OUT]
#   BASE_CHECKOUT  a worktree of the older commit, e.g. `git worktree add ../base <rev>`
#   OUT            where the raw outputs go (default target/bench-compare)
# Benches whose names differ between the two commits appear with one side empty.
# BENCH_ARGS (default "--warm-up-time 1 --measurement-time 3") go to criterion; TABLE_ONLY=1
# prints the table of the outputs already in OUT without running anything.
set -euo pipefail
cd "$(dirname "$0")/.."
BASE="$(cd "${1:?usage: scripts/bench_compare.sh BASE_CHECKOUT [OUT]}" && pwd)"
OUT="${2:-target/bench-compare}"
mkdir -p "$OUT"
read -r -a ARGS <<< "${BENCH_ARGS:---warm-up-time 1 --measurement-time 3}"
BENCHES=("tensortrain tt" "tensortrain cross" "tensortrain sample" "tensortrain ttgo" "tt-robotics ergodic")
for b in "${BENCHES[@]}"; do
  [ -n "${TABLE_ONLY:-}" ] && break
  read -r pkg bench <<< "$b"
  for side in before after; do
    dir=.
    if [ "$side" = before ]; then dir="$BASE"; fi
    echo "== $bench ($side: $(git -C "$dir" rev-parse --short HEAD))" >&2
    (cd "$dir" && cargo bench -q -p "$pkg" --bench "$bench" -- --output-format bencher "${ARGS[@]}" 2>/dev/null) \
      | grep '^test ' > "$OUT/$bench.$side.txt" || true
  done
done
python3 - "$OUT" "${BENCHES[@]}" <<'EOF'
import re, sys
out, benches = sys.argv[1], [b.split()[1] for b in sys.argv[2:]]
pat = re.compile(r"^test (\S+) \.\.\. bench:\s+([\d,]+) ns/iter")
def read(path):
    try:
        rows = {}
        for line in open(path):
            m = pat.match(line)
            if m:
                rows[m.group(1)] = int(m.group(2).replace(",", ""))
        return rows
    except FileNotFoundError:
        return {}
def fmt(ns):
    if ns is None:
        return "-"
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns} ns"
print("| bench | before | after | after/before |")
print("| --- | --- | --- | --- |")
for b in benches:
    before, after = read(f"{out}/{b}.before.txt"), read(f"{out}/{b}.after.txt")
    for name in list(before) + [n for n in after if n not in before]:
        x, y = before.get(name), after.get(name)
        ratio = f"{y / x:.2f}" if x and y else "-"
        print(f"| {b}/{name} | {fmt(x)} | {fmt(y)} | {ratio} |")
EOF
