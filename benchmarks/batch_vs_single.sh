#!/usr/bin/env bash
# CPU and wall time of three estimator runs over one dataset, as one `rgbdvio_run --batch` and
# one at a time, and whether their trajectories match (docs/estimator.md, "Several runs over one reading").
#   bash benchmarks/batch_vs_single.sh DATASET [FRAMES] [BUILD_DIR]
# DATASET: any dataset rgbdvio_run reads, e.g. one written by
#   build/bin/rgbdvio_sim --out /tmp/seq100 --duration 100 --quiet
set -euo pipefail
dataset=${1:?usage: batch_vs_single.sh DATASET [FRAMES] [BUILD_DIR]}
frames=${2:-450}
run=${3:-build}/bin/rgbdvio_run
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
runs=("--mode rgbdvio" "--mode no_depth" "--faults blank=5:6,depth_scale=0.02")
for k in "${!runs[@]}"; do echo "${runs[$k]} --out $out/batch$k.tum" >> "$out/batch.txt"; done

# user+system CPU seconds and wall seconds of a command, from GNU time.
measure() { /usr/bin/time -f "%U %S %e" -o "$out/time" "$@" > /dev/null 2>&1; awk '{printf "%.1f %.1f", $1 + $2, $3}' "$out/time"; }

read -r batch_cpu batch_wall <<< "$(measure "$run" "$dataset" --batch "$out/batch.txt" --max-frames "$frames" --quiet)"
single_cpu=0
single_wall=0
same=yes
for k in "${!runs[@]}"; do
  # shellcheck disable=SC2086  # the run's options are words
  read -r cpu wall <<< "$(measure "$run" "$dataset" ${runs[$k]} --max-frames "$frames" --quiet --out "$out/single$k.tum")"
  echo "single run $k (${runs[$k]}): $cpu s CPU, $wall s wall"
  single_cpu=$(awk -v a="$single_cpu" -v b="$cpu" 'BEGIN{print a + b}')
  single_wall=$(awk -v a="$single_wall" -v b="$wall" 'BEGIN{print a + b}')
  cmp -s "$out/batch$k.tum" "$out/single$k.tum" || same=no
done
echo "batch of ${#runs[@]} runs: $batch_cpu s CPU, $batch_wall s wall; one at a time: $single_cpu s CPU, $single_wall s wall"
echo "trajectories identical: $same"
[[ $same == yes ]]
