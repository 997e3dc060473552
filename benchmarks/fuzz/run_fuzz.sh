#!/usr/bin/env bash
# Fuzzes the file and text parsers with libFuzzer (clang, ASan + UBSan) for a bounded time
# per target and writes docs/fuzzing.md. Not part of the unit tests; the crashes it finds are
# kept under tests/data/fuzz_regressions/<target>/ and replayed by tests/test_fuzz_regressions.cpp.
#
#   benchmarks/fuzz/run_fuzz.sh [SECONDS_PER_TARGET] [TARGET...]   (default 60 s, all targets)
#
# Builds into build-fuzz/ (never the main build): the needed library sources are compiled
# directly with clang++ and linked against Debian's OpenCV (pkg-config opencv4) and Eigen.
set -euo pipefail

SECONDS_PER_TARGET="${1:-60}"
shift || true
if ! [[ "$SECONDS_PER_TARGET" =~ ^[0-9]+$ ]] || [ "$SECONDS_PER_TARGET" -lt 1 ]; then
  echo "usage: $0 [SECONDS_PER_TARGET] [TARGET...]" >&2
  exit 2
fi

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
FUZZ_SRC="$ROOT/benchmarks/fuzz"
OUT="$ROOT/build-fuzz"
SHARED="${RGBDVIO_SHARED_DIR:-$ROOT/../shared}/data"  # the optional test data (docs/datasets.md)
REGRESSIONS="$ROOT/tests/data/fuzz_regressions"
ALL_TARGETS=(trajectory vins_config euroc_yaml imu_csv estimator_options fault_plan dataset)
if [ "$#" -gt 0 ]; then TARGETS=("$@"); else TARGETS=("${ALL_TARGETS[@]}"); fi

# ---- toolchain: Debian's clang 14 with its libFuzzer runtime (libclang-rt-14-dev) -------------
CXX="${CXX_FUZZ:-clang++}"
have_libfuzzer() {
  command -v "$CXX" >/dev/null 2>&1 || return 1
  local probe
  probe="$(mktemp -d)"
  printf '#include <cstddef>\n#include <cstdint>\nextern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n' \
    >"$probe/p.cpp"
  "$CXX" -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" >/dev/null 2>&1
  local rc=$?
  rm -rf "$probe"
  return $rc
}
apt_install() {
  if [ "$(id -u)" -ne 0 ]; then
    echo "missing packages ($*) and not root: install them with apt-get" >&2
    exit 1
  fi
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "$@" ||
    { apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "$@"; }
}
if ! have_libfuzzer; then
  echo "== installing clang and libFuzzer (clang libclang-rt-14-dev)"
  apt_install clang libclang-rt-14-dev
  have_libfuzzer || { echo "clang++ cannot link -fsanitize=fuzzer even after the install" >&2; exit 1; }
fi
if ! pkg-config --exists opencv4 eigen3 2>/dev/null; then
  echo "== installing OpenCV and Eigen development packages"
  apt_install pkg-config libopencv-dev libeigen3-dev
fi

# FUZZ_REPORT_ONLY=1: skip the build and the runs, write docs/fuzzing.md again from the last
# run's build-fuzz/results.tsv (same SECONDS_PER_TARGET and targets as that run).
FUZZ_ARGS=(-timeout=5 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1)
if [ "${FUZZ_REPORT_ONLY:-0}" != 1 ]; then

# ---- build ----------------------------------------------------------------------------------
LIB_SOURCES=(
  src/io/trajectory_io.cpp src/io/calibration.cpp src/io/imu_csv.cpp src/io/fault_injection.cpp
  src/io/dataset_reader.cpp src/io/asl_dataset.cpp src/io/tum_rgbd_dataset.cpp src/io/dataset_factory.cpp
  src/io/dataset_rosbag.cpp src/imu/imu_sample.cpp src/estimator/option_registry.cpp
  src/estimator/estimator_options.cpp src/frontend/feature_tracker.cpp src/frontend/keyframe_selector.cpp
  src/frontend/depth_association.cpp src/io/yaml_file.cpp
)
SAN="-fsanitize=address,undefined -fno-sanitize-recover=all"
CXXFLAGS=(-std=c++17 -g -O1 -fno-omit-frame-pointer $SAN -I"$ROOT/include" -I"$ROOT/src/io" -I"$FUZZ_SRC"
  $(pkg-config --cflags opencv4 eigen3))
