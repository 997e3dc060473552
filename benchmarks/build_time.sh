#!/usr/bin/env bash
# Clean build of the repository with every compile and link timed: wall time of the build, the
# CPU time (user + sys) of each compiler and linker call, summed by part, and the costliest
# translation units. Run it on an otherwise idle machine; the figures in
# docs/experiments/build_time.md come from it.
#
#   benchmarks/build_time.sh [BUILD_DIR] [JOBS] [SOURCE_DIR]
#
# Defaults: BUILD_DIR build-time in the repository, JOBS 2, SOURCE_DIR this repository (give a
# checkout of another commit to time that one). BUILD_DIR is deleted first. Writes
# BUILD_DIR/compile_times.txt (user and sys seconds and the output file of every compile and
# link). Called as `build_time.sh --launch COMMAND...` it is the compiler launcher (internal).
set -euo pipefail
if [[ -n ${RGBDVIO_TIME_LOG:-} && $# -gt 0 && $1 == --launch ]]; then
  shift
  out=""
  prev=""
  for a in "$@"; do
    [[ $prev == "-o" ]] && out=$a
    prev=$a
  done
  tmp=$(mktemp)
  rc=0
  /usr/bin/time -f "%U %S" -o "$tmp" "$@" || rc=$?
  echo "$(tail -1 "$tmp") $out" >> "$RGBDVIO_TIME_LOG"
  rm -f "$tmp"
  exit $rc
fi
self=$(cd "$(dirname "$0")" && pwd)/$(basename "$0")
repo=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$repo/build-time}
jobs=${2:-2}
source_dir=$(cd "${3:-$repo}" && pwd)
[[ -x /usr/bin/time ]] || { echo "build_time.sh: needs /usr/bin/time (apt-get install time)" >&2; exit 1; }
rm -rf "$build"
mkdir -p "$build"
build=$(cd "$build" && pwd)
export RGBDVIO_TIME_LOG=$build/compile_times.txt
launcher="$build/time_one.sh"
printf '#!/bin/sh\nexec bash %q --launch "$@"\n' "$self" > "$launcher"
chmod +x "$launcher"
cmake -S "$source_dir" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER_LAUNCHER="$launcher" \
  -DCMAKE_CXX_LINKER_LAUNCHER="$launcher" > "$build/configure.log"
start=$(date +%s.%N)
cmake --build "$build" -j"$jobs" > "$build/build.log"
wall=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
awk -v wall="$wall" -v jobs="$jobs" -v load="$(cut -d' ' -f1-3 /proc/loadavg)" '
  { t = $1 + $2; o = $3; total += t; n++
    p = "tools, benchmarks, bindings, examples"
    if (o ~ /rgbdvio_simlib\.dir/) p = "simulator library"
    else if (o ~ /rgbdvio\.dir/) p = "library"
    else if (o ~ /(^|\/)test_|_tests(\.dir|$)/) p = "tests"
    else if (o ~ /wroma/) p = "wearable"
    part[p] += t; cost[o] = t }
  END {
    printf "build: %.1f s wall, %.1f s CPU over %d compiles and links (-j%s, load average after: %s)\n", wall, total, n, jobs, load
    for (p in part) printf "  %-40s %7.1f s CPU\n", p, part[p]
    print "costliest:"
    m = 0; for (o in cost) { key[m++] = o }
    for (i = 0; i < m; i++) for (j = i + 1; j < m; j++) if (cost[key[j]] > cost[key[i]]) { x = key[i]; key[i] = key[j]; key[j] = x }
    for (i = 0; i < 12 && i < m; i++) printf "  %7.1f s  %s\n", cost[key[i]], key[i] }' "$RGBDVIO_TIME_LOG"
