#!/bin/bash
# What each effect of the simulator's real_camera profile costs: simulates the profile with one
# effect off at a time (and all of them, and none), and prints for each the geometric
# consistency of the tracks (rgbdvio_run --oracle-tracks: median distance of two-frame tracks
# from the projection the ground truth, the depth and the calibration predict) and the ATE of
# rgbdvio_run with its defaults, over the path length (docs/simulator.md).
# Usage: benchmarks/real_camera_ablation.sh OUT_DIR [DURATION_S (20)] [SEED (1)] [EFFECTS...]
# RUN_OPTS (environment, default empty): further rgbdvio_run options of both runs, e.g.
# RUN_OPTS="--set init_scale_check_rotation_std_deg=0".
set -euo pipefail
out=${1:?usage: real_camera_ablation.sh OUT_DIR [DURATION_S] [SEED] [EFFECTS...]}
duration=${2:-20}
seed=${3:-1}
shift $(( $# < 3 ? $# : 3 ))
bin=$(cd "$(dirname "$0")/.." && pwd)/build/bin
mkdir -p "$out"
# name → the YAML that turns the effect off on top of the profile
declare -A off=(
  [none]=""
  [rolling_shutter]="real_camera: { rolling_shutter_readout_s: 0 }"
  [depth_time]="real_camera: { depth_time_offset_s: 0 }"
  [stamp_jitter]="real_camera: { stamp_jitter_s: 0 }"
  [exposure_steps]="real_camera: { exposure_step_interval_s: 0 }"
  [intrinsics]="real_camera: { focal_error: 0, principal_point_error_px: [0, 0] }"
  [extrinsic_rotation]="real_camera: { extrinsic_rotation_error_deg: 0 }"
  [time_offset]="sequence: { time_offset_s: 0 }"
  [flying_pixels]="real_camera: { flying_pixel_probability: 0 }"
  [movers]="real_camera: { movers: 0 }"
  [all]="profile: default"
)
names=("$@")
[ ${#names[@]} -eq 0 ] && names=(none rolling_shutter depth_time stamp_jitter exposure_steps intrinsics extrinsic_rotation time_offset flying_pixels movers all)
read -r -a run_opts <<< "${RUN_OPTS:-}"
printf '%-20s %10s %12s %10s %16s\n' "effect off" "track px" "ATE m" "ATE/path %" "time to init"
for name in "${names[@]}"; do
  d="$out/$name"
  mkdir -p "$d"
  printf '%%YAML:1.0\n---\n%s\n' "${off[$name]}" > "$d/off.yaml"
  if [ "$name" = all ]; then profile=default; else profile=real_camera; fi
  if [ -n "${off[$name]}" ] && [ "$name" != all ]; then cfg=(--config "$d/off.yaml"); else cfg=(); fi
  "$bin/rgbdvio_sim" --out "$d/seq" --profile "$profile" "${cfg[@]}" --duration "$duration" --seed "$seed" --quiet \
    > "$d/sim.log" 2>&1
  "$bin/rgbdvio_run" "$d/seq" --out "$d/oracle.tum" --oracle-tracks "${run_opts[@]}" > "$d/oracle.log" 2>&1 || true
  "$bin/rgbdvio_run" "$d/seq" --out "$d/est.tum" "${run_opts[@]}" > "$d/run.log" 2>&1 || true
  px=$(sed -n 's/.*tracks 2-2 frames long: [0-9]*, median error \([0-9.]*\) px.*/\1/p' "$d/oracle.log")
  ate=$(sed -n 's/^ATE rmse *\([0-9.]*\) m (\([0-9.]*\) % of length)/\1 \2/p' "$d/run.log")
  init=$(sed -n 's/^time to initialize \(.*\)/\1/p' "$d/run.log" | tr ' ' '_')
  printf '%-20s %10s %12s %10s %16s\n' "$name" "${px:-?}" ${ate:-? ?} "${init:-?}"
done
