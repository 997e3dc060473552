#!/usr/bin/env bash
# Checks that two builds of rgbdvio give byte-identical trajectories: the guard of every
# refactor that must not change behaviour.
#
#   benchmarks/check_byte_identity.sh REFERENCE_BUILD CANDIDATE_BUILD [WORK_DIR]
#
# Each build folder's bin/ must hold rgbdvio_sim and rgbdvio_run. The reference build's
# simulator writes the sequences once (the simulator itself is compared too: the candidate
# writes them again and every file must match). Both estimators then run every sequence in
# every mode, plus a set of faults on the first sequence, and each trajectory (TUM and VINS
# csv) is compared with cmp. The real TUM fr1 clip of the test data is run as well when
# RGBDVIO_SHARED_DIR (default ../shared) holds it.
#
# Exit status 0 when everything matched, 1 with the list of differences otherwise.
# SEQ_SECONDS (default 20) sets the length of the simulated sequences.
set -euo pipefail

if [[ $# -lt 2 ]]; then
  sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
ref=$(cd "$1" && pwd)
cand=$(cd "$2" && pwd)
work=${3:-$(mktemp -d /tmp/byte_identity.XXXXXX)}
mkdir -p "$work"
seconds=${SEQ_SECONDS:-20}
repo=$(cd "$(dirname "$0")/.." && pwd)
shared=${RGBDVIO_SHARED_DIR:-$repo/../shared}

for b in "$ref" "$cand"; do
  for tool in rgbdvio_sim rgbdvio_run; do
    [[ -x $b/bin/$tool ]] || { echo "check_byte_identity: $b/bin/$tool is missing" >&2; exit 2; }
  done
done

declare -A sim_args=(
  [handheld_loop]="--builtin handheld_loop"
  [figure_eight]="--builtin figure_eight"
  [static_start]="--builtin static_start"
)
if [[ -f $shared/data/vcu-rvi/groundtruth/lab_simple1.tum ]]; then
  sim_args[lab_simple1]="--trajectory $shared/data/vcu-rvi/groundtruth/lab_simple1.tum"
fi
modes=(rgbdvio fixed_depth no_depth epnp_init)
faults=("drop=8:9" "depth_outage=6:10" "imu_gap=10:10.5" "td_ms=10" "blank=12:13.5")

failures=()
note() { failures+=("$1"); echo "DIFFERS: $1"; }

sequences=()
for name in "${!sim_args[@]}"; do
  sequences+=("$name")
  # shellcheck disable=SC2086
  "$ref/bin/rgbdvio_sim" ${sim_args[$name]} --duration "$seconds" --out "$work/seq_ref/$name" --quiet
  # shellcheck disable=SC2086
  "$cand/bin/rgbdvio_sim" ${sim_args[$name]} --duration "$seconds" --out "$work/seq_cand/$name" --quiet
  if ! diff -rq "$work/seq_ref/$name" "$work/seq_cand/$name" > /dev/null; then
    note "simulator output of $name"
  fi
done
if [[ -f $shared/data/tum-fr1-rpy-clip/rgb.txt ]]; then
  "$ref/bin/rgbdvio_sim" --from-recording "$shared/data/tum-fr1-rpy-clip" --camera tum_fr1 \
    --out "$work/seq_ref/tum_fr1_clip" --quiet
  sequences+=(tum_fr1_clip)
fi

run_pair() {  # label dataset args...
  local label=$1 data=$2
  shift 2
  for side in ref cand; do
    local bin=$ref
    [[ $side == cand ]] && bin=$cand
    # No wall-clock cap on a solve: on a busy machine it would stop the two at different iterations.
    "$bin/bin/rgbdvio_run" "$data" --out "$work/out_$side/$label.tum" --csv "$work/out_$side/$label.csv" \
      --set max_solver_time_s=1000 "$@" > "$work/out_$side/$label.log" 2>&1 || echo "rgbdvio_run failed ($side, $label)" >> "$work/out_$side/$label.tum"
  done
  for ext in tum csv; do
    cmp -s "$work/out_ref/$label.$ext" "$work/out_cand/$label.$ext" || note "$label.$ext"
  done
  echo "checked $label"
}

mkdir -p "$work/out_ref" "$work/out_cand"
for name in "${sequences[@]}"; do
  for mode in "${modes[@]}"; do
    run_pair "${name}_$mode" "$work/seq_ref/$name" --mode "$mode"
  done
done
first=handheld_loop
for fault in "${faults[@]}"; do
  run_pair "${first}_fault_${fault//[:=,]/_}" "$work/seq_ref/$first" --faults "$fault"
done
run_pair "${first}_estimate_td" "$work/seq_ref/$first" --faults td_ms=10 --estimate-td

if [[ ${#failures[@]} -gt 0 ]]; then
  echo "check_byte_identity: ${#failures[@]} difference(s); outputs in $work" >&2
  exit 1
fi
echo "check_byte_identity: every trajectory byte-identical (${#sequences[@]} sequences; outputs in $work)"
