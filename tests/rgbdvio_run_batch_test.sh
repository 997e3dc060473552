#!/usr/bin/env bash
# rgbdvio_run --batch: two runs over one in-memory simulation write the same trajectories as the
# same runs made one at a time, and a batch line with a program-wide option is refused with
# the file and line named.
set -euo pipefail
run=$1
dir=$2
mkdir -p "$dir"
# No wall-clock cap on a solve: under load the cap would stop two runs at different iterations.
seq=(sim:handheld_loop --sim-duration 4 --sim-seed 2 --quiet --set max_solver_time_s=1000)
cat > "$dir/batch.txt" <<LINES
# the full mode, then no_depth with a frame burst
--out $dir/a.tum --json $dir/a.json
--mode no_depth --faults drop=1.5:2 --out $dir/b.tum
LINES
"$run" "${seq[@]}" --batch "$dir/batch.txt" > "$dir/batch.log"
"$run" "${seq[@]}" --out "$dir/a1.tum" > /dev/null
"$run" "${seq[@]}" --mode no_depth --faults drop=1.5:2 --out "$dir/b1.tum" > /dev/null
cmp "$dir/a.tum" "$dir/a1.tum"
cmp "$dir/b.tum" "$dir/b1.tum"
test "$(wc -l < "$dir/a.tum")" -gt 50
grep -q '"batch_runs": 2' "$dir/a.json"
test "$(grep -c '^run ' "$dir/batch.log")" -eq 2
echo "--out $dir/c.tum --gt x.tum" > "$dir/bad.txt"
if "$run" "${seq[@]}" --batch "$dir/bad.txt" 2> "$dir/bad.err"; then
  echo "a batch line with --gt was accepted" >&2
  exit 1
fi
grep -q "bad.txt:1: '--gt' is not an option of one run" "$dir/bad.err"
echo "batch runs match the single runs"
