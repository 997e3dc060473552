#!/usr/bin/env bash
# The benchmark workflow's dry run (snakemake -n) plans a 3-seed x 2-profile sweep over the
# suite's sequences into an empty cache: every sequence simulated once per seed and profile,
# every mode and fault run on each, one report and one check per seed and profile, the gravity
# of each real trajectory once, the side profile's sequences and modes once per seed; the CI subset run one job per run (batch=0) has the expected
# runs; and a profile that is not in profile_files is refused.
#   benchmark_workflow_dry_run_test.sh SNAKEMAKE SOURCE_DIR BUILD_DIR
set -euo pipefail
snakemake=$1
src=$2
build=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
shared=${RGBDVIO_SHARED_DIR:-$src/../shared}
gt=$shared/data/vcu-rvi/groundtruth

vcu=0; peers=0; fault_seqs=1  # handheld_loop is built in
lab_simple1=0
if [[ -d $gt ]]; then
  for f in "$gt"/*.tum; do
    vcu=$((vcu + 1))
    [[ -f $shared/data/vcu-rvi/peers/vins-mono/$(basename "$f" .tum).csv ]] && peers=$((peers + 1))
  done
  [[ -f $gt/lab_simple1.tum ]] && { fault_seqs=2; lab_simple1=1; }
fi
n=$((vcu + 3))  # and the three built-in trajectories

plan() {  # job counts of a dry run: "rule count" lines
  "$snakemake" -s "$src/benchmarks/Snakefile" --cores 2 -n -p "$@" > "$tmp/plan.txt" 2>&1 || {
    cat "$tmp/plan.txt"; exit 1; }
  awk '/^Job stats:/{s=1; next} s && /^[a-z_]+ +[0-9]+/{print $1, $2} s && /^total/{exit}' "$tmp/plan.txt"
}
expect() {  # expect RULE COUNT (in $counts)
  got=$(awk -v r="$1" '$1 == r {print $2}' <<< "$counts")
  if [[ "${got:-0}" != "$2" ]]; then
    echo "dry run: $1 planned ${got:-0} times, expected $2"; echo "$counts"; exit 1
  fi
}

counts=$(plan --config build="$build" cache="$tmp/cache" out="$tmp/out" 'seeds=[1,2,3]' \
               'profiles=[default,depth_noise_free]')
echo "$counts"
runs=$((6 * n))
side=$((3 * n))  # the side profile (real_camera): every sequence of each seed, modes only
expect simulate $((runs + side))
expect estimate $((runs + 6 + side))   # the full mode on each, --threads 2 on the first sequence
expect estimate_ablations $((runs + side))  # the three other modes of each as one batch
expect estimate_faults $((6 * fault_seqs))
expect plot_trajectory $runs
expect report 6
expect check 6
expect gravity $peers
for p in default depth_noise_free; do
  for s in 1 2 3; do
    grep -q "$tmp/out/$p-seed$s/results.md" "$tmp/plan.txt" || { echo "no report $p-seed$s planned"; exit 1; }
    grep -q "$tmp/cache/$p/seed$s/handheld_loop" "$tmp/plan.txt" || { echo "no sequence $p/seed$s"; exit 1; }
  done
done
grep -q -- "--config $src/benchmarks/sim_configs/depth_noise_free.yaml" "$tmp/plan.txt" ||
  { echo "the depth_noise_free profile does not reach rgbdvio_sim"; exit 1; }
grep -q -- "--config $src/benchmarks/sim_configs/real_camera.yaml" "$tmp/plan.txt" ||
  { echo "the real_camera side profile does not reach rgbdvio_sim"; exit 1; }
grep -q "$tmp/cache/real_camera/seed3/handheld_loop" "$tmp/plan.txt" || { echo "no side sequence real_camera/seed3"; exit 1; }

# The CI subset, one job per run: handheld_loop has 4 modes, 3 faults and --threads 2,
# lab_simple1 4 modes; on the side profile each has its 4 modes.
counts=$(plan --config build="$build" cache="$tmp/cache" out="$tmp/out" quick=1 batch=0)
expect simulate $((2 * (1 + lab_simple1)))
expect estimate $((8 + 4 * lab_simple1 + 4 * (1 + lab_simple1)))
expect estimate_ablations 0
expect report 1
# Without side profiles, only the report's own.
counts=$(plan --config build="$build" cache="$tmp/cache" out="$tmp/out" quick=1 batch=0 'side_profiles=[]')
expect simulate $((1 + lab_simple1))
expect estimate $((8 + 4 * lab_simple1))

if "$snakemake" -s "$src/benchmarks/Snakefile" --cores 2 -n --config build="$build" cache="$tmp/cache" \
     'profiles=[nonesuch]' > "$tmp/bad.txt" 2>&1; then
  echo "an unknown profile was accepted"; exit 1
fi
grep -q "profile nonesuch is not in profile_files" "$tmp/bad.txt"
echo "dry run: $n sequences x 3 seeds x 2 profiles planned"
