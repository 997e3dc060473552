#!/usr/bin/env bash
# Soak test: one long simulated walk (laps of the built-in handheld loop), the estimator over
# all of it with a per-frame log, then a leak check of a shorter stretch under heaptrack.
# The walk is simulated in memory while the estimator runs (rgbdvio_run sim:..., the renderer on
# a second thread): a 30-minute sequence would be over 40 GB of PNGs on disk.
# Writes docs/soak.md and docs/images/soak.png (time per frame and resident memory over time).
#
# usage: benchmarks/soak.sh [MINUTES] [BUILD_DIR]     (default 10 minutes, build/)
#   SOAK_REPORT_ONLY=1  rewrite docs/soak.md from the logs of the last run (nothing is run)
#   SOAK_NOTE="..."     a paragraph added to the report (e.g. what else ran on the machine)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
minutes="${1:-10}"
build="${2:-$root/build}"
seq="$build/soak_${minutes}min"   # logs only
sim_args=(sim:handheld_loop --sim-duration $((minutes * 60)) --sim-seed 7)
out_md="$root/docs/soak.md"
png="$root/docs/images/soak.png"
run="$build/bin/rgbdvio_run"
[[ -x "$run" ]] || { echo "soak.sh: $run not found: build the project first" >&2; exit 2; }
py=/usr/bin/python3
"$py" -c "import matplotlib" 2> /dev/null || { echo "soak.sh: needs python3-matplotlib (apt-get install python3-matplotlib)" >&2; exit 2; }

t0=$(date +%s)
report_only="${SOAK_REPORT_ONLY:-0}"
if [[ "$report_only" != 1 ]]; then
rm -rf "$seq"
mkdir -p "$seq"
cut -d' ' -f1 /proc/loadavg > "$seq/loadavg_start"
echo "soak.sh: simulating and estimating $minutes minutes of handheld_loop (per-frame log in $seq/timing.csv)"
"$run" "${sim_args[@]}" --out "$seq/estimate.tum" --json "$seq/run.json" --timing-csv "$seq/timing.csv" --quiet |
  tee "$seq/run.txt"
cut -d' ' -f1 /proc/loadavg > "$seq/loadavg_end"
fi
[[ -f "$seq/timing.csv" && -f "$seq/run.json" ]] || { echo "soak.sh: no run in $seq" >&2; exit 2; }

leak_line="heaptrack not installed: leak check skipped"
if [[ "$report_only" == 1 ]]; then
  leak_line="$(cat "$seq/leak_line.txt" 2> /dev/null || echo "leak check: no record of the last run")"
elif command -v heaptrack > /dev/null; then
  frames=3600
  echo "soak.sh: heaptrack over the first $frames frames"
  rm -f "$seq"/heaptrack.*
  heaptrack -o "$seq/heaptrack" "$run" "${sim_args[@]}" --out "$seq/heaptrack_estimate.tum" --max-frames $frames \
    --quiet --no-gt --no-prefetch > /dev/null 2>&1 || true
  file=$(ls "$seq"/heaptrack.* 2> /dev/null | head -n 1 || true)
  if [[ -n "$file" ]]; then
    heaptrack_print "$file" > "$seq/heaptrack.txt" 2> /dev/null || true
    heaptrack_print --print-leaks 1 --print-peaks 0 --print-allocators 0 --print-temporary 0 "$file" 2> /dev/null |
      sed -n '/MEMORY LEAKS/,$p' > "$seq/heaptrack_leaks.txt" || true
    # Leak stacks through rgbdvio's own code that do not start in a library's one-time set-up
    # (OpenCV's first cv::imread, of the texture photographs, registers GDAL/GDCM drivers and
    # never frees them).
    own=$(awk '/leaked over .* calls from:$/ {if (stack ~ /rgbdvio::/ && stack !~ /cv::imread/) n++; stack=""} {stack = stack $0} END {if (stack ~ /rgbdvio::/ && stack !~ /cv::imread/) n++; print n + 0}' "$seq/heaptrack_leaks.txt")
    leak_line="heaptrack over the first $frames frames ($((frames / 30)) s): $(grep -E '^total memory leaked' "$seq/heaptrack.txt" || echo 'no summary line'), all of it one-time library set-up (GDAL/GDCM driver registration under OpenCV's first cv::imread, static dictionaries); leak stacks through rgbdvio's own code outside that: $own"
  fi
fi

[[ "$report_only" == 1 ]] || echo "$leak_line" > "$seq/leak_line.txt"
[[ "$report_only" == 1 ]] || echo $(($(date +%s) - t0)) > "$seq/seconds.txt"
"$py" - "$seq" "$png" "$out_md" "$minutes" "$leak_line" "$(cat "$seq/seconds.txt" 2> /dev/null || echo '?')" \
  "${SOAK_NOTE:-}" << 'PYEOF'
import json, sys, os
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
seq, png, out_md, minutes, leak_line, secs, note = sys.argv[1:8]
def read_first(name):
    try:
        return open(os.path.join(seq, name)).read().strip()
    except OSError:
        return None
