#!/usr/bin/python3
"""The benchmark suite's jobs, one command each, as benchmarks/Snakefile runs them
(docs/benchmarks.md): the gravity of a real trajectory, one simulated sequence, one estimator
job (a single rgbdvio_run, or several runs over one reading with --batch) and one trajectory
figure. Each writes the files its rule declares and nothing else; the records it writes are
what benchmarks/suite_report.py reads.

    suite_jobs.py gravity --bin BIN --trajectory GT.tum --peer PEER.csv --out G.txt
    suite_jobs.py simulate --bin BIN --name NAME --out DIR --record DIR.json [--gravity-file G.txt]
                           [--shown-root SHARED] -- RGBDVIO_SIM_ARGUMENTS...
    suite_jobs.py estimate --bin BIN --sequence DIR --record SIM.json --spec JOB --out RUN_DIR
    suite_jobs.py plot --bin BIN --sequence DIR --run RUN_DIR --tag rgbdvio --out PNG

Only the standard library is used.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(cmd, timeout=None):
    """Runs a command; returns (exit code, stdout, stderr, seconds). Timeout -> code 124."""
    t0 = time.time()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        return p.returncode, p.stdout, p.stderr, time.time() - t0
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
        err = e.stderr.decode() if isinstance(e.stderr, bytes) else (e.stderr or "")
        return 124, out, err + "\ntimeout", time.time() - t0


def tool(bin_dir, name):
    path = os.path.join(bin_dir, name)
    if not os.access(path, os.X_OK):
        sys.exit(f"suite_jobs: {path} not found: build the project first (cmake --build build -j2)")
    return path


def peak_child_mb():
    """Peak resident memory of the programs this job ran (the largest), for a cluster's requests."""
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0


def write_json(path, data):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1)
    os.replace(tmp, path)


# ---- gravity ------------------------------------------------------------------------------
def cmd_gravity(a):
    """Gravity in the GT frame from VINS-Mono's gravity-aligned estimate of the real recording;
    an empty file (the sequence is held upright) when the estimate cannot give it."""
    code, out, err, _ = run([tool(a.bin, "rgbdvio_sim"), "--gravity-from-peer", a.peer, "--trajectory", a.trajectory])
    lines = out.strip().splitlines()
    if code != 0 or not lines:
        log(f"suite_jobs: gravity from {a.peer} failed ({err.strip()}); held upright")
        lines = [""]
    with open(a.out, "w") as f:
        f.write(lines[0] + "\n")
    return 0


# ---- one simulated sequence ----------------------------------------------------------------
def cmd_simulate(a):
    args = list(a.sim_args)
    if args and args[0] == "--":
        args = args[1:]
    gravity = None
    if a.gravity_file:
        gravity = open(a.gravity_file).read().strip() or None
    # The order of the arguments is the one the report shows: seed, quiet, motion, gravity,
    # duration, config.
    shown = list(args)
    if gravity:
        at = next((i for i, x in enumerate(shown) if x in ("--duration", "--config")), len(shown))
        shown[at:at] = ["--gravity", gravity]
    started = time.time()
    code, out, err, secs = run([tool(a.bin, "rgbdvio_sim")] + shown + ["--out", a.out])
    if code != 0:
        sys.exit(f"suite_jobs: rgbdvio_sim failed for {a.name}: {err.strip()[-500:]}")

    def shown_path(arg):  # as the report shows a command: the data folder and the repository relative
        if a.shown_root and arg.startswith(a.shown_root + os.sep):
            return a.shown_label + arg[len(a.shown_root):]
        if a.repo and arg.startswith(a.repo + os.sep):
            return os.path.relpath(arg, a.repo)
        return arg

    seq = {"name": a.name}
    if "--trajectory" in args:
        seq["trajectory"] = args[args.index("--trajectory") + 1]
    if "--builtin" in args:
        seq["builtin"] = args[args.index("--builtin") + 1]
    seq["duration"] = float(args[args.index("--duration") + 1]) if "--duration" in args else None
    if gravity:
        seq["gravity"] = gravity
    seq["path"] = a.out
    seq["sim_command"] = "rgbdvio_sim " + " ".join(shown_path(c) for c in shown)
    with open(os.path.join(a.out, "cam0", "data.csv")) as f:  # frames listed (the csv has a header line)
        seq["frames"] = sum(1 for _ in f) - 1
    seq["sim_seconds"] = secs
    seq["sim_started"] = started
    seq["sim_finished"] = time.time()
    seq["sim_peak_mb"] = peak_child_mb()
    write_json(a.record, seq)
    log(f"sequence {a.name}: generated in {secs:.0f} s")
    return 0


