#!/usr/bin/env bash
# rgbdvio_run --states: one row per written pose, in the columns of EuRoC's state ground truth
# (t_ns, p, q(w,x,y,z), v, b_g, b_a) plus status and keyframe; its stamps and positions are the
# TUM trajectory's, its gyro bias at the end is within half the simulated bias of it, and a
# --batch line writes the same file.
set -euo pipefail
run=$1
sim=$2
dir=$3
mkdir -p "$dir"
"$sim" --builtin handheld_loop --duration 8 --seed 2 --quiet --out "$dir/seq"
# No wall-clock cap on a solve: under load the cap would stop two runs at different iterations.
opts=(--quiet --no-gt --set max_solver_time_s=1000)
"$run" "$dir/seq" "${opts[@]}" --out "$dir/a.tum" --states "$dir/a.csv"
head -1 "$dir/a.csv" | grep -q '^#t_ns,p_x,p_y,p_z,q_w,q_x,q_y,q_z,v_x,v_y,v_z,bg_x,bg_y,bg_z,ba_x,ba_y,ba_z,status,keyframe$'
poses=$(grep -vc '^#' "$dir/a.tum")
rows=$(grep -vc '^#' "$dir/a.csv")
test "$poses" -gt 100
test "$rows" -eq "$poses"
# Row by row: TUM t[s] x y z qx qy qz qw beside the state row (27 fields together).
paste -d' ' <(grep -v '^#' "$dir/a.tum") <(grep -v '^#' "$dir/a.csv" | tr ',' ' ') | awk '
  function abs(x) { return x < 0 ? -x : x }
  NF != 27 { print "row " NR ": " NF " fields"; bad = 1; exit }
  abs($1 - $9 * 1e-9) > 1e-6 || abs($2 - $10) > 1e-6 || abs($3 - $11) > 1e-6 || abs($4 - $12) > 1e-6 ||
  abs(abs($8) - abs($13)) > 1e-6 { print "row " NR " differs from the TUM pose"; bad = 1; exit }
  $27 == 1 { kf++ }
  END { if (bad) exit 1; if (kf < 5) { print "only " kf + 0 " keyframes flagged"; exit 1 } }'
# Gyro bias (columns 12-14 here, 12-14 of the ground truth's b_w too) of the last estimate
# against the simulated one at the end.
truth=$(tail -1 "$dir/seq/state_groundtruth_estimate0/data.csv")
est=$(tail -1 "$dir/a.csv")
awk -v t="$truth" -v e="$est" 'BEGIN { split(t, a, ","); split(e, b, ",");
  err = 0; ref = 0; for (k = 12; k <= 14; ++k) { err += (b[k] - a[k])^2; ref += a[k]^2 }
  printf "gyro bias error %.5f rad/s, bias %.5f rad/s\n", sqrt(err), sqrt(ref);
  if (!(err < 0.25 * ref)) exit 1 }'
echo "--out $dir/b.tum --states $dir/b.csv" > "$dir/batch.txt"
"$run" "$dir/seq" "${opts[@]}" --batch "$dir/batch.txt" > /dev/null
cmp "$dir/a.csv" "$dir/b.csv"
rm -rf "$dir/seq"
echo "states match the trajectory"