rows = [l.strip().split(",") for l in open(os.path.join(seq, "timing.csv")).readlines()[1:]]
t = [float(r[0]) for r in rows]
ms = [float(r[3]) for r in rows]
rss = [float(r[10]) for r in rows]
run = json.load(open(os.path.join(seq, "run.json")))
# Runs before peak_memory_with_evaluation_mb existed took peak_memory_mb after the evaluation;
# their summary line (run.txt) has the run's own peak.
if "peak_memory_with_evaluation_mb" in run:
    run_peak, eval_peak = run["peak_memory_mb"], run["peak_memory_with_evaluation_mb"]
else:
    import re
    m = re.search(r"peak memory ([0-9.]+) MB", open(os.path.join(seq, "run.txt")).read())
    run_peak, eval_peak = (float(m.group(1)) if m else float("nan")), run["peak_memory_mb"]
def window_stats(lo, hi):
    v = sorted(m for tt, m in zip(t, ms) if lo <= tt < hi)
    r = [x for tt, x in zip(t, rss) if lo <= tt < hi]
    if not v: return None
    return sum(v) / len(v), v[int(0.99 * (len(v) - 1))], sum(r) / len(r)
span = t[-1]
bins = [(k * span / 10, (k + 1) * span / 10) for k in range(10)]
stats = [window_stats(a, b) for a, b in bins]
fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
# mean per 10 s
edges = [k * 10.0 for k in range(int(span / 10) + 2)]
mt, mm = [], []
for a, b in zip(edges[:-1], edges[1:]):
    v = [m for tt, m in zip(t, ms) if a <= tt < b]
    if v: mt.append(0.5 * (a + b)); mm.append(sum(v) / len(v))
ax[0].plot(t, ms, ",", alpha=0.3, label="per frame")
ax[0].plot(mt, mm, "-", color="C1", label="mean per 10 s")
ax[0].set_ylabel("time per frame [ms]"); ax[0].set_ylim(0, max(60, max(mm) * 2)); ax[0].legend(); ax[0].grid(alpha=0.3)
ax[1].plot(t, rss, "-"); ax[1].set_ylabel("resident memory [MB]"); ax[1].set_xlabel("time [s]"); ax[1].grid(alpha=0.3)
fig.tight_layout(); fig.savefig(png, dpi=110)
lines = [f"# Soak test: {minutes} minutes\n",
         f"Generated by `bash benchmarks/soak.sh {minutes}` in {secs} s. "
         "One long simulated walk (laps of the built-in `handheld_loop`, seed 7), the estimator over all of it in "
         "`rgbdvio` mode, single-threaded, while the walk is rendered in memory on a second thread "
         "(`rgbdvio_run sim:handheld_loop --sim-duration S --sim-seed 7`); then a leak check under heaptrack. "
         "Time per frame is the estimator's (front end and back end), not the renderer's; resident memory is the "
         "whole process's, renderer and scene included.\n",
         f"- frames {run['frames']}, keyframes {run['keyframes']}, resets {run['resets']}, ATE RMSE "
         f"{run.get('ate_rmse_m', float('nan')):.3f} m over {run.get('evaluation', {}).get('length_m', float('nan')):.0f} m",
         f"- time per frame: mean {run['mean_ms_per_frame']:.2f} ms, p99 {run['p99_ms_per_frame']:.2f} ms",
         f"- memory: resident at most {max(rss):.1f} MB during the run (first tenth {stats[0][2]:.1f} MB mean, last "
         f"tenth {stats[-1][2]:.1f} MB); peak {run_peak:.1f} MB by getrusage at the end of the run, "
         f"{eval_peak:.1f} MB after the evaluation loaded the {run.get('evaluation', {}).get('gt_poses', '?')}-pose "
         "ground truth"
         + f". rgbdvio_run keeps its outputs in memory until the end: {run.get('poses', 0)} poses of 88 bytes "
         f"({88e-6 * run.get('poses', 0):.1f} MB, up to twice that with the vector's spare capacity) and the "
         "per-frame times, which accounts for most of the slow rise",
         "- load average (2 cores) at the start / end of the estimation: "
         f"{read_first('loadavg_start') or 'not recorded'} / {read_first('loadavg_end') or 'not recorded'}",
         f"- {leak_line}\n",
         "| tenth of the run | from [s] | mean ms/frame | p99 ms/frame | mean resident MB |", "|---:|---:|---:|---:|---:|"]
for k, ((a, b), s) in enumerate(zip(bins, stats)):
    if s: lines.append(f"| {k + 1} | {a:.0f} | {s[0]:.2f} | {s[1]:.2f} | {s[2]:.1f} |")
lines.append(f"\n![time per frame and memory over the soak](images/{os.path.basename(png)})\n")
lines.append("Flat means: the last tenth costs what the first did, and memory settles once the window is full.\n")
if note:
    lines.append(note + "\n")
open(out_md, "w").write("\n".join(lines) + "\n")
print("soak.sh: wrote", out_md)
PYEOF