# ---- one estimator job ---------------------------------------------------------------------
def cmd_estimate(a):
    """JOB (JSON): {"runs": [[tag, key, [arguments...]], ...]}. One run is one rgbdvio_run; several
    are one rgbdvio_run --batch over one reading of the sequence (each frame decoded once for
    all). Writes RUN_DIR/TAG.{tum,json,timing.csv} and RUN_DIR/records.json."""
    spec = json.loads(a.spec)
    runs = spec["runs"]
    seq = json.load(open(a.record))
    os.makedirs(a.out, exist_ok=True)
    run_tool = tool(a.bin, "rgbdvio_run")
    duration = seq.get("duration") or 200.0
    base = {tag: os.path.join(a.out, tag) for tag, _, _ in runs}
    started = time.time()
    records = []
    if len(runs) == 1:
        tag, key, extra = runs[0]
        b = base[tag]
        cmd = [run_tool, a.sequence, "--out", b + ".tum", "--json", b + ".json", "--timing-csv",
               b + ".timing.csv", "--quiet"] + extra
        code, out, err, secs = run(cmd, timeout=max(300.0, 20.0 * duration))
        result = {"sequence": seq["name"], "tag": tag, "exit_code": code, "wall_s": secs,
                  "command": "rgbdvio_run SEQ " + " ".join(extra)}
        if os.path.exists(b + ".json") and code in (0, 3):
            try:
                result.update(json.load(open(b + ".json")))
            except json.JSONDecodeError as e:
                result["error"] = f"bad JSON: {e}"
        if code not in (0, 3):
            result["error"] = err.strip()[-400:]
        records.append((key, result))
        ates = f"{tag} {result.get('ate_rmse_m', float('nan')):.4f}"
    else:
        batch_file = os.path.join(a.out, "batch.txt")
        with open(batch_file, "w") as f:
            for tag, _, extra in runs:
                b = base[tag]
                f.write(" ".join(extra + ["--out", b + ".tum", "--json", b + ".json", "--timing-csv",
                                          b + ".timing.csv"]) + "\n")
        cmd = [run_tool, a.sequence, "--batch", batch_file, "--quiet"]
        code, out, err, secs = run(cmd, timeout=max(600.0, 10.0 * duration * len(runs)))
        for tag, key, extra in runs:
            b = base[tag]
            result = {"sequence": seq["name"], "tag": tag, "wall_s": secs, "batch_runs": len(runs),
                      "command": "rgbdvio_run SEQ " + " ".join(extra) + f" (one of {len(runs)} runs of a --batch)"}
            if code in (0, 3) and os.path.exists(b + ".json"):
                try:
                    result.update(json.load(open(b + ".json")))
                    result["exit_code"] = 0 if result.get("poses", 0) > 0 else 3
                except json.JSONDecodeError as e:
                    result["exit_code"] = 2
                    result["error"] = f"bad JSON: {e}"
            else:
                result["exit_code"] = code if code not in (0, 3) else 2
                result["error"] = err.strip()[-400:]
            records.append((key, result))
        ates = ", ".join(f"{r['tag']} {r.get('ate_rmse_m', float('nan')):.4f}" for _, r in records[:4])
        ates += " ..." if len(records) > 4 else ""
    for key, result in records:
        result["timing_csv"] = base[result["tag"]] + ".timing.csv"
        result["trajectory"] = base[result["tag"]] + ".tum"
        result["key"] = key
        result["started"] = started
        result["job_peak_mb"] = peak_child_mb()
    write_json(os.path.join(a.out, "records.json"), [r for _, r in records])
    log(f"{seq['name']}: {len(runs)} run{'s' if len(runs) > 1 else ''}, exit {code}, ATE {ates} m, {secs:.0f} s")
    return 0


# ---- one trajectory figure -----------------------------------------------------------------
def cmd_plot(a):
    """Top view of the aligned estimate and its error over time (rgbdvio_eval --plot)."""
    records = json.load(open(os.path.join(a.run, "records.json")))
    r = next(r for r in records if r["tag"] == a.tag)
    if r.get("poses", 0) < 3:
        sys.exit(f"suite_jobs: {r['sequence']} {a.tag}: {r.get('poses', 0)} poses (exit {r['exit_code']}): "
                 f"no trajectory to plot")
    code, out, err, _ = run([tool(a.bin, "rgbdvio_eval"), os.path.join(a.sequence, "groundtruth.tum"),
                             r["trajectory"], "--plot", a.out])
    if code != 0:
        sys.exit(f"suite_jobs: rgbdvio_eval --plot failed for {r['sequence']}: {err.strip()[-400:]}")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    g = sub.add_parser("gravity")
    g.add_argument("--bin", required=True)
    g.add_argument("--trajectory", required=True)
    g.add_argument("--peer", required=True)
    g.add_argument("--out", required=True)
    s = sub.add_parser("simulate")
    s.add_argument("--bin", required=True)
    s.add_argument("--name", required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--record", required=True)
    s.add_argument("--gravity-file")
    s.add_argument("--shown-root", help="a folder the report shows as --shown-label")
    s.add_argument("--shown-label", default="$RGBDVIO_SHARED_DIR")
    s.add_argument("--repo", help="the repository: paths inside it are shown relative")
    s.add_argument("sim_args", nargs=argparse.REMAINDER)
    e = sub.add_parser("estimate")
    e.add_argument("--bin", required=True)
    e.add_argument("--sequence", required=True)
    e.add_argument("--record", required=True)
    e.add_argument("--spec", required=True, help="the job as JSON")
    e.add_argument("--out", required=True)
    p = sub.add_parser("plot")
    p.add_argument("--bin", required=True)
    p.add_argument("--sequence", required=True)
    p.add_argument("--run", required=True)
    p.add_argument("--tag", default="rgbdvio")
    p.add_argument("--out", required=True)
    a = ap.parse_args()
    return {"gravity": cmd_gravity, "simulate": cmd_simulate, "estimate": cmd_estimate, "plot": cmd_plot}[a.command](a)


if __name__ == "__main__":
    sys.exit(main())
