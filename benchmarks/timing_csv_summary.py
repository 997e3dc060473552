#!/usr/bin/env python3
"""Per-interval summary of an `rgbdvio_run --timing-csv` file: whether time per frame, the map
stage and memory grow over a long run.

  /usr/bin/python3 benchmarks/timing_csv_summary.py TIMING.csv [--interval-s 60]

Per interval: mean ms per frame and of the front end, the map stage (map reuse) and the window
optimization per keyframe, the map stage against the front end of the same frames, and the
resident memory range. Standard library only.
"""
import argparse
import csv
import statistics


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("--interval-s", type=float, default=60.0)
    args = ap.parse_args()
    rows = list(csv.DictReader(open(args.csv)))
    if not rows:
        raise SystemExit(f"{args.csv}: no rows")
    end = max(float(r["t_s"]) for r in rows)
    print("| from [s] | frames | mean ms/frame | front end | map per keyframe | optimization per keyframe "
          "| map / front end | resident MB |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    start = 0.0
    while start <= end:
        seg = [r for r in rows if start <= float(r["t_s"]) < start + args.interval_s]
        start += args.interval_s
        if not seg:
            continue
        kf = [r for r in seg if r["keyframe"] == "1"]
        mapped = [float(r.get("map_ms") or 0.0) for r in kf]
        front = statistics.mean(float(r["frontend_ms"]) for r in seg)
        map_mean = statistics.mean(mapped) if mapped else 0.0
        opt = statistics.mean(float(r["optimization_ms"]) for r in kf) if kf else 0.0
        mem = [float(r["resident_mb"]) for r in seg]
        print(f"| {start - args.interval_s:.0f} | {len(seg)} | {statistics.mean(float(r['total_ms']) for r in seg):.1f} "
              f"| {front:.1f} | {map_mean:.2f} | {opt:.1f} | {map_mean / front:.2f} | {min(mem):.0f}–{max(mem):.0f} |")


if __name__ == "__main__":
    main()