LIBS=($(pkg-config --libs-only-L opencv4) -lopencv_imgcodecs -lopencv_video -lopencv_calib3d -lopencv_features2d -lopencv_flann -lopencv_imgproc -lopencv_core -lpthread)

mkdir -p "$OUT/obj"
build_object() {  # source (relative to ROOT), object; rebuilt when the source or a header it may use is newer
  local src="$1" obj="$2"
  shift 2
  local deps=("$ROOT/$src" "$ROOT/include" "$ROOT/src/io/dataset_internal.h")
  [[ "$src" == benchmarks/* ]] && deps+=("$FUZZ_SRC")
  if [ -f "$obj" ] && [ -z "$(find "${deps[@]}" -newer "$obj" -name '*.[ch]*' -print -quit)" ]; then
    return
  fi
  echo "   compiling $src"
  "$CXX" "${CXXFLAGS[@]}" "$@" -c "$ROOT/$src" -o "$obj"
}
echo "== building the fuzz targets into $OUT"
LIB_OBJECTS=()
for src in "${LIB_SOURCES[@]}"; do
  obj="$OUT/obj/$(echo "$src" | tr '/' '_').o"
  build_object "$src" "$obj" -fsanitize=fuzzer-no-link
  LIB_OBJECTS+=("$obj")
done
for t in "${TARGETS[@]}"; do
  [ -f "$FUZZ_SRC/fuzz_$t.cpp" ] || { echo "unknown target '$t' (${ALL_TARGETS[*]})" >&2; exit 2; }
  obj="$OUT/obj/fuzz_$t.o"
  build_object "benchmarks/fuzz/fuzz_$t.cpp" "$obj" -fsanitize=fuzzer-no-link
  if [ ! -x "$OUT/fuzz_$t" ] || [ "$obj" -nt "$OUT/fuzz_$t" ] || [ -n "$(find "${LIB_OBJECTS[@]}" -newer "$OUT/fuzz_$t" -print -quit)" ]; then
    echo "   linking fuzz_$t"
    "$CXX" -fsanitize=fuzzer $SAN "$obj" "${LIB_OBJECTS[@]}" "${LIBS[@]}" -o "$OUT/fuzz_$t"
  fi
done

# ---- seed corpora from real files -----------------------------------------------------------
CORPUS="$OUT/corpus"
seed_head() {  # target file [lines]: the first lines of a real file as one seed
  local t="$1" f="$2" n="${3:-40}"
  [ -f "$f" ] || return 0
  head -n "$n" "$f" >"$CORPUS/$t/$(echo "${f#"$ROOT"/}" | tr '/' '_')"
}
seed_text() {  # target name text
  printf '%s' "$3" >"$CORPUS/$1/$2"
}
seed_regressions() {  # earlier crash inputs start the corpus too
  local t="$1"
  if [ -d "$REGRESSIONS/$t" ]; then
    # Not the open hangs (timeout-*): every run would stop on them at once.
    find "$REGRESSIONS/$t" -type f ! -name '*.md' ! -name 'timeout-*' -exec cp {} "$CORPUS/$t/" \;
  fi
}
make_seeds() {
  local t="$1"
  rm -rf "${CORPUS:?}/$t"
  mkdir -p "$CORPUS/$t"
  case "$t" in
    trajectory)
      for f in "$SHARED"/euroc-v1_01-clip/*.tum "$SHARED"/vcu-rvi/groundtruth/lab_simple1.tum \
        "$SHARED"/vcu-rvi/peers/*/lab_simple1.csv "$SHARED"/vcu-rvi/peers/openvins/*.tum; do
        seed_head "$t" "$f" 30
      done
      seed_text "$t" vins_trailing_comma.csv $'1000,0,0,0,1,0,0,0,0,0,0,\n2000,1,2,3,0,0,0,1,\n'
      seed_text "$t" tum_negative.tum $'# t x y z qx qy qz qw\n-0.5 0 0 0 0 0 0 1\n.25 1 1 1 0 0 0 1\n'
      seed_text "$t" euroc_gt.csv $'#t,p,q,v\n1000,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n'
      ;;
    vins_config)
      seed_head "$t" "$SHARED/vcu-rvi/structure_core.yaml" 400
      seed_text "$t" minimal.yaml $'%YAML:1.0\nimage_width: 8\nimage_height: 6\nprojection_parameters:\n  fx: 10.0\n  fy: 10.0\n  cx: 4.0\n  cy: 3.0\ndistortion_parameters:\n  k1: 0.0\n  k2: 0.0\n  p1: 0.0\n  p2: 0.0\nextrinsicRotation: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\nextrinsicTranslation: [0.1, 0, 0]\nacc_n: 0.1\ngyr_n: 0.01\nacc_w: 0.001\ngyr_w: 0.0001\nimu_accel_unit: "inverted_g"\ndepth_scale: 1000\n'
      ;;
    euroc_yaml)
      for f in "$SHARED"/euroc-v1_01-clip/cam0/sensor.yaml "$SHARED"/euroc-v1_01-clip/imu0/sensor.yaml \
        "$SHARED"/euroc-v1_01-clip/body.yaml; do
        seed_head "$t" "$f" 200
      done
      ;;
    imu_csv)
      seed_head "$t" "$SHARED/euroc-v1_01-clip/imu0/data.csv" 30
      seed_text "$t" small.csv $'# t,w,a\n1,0,0,0,0,0,9.81\n2, 1e-3 ,0,0,0,0,9.81\n'
      ;;
    estimator_options)
      seed_text "$t" flat.yaml $'%YAML:1.0\nmode: rgbd_vio\nwindow_size: 10\ntracker.max_features: 150\nuse_depth_edges: true\nnear_depth_use: prior\nimu_noise.gyro_noise_density: 1.7e-4\n'
      seed_text "$t" nested.yaml $'%YAML:1.0\ntracker:\n  max_features: 200\n  klt_window_px: 21\nkeyframes: {min_parallax_px: 10.0, min_tracked: 50}\ndepth_noise:\n  a: 0.001\n  b: 0.002\n  c: 0.003\n'
      ;;
    fault_plan)
      seed_text "$t" all.txt "drop=10:11,depth_outage=5:8,blank=12:14,imu_gap=3:3.3,drop_p=0.02,frame_jitter_ms=2,imu_jitter_ms=0.5,td_ms=20,extrinsic_deg=1.5,depth_scale=0.02,blur_px=6,seed=3"
      seed_text "$t" windows.txt "drop=1:2,drop=3:4,,imu_gap=0:0.5"
      ;;
    dataset)
      seed_text "$t" asl.txt $'A\n#timestamp [ns],filename\n1000,0.png\n2000,1.png\n3000,0.png\n----\n1000,0.png\n3000,0.png\n----\n500,0,0,0,0,0,9.81\n1500,0,0,0,0,0,9.81\n2500,0,0,0,0,0,9.81\n----\n0.000001 0 0 0 0 0 0 1\n0.000002 1 0 0 0 0 0 1\n'
      seed_text "$t" asl_skip.txt $'a\n1000,bad.png\n2000,2.png\n3000,0.png\n----\n1000,1.png\n2000,2.png\n3000,missing.png\n----\n900,0,0,0,0,0,9.81\n'
      seed_text "$t" euroc.txt $'E\n#timestamp [ns],filename\n1000,0.png\n2000,0.png\n----\n500,0,0,0,0,0,9.81\n1500,0,0,0,0,0,9.81\n----\n1000,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n'
      seed_text "$t" tum.txt $'T\n# rgb\n1305031102.175304 rgb/0.png\n1305031102.211214 rgb/1.png\n----\n1305031102.160407 depth/0.png\n1305031102.226738 depth/2.png\n----\n1305031102.17 0.1 -9.8 0.2\n1305031102.20 0.1 -9.8 0.2\n----\n1305031102.1753 1.3 0.6 1.6 0.65 0.61 -0.29 -0.33\n'
      ;;
  esac
  seed_regressions "$t"
}

# ---- run ------------------------------------------------------------------------------------
# Each target runs for SECONDS_PER_TARGET in total; after a crash it starts again on the
# remaining time (a crash ends a libFuzzer run), at most 4 runs. Crash, timeout and
# out-of-memory inputs are copied to tests/data/fuzz_regressions/<target>/.
LOGS="$OUT/logs"
mkdir -p "$LOGS"
RESULTS="$OUT/results.tsv"
: >"$RESULTS"
for t in "${TARGETS[@]}"; do
  make_seeds "$t"
  artifacts="$OUT/artifacts/$t"
  rm -rf "$artifacts"
  mkdir -p "$artifacts"
  dict=()
  [ -f "$FUZZ_SRC/$t.dict" ] && dict=(-dict="$FUZZ_SRC/$t.dict")
  remaining=$SECONDS_PER_TARGET
  executions=0
  runs=0
  start=$(date +%s.%N)
  : >"$LOGS/$t.log"
  while [ "$remaining" -ge 1 ] && [ "$runs" -lt 4 ]; do
    runs=$((runs + 1))
    echo "== fuzz_$t: run $runs, ${remaining} s"
    run_start=$(date +%s)
    set +e
    (cd "$OUT" && ./"fuzz_$t" "${FUZZ_ARGS[@]}" "${dict[@]}" -max_total_time="$remaining" \
      -artifact_prefix="$artifacts/" "$CORPUS/$t") >>"$LOGS/$t.log" 2>&1
    rc=$?
    set -e
    # The last final-stats line is this run's (a crash prints them too).
    n=$(grep -a 'stat::number_of_executed_units:' "$LOGS/$t.log" | tail -n 1 | awk '{print $2}')
    if [ -z "$n" ]; then  # no final stats: the last progress line "#N ..."
      n=$(grep -aoE '^#[0-9]+' "$LOGS/$t.log" | tail -n 1 | tr -d '#')
    fi
    executions=$((executions + ${n:-0}))
    elapsed=$(($(date +%s) - run_start))
    remaining=$((remaining - (elapsed > 0 ? elapsed : 1)))
    [ "$rc" -eq 0 ] && break
    echo "   fuzz_$t exited $rc (see $LOGS/$t.log)"
  done
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  crashes=$(find "$artifacts" -type f \( -name 'crash-*' -o -name 'timeout-*' -o -name 'oom-*' -o -name 'leak-*' \) | wc -l)
  if [ "$crashes" -gt 0 ]; then
    mkdir -p "$REGRESSIONS/$t"
    cp "$artifacts"/* "$REGRESSIONS/$t/"
    echo "   $crashes crash input(s) saved under tests/data/fuzz_regressions/$t/"
  fi
  printf '%s\t%s\t%s\t%s\t%s\n' "$t" "$SECONDS_PER_TARGET" "$executions" "$wall" "$crashes" >>"$RESULTS"
  echo "   fuzz_$t: $executions executions, $crashes crash(es)"
done

fi  # FUZZ_REPORT_ONLY
RESULTS="$OUT/results.tsv"

# ---- report ---------------------------------------------------------------------------------
DOC="$ROOT/docs/fuzzing.md"
{
  echo "# Fuzzing the parsers"
  echo
  echo "libFuzzer (clang $("$CXX" -dumpversion), \`-fsanitize=fuzzer,address,undefined\`, UBSan not recoverable) on"
  echo "the dataset readers, the YAML loaders, the trajectory and IMU parsers and the fault-plan"
  echo "parser. A target passes an input when the parser returns or throws \`rgbdvio::Error\`; a"
  echo "crash, a sanitizer report, a hang over 5 s, more than 2 GiB or any other exception is a bug."
  echo "Measured on $(date -u -r "$RESULTS" +%Y-%m-%d) with:"
  echo
  echo '```'
  echo "benchmarks/fuzz/run_fuzz.sh $SECONDS_PER_TARGET${1:+ $*}"
  echo '```'
  echo
  echo "(each target: \`${FUZZ_ARGS[*]} -max_total_time=$SECONDS_PER_TARGET\`, one job, corpus seeded"
  echo "from tests/data/fuzz_regressions and, when present, the test data in \$RGBDVIO_SHARED_DIR/data; on a shared"
  echo "2-core machine)."
  echo
  echo "| target | seconds run | executions | exec/s | crashes |"
  echo "| --- | ---: | ---: | ---: | ---: |"
  while IFS=$'\t' read -r t s n wall c; do
    rate=$(echo "$n / $wall" | bc)
    echo "| fuzz_$t | $(printf '%.0f' "$wall") of $s | $n | $rate | $c |"
  done <"$RESULTS"
  echo
  echo "seconds run: wall time of the target's runs (less than the budget when it stopped after 4 crashes);"
  echo "exec/s: executions over that time; crashes: crash, timeout and out-of-memory inputs saved. Targets:"
  echo
  for t in "${TARGETS[@]}"; do
    echo "- \`fuzz_$t\`: $(sed -n '1s#^// libFuzzer target: ##p' "$FUZZ_SRC/fuzz_$t.cpp")"
  done
  if [ -f "$FUZZ_SRC/findings.md" ]; then
    echo
    cat "$FUZZ_SRC/findings.md"
  fi
} >"$DOC"
echo "== wrote $DOC"
