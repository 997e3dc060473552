#!/usr/bin/env python3
"""Estimator settings over converted real recordings: every setting runs on every conversion
(`rgbdvio_run DIR --json` with the setting's options), and the table gives per cell the ATE,
the fraction of frames with a pose, the time to initialize (--time-to-init) and the resets, with the median ATE of each setting.

    /usr/bin/python3 benchmarks/real_camera_sweep.py --conversion ours1=/tmp/fr1_s1 \\
        --conversion ind1=/tmp/fr1_ind_s1 --setting base= \\
        --setting rs0="--set rolling_shutter_readout_s=0" [--jobs 2] [--out-dir DIR] [--markdown FILE]

A conversion is NAME=DIR, DIR a folder `rgbdvio_sim --from-recording` or
benchmarks/independent_tum_converter.py wrote (any dataset rgbdvio_run reads, also a simulated
one with its options: `sim11="sim:handheld_loop --sim-duration 20 --sim-seed 11"`). A setting is
NAME=OPTIONS, OPTIONS the rgbdvio_run options of the run (e.g. `--mode fixed_depth --set
key=value`; docs/options.md lists the keys). --jobs runs that many at once (at most 2). The
runs' trajectories, logs and JSON reports go to --out-dir (default: a folder under build/).
"""
import argparse
import concurrent.futures
import json
import os
import shlex
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pair(text, what):
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"a {what} is NAME=VALUE, got '{text}'")
    return name, value


def run_one(run, conv_name, conv_dir, set_name, options, out_dir):
    base = os.path.join(out_dir, f"{conv_name}.{set_name}")
    dataset = shlex.split(conv_dir)
    cmd = [run, dataset[0], "--quiet", "--out", base + ".tum", "--json", base + ".json"] + dataset[1:] + \
        shlex.split(options)
    t0 = time.time()
    with open(base + ".log", "w") as log:
        code = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    r = {"conversion": conv_name, "setting": set_name, "exit_code": code, "wall_s": time.time() - t0,
         "command": " ".join(shlex.quote(c) for c in cmd)}
    if os.path.exists(base + ".json"):
        d = json.load(open(base + ".json"))
        for k in ("frames", "poses", "resets", "time_to_init_s", "measured_pixel_sigma_px", "extrinsic_change_deg",
                  "extrinsic_change_mm", "estimator_s"):
            if k in d:
                r[k] = d[k]
        ate = (d.get("evaluation") or {}).get("ate_rmse_m")
        if ate is not None:
            r["ate_rmse_m"] = ate
    print(f"{conv_name} {set_name}: ATE {r.get('ate_rmse_m', float('nan')):.4f} m, "
          f"{r.get('resets', '?')} resets, exit {code}, {r['wall_s']:.0f} s", file=sys.stderr, flush=True)
    return r


def cell(r, time_to_init=False):
    if r is not None and r.get("exit_code") == 3:
        return "never initialized"
    if r is None or "ate_rmse_m" not in r:
        return "failed" if r is not None else "–"
    posed = 100.0 * r["poses"] / max(r["frames"], 1)
    text = f"{r['ate_rmse_m']:.4f} / {posed:.1f} %"
    if time_to_init and r.get("time_to_init_s") is not None:
        text += f" / init {r['time_to_init_s']:.2f} s"
    if r.get("resets"):
        text += f" / {r['resets']} reset" + ("s" if r["resets"] > 1 else "")
    return text


def markdown(results, conversions, settings, command, time_to_init=False):
    by = {(r["conversion"], r["setting"]): r for r in results}
    lines = [f"`{command}`", "",
             "ATE RMSE [m] / frames with a pose" + (" / time to initialize" if time_to_init else "") +
             " / resets (none: no reset)", "",
             "| setting | " + " | ".join(c for c, _ in conversions) + " | median ATE |",
             "|---|" + "---:|" * (len(conversions) + 1)]
    for s, opts in settings:
        values = [by[(c, s)]["ate_rmse_m"] for c, _ in conversions if "ate_rmse_m" in by.get((c, s), {})]
        med = f"{statistics.median(values):.4f}" if values else ""
        label = f"{s} (`{opts}`)" if opts else f"{s} (defaults)"
        lines.append(f"| {label} | " + " | ".join(cell(by.get((c, s)), time_to_init) for c, _ in conversions) + f" | {med} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--conversion", action="append", required=True, type=lambda t: pair(t, "conversion"),
                    help="NAME=DIR of a converted recording (repeat)")
    ap.add_argument("--setting", action="append", required=True, type=lambda t: pair(t, "setting"),
                    help="NAME=OPTIONS of rgbdvio_run (repeat; empty OPTIONS: the defaults)")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once, 1 or 2")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "build", "real_camera_sweep"))
    ap.add_argument("--markdown", default="", help="also write the table to this file")
    ap.add_argument("--time-to-init", action="store_true", help="each cell also gives the time to initialize")
    args = ap.parse_args()
    if args.jobs not in (1, 2):
        ap.error("--jobs must be 1 or 2")
    run = os.path.join(args.build, "bin", "rgbdvio_run")
    if not os.access(run, os.X_OK):
        ap.error(f"no rgbdvio_run at {run} (build it, or give --build)")
    for name, d in args.conversion:
        if not d.startswith("sim:") and not os.path.isfile(os.path.join(d, "calibration.yaml")):
            ap.error(f"conversion {name}: {d} has no calibration.yaml")
    names = [s for s, _ in args.setting]
    if len(set(names)) != len(names) or len({c for c, _ in args.conversion}) != len(args.conversion):
        ap.error("setting and conversion names must be unique")
    os.makedirs(args.out_dir, exist_ok=True)
    command = "/usr/bin/python3 benchmarks/real_camera_sweep.py " + " ".join(
        [f"--conversion {shlex.quote(c + '=' + d)}" for c, d in args.conversion] +
        [f"--setting {shlex.quote(s + '=' + o)}" for s, o in args.setting] + [f"--jobs {args.jobs}"] +
        (["--time-to-init"] if args.time_to_init else []))
    jobs = [(c, d, s, o) for s, o in args.setting for c, d in args.conversion]
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(lambda j: run_one(run, j[0], j[1], j[2], j[3], args.out_dir), jobs))
    json.dump({"command": command, "results": results}, open(os.path.join(args.out_dir, "sweep.json"), "w"), indent=1)
    text = markdown(results, args.conversion, args.setting, command, args.time_to_init)
    print(text)
    if args.markdown:
        open(args.markdown, "w").write(text)


if __name__ == "__main__":
    main()
