#!/usr/bin/python3
"""The benchmark suite: simulated sequences from every VCU-RVI ground-truth trajectory and the
built-in ones, every estimator mode on each, the initialization comparison, speed and memory,
and the fault campaign; writes results.md, results.json and figures.

    /usr/bin/python3 benchmarks/run_suite.py              # full suite -> docs/results.md
    /usr/bin/python3 benchmarks/run_suite.py --quick      # CI subset -> build/suite_quick/

Sequences are cached (build/bench_cache/) under a key made of the simulator binary, its
library and its arguments, so a second run only re-runs the estimator. Only the standard library is required;
figures need matplotlib (Debian: python3-matplotlib) and are skipped with a note without it.
"""

import argparse
import concurrent.futures
import hashlib
import json
import os
import shutil
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODES = ["rgbdvio", "fixed_depth", "no_depth", "epnp_init"]
BUILTINS = ["handheld_loop", "figure_eight", "static_start"]

# The fault campaign: (name, rgbdvio_run arguments). Times are seconds from the first event.
FAULTS = [
    ("none", []),
    ("single frame drops 5 %", ["--faults", "drop_p=0.05"]),
    ("frame burst 1 s", ["--faults", "drop=12:13"]),
    ("depth outage 5 s", ["--faults", "depth_outage=8:13"]),
    ("blank wall 1.5 s", ["--faults", "blank=14:15.5"]),
    ("blank wall 3 s (loss)", ["--faults", "blank=14:17"]),
    ("IMU gap 0.1 s", ["--faults", "imu_gap=10:10.1"]),
    ("IMU gap 0.5 s (bridged)", ["--faults", "imu_gap=10:10.5"]),
    ("IMU gap 1.5 s (bridged)", ["--faults", "imu_gap=10:11.5"]),
    ("IMU gap 4 s (bridged)", ["--faults", "imu_gap=10:14"]),
    ("IMU gap 6 s (loss)", ["--faults", "imu_gap=10:16"]),
    ("stamp jitter 2 ms / 0.5 ms", ["--faults", "frame_jitter_ms=2,imu_jitter_ms=0.5"]),
    ("time offset 10 ms", ["--faults", "td_ms=10"]),
    ("time offset 10 ms, estimated", ["--faults", "td_ms=10", "--estimate-td"]),
    ("time offset 30 ms", ["--faults", "td_ms=30"]),
    ("time offset 30 ms, estimated", ["--faults", "td_ms=30", "--estimate-td"]),
    ("extrinsic rotation 1 deg", ["--faults", "extrinsic_deg=1"]),
    ("extrinsic rotation 2 deg", ["--faults", "extrinsic_deg=2"]),
    ("extrinsic rotation 2 deg, calibrated online", ["--faults", "extrinsic_deg=2", "--estimate-extrinsic"]),
    ("extrinsic rotation 5 deg, calibrated online", ["--faults", "extrinsic_deg=5", "--estimate-extrinsic"]),
    ("no extrinsic error, calibrated online", ["--estimate-extrinsic"]),
    ("depth scale +1 %", ["--faults", "depth_scale=0.01"]),
    ("depth scale +2 %", ["--faults", "depth_scale=0.02"]),
    ("depth scale +1 %, estimated", ["--faults", "depth_scale=0.01", "--estimate-depth-scale"]),
    ("depth scale +2 %, estimated", ["--faults", "depth_scale=0.02", "--estimate-depth-scale"]),
    ("depth scale -2 %, estimated", ["--faults", "depth_scale=-0.02", "--estimate-depth-scale"]),
    ("no depth scale error, estimated", ["--estimate-depth-scale"]),
    ("motion blur 6 px", ["--faults", "blur_px=6"]),
]
QUICK_FAULTS = ["none", "frame burst 1 s", "blank wall 3 s (loss)", "time offset 30 ms"]

print_lock = threading.Lock()


def log(msg):
    with print_lock:
        print(msg, flush=True)


def file_digest(path):
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def run(cmd, timeout=None, cwd=ROOT, env=None):
    """Runs a command; returns (exit code, stdout, stderr, seconds). Timeout → code 124."""
    t0 = time.time()
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
        return p.returncode, p.stdout, p.stderr, time.time() - t0
    except subprocess.TimeoutExpired as e:
        return 124, e.stdout or "", (e.stderr or "") + "\ntimeout", time.time() - t0


class Suite:
    def __init__(self, args):
        self.args = args
        self.bin = os.path.join(os.path.abspath(args.build), "bin")
        self.shared = os.path.abspath(args.shared)
        self.cache = os.path.abspath(args.cache)
        self.out = os.path.abspath(args.out_dir)
        self.fig_dir = os.path.join(self.out, "images", "results")
        self.runs_dir = os.path.join(self.cache, "runs-quick" if args.quick else "runs")
        for d in (self.cache, self.out, self.fig_dir, self.runs_dir):
            os.makedirs(d, exist_ok=True)
        for tool in ("rgbdvio_sim", "rgbdvio_run", "rgbdvio_eval"):
            if not os.access(os.path.join(self.bin, tool), os.X_OK):
                sys.exit(f"run_suite: {self.bin}/{tool} not found: build the project first (cmake --build build -j2)")
        self.sim_digest = self.simulator_digest()
        self.done = 0
        self.total = 0
        self.t_start = time.time()

    def simulator_digest(self):
        """Digest of what decides a simulated sequence: the rgbdvio_sim program and the simulator
        library it loads (librgbdvio_sim.so, next to bin/ in a build tree or in lib/ of an
        install), so that a change of the renderer invalidates the cached sequences."""
        h = hashlib.sha1(file_digest(os.path.join(self.bin, "rgbdvio_sim")).encode())
        root = os.path.dirname(self.bin)
        for d in (root, os.path.join(root, "lib"), os.path.join(root, "lib64")):
            lib = os.path.join(d, "librgbdvio_sim.so")
            if os.path.exists(lib):
                h.update(file_digest(os.path.realpath(lib)).encode())
                break
        return h.hexdigest()

    def shown_path(self, arg):
        """A command's argument as the docs show it: ../shared and the repository relative."""
        if arg.startswith(self.shared):
            return "../shared" + arg[len(self.shared):]
        if self.args.sim_config and arg == self.args.sim_config:
            return os.path.relpath(arg, ROOT)
        return arg

    def noise_phrase(self):
        if not self.args.sim_config:
            return "with the simulator's default realistic noise (docs/simulator.md)"
        return f"with the simulator's defaults changed by `--config {self.shown_path(self.args.sim_config)}`"

    def progress(self, what):
        self.done += 1
        log(f"[{self.done}/{self.total}] {what}  ({time.time() - self.t_start:.0f} s elapsed)")

    # ---- sequences ----------------------------------------------------------------------
    def sequence_list(self):
        gt_dir = os.path.join(self.shared, "data", "vcu-rvi", "groundtruth")
        seqs = []
        vcu = sorted(f[:-4] for f in os.listdir(gt_dir) if f.endswith(".tum")) if os.path.isdir(gt_dir) else []
        if not vcu:
            log(f"run_suite: {gt_dir} not found: VCU-RVI sequences skipped, built-in trajectories only")
        if self.args.quick:
            seqs.append({"name": "handheld_loop", "builtin": "handheld_loop", "duration": 20.0})
            if "lab_simple1" in vcu:
                seqs.append({"name": "lab_simple1", "trajectory": os.path.join(gt_dir, "lab_simple1.tum"),
                             "duration": 20.0})
            return seqs
        for name in vcu:
            seqs.append({"name": name, "trajectory": os.path.join(gt_dir, name + ".tum"), "duration": None})
        for name in BUILTINS:
            seqs.append({"name": name, "builtin": name, "duration": 60.0})
        if self.args.only:
            keep = set(self.args.only.split(","))
            seqs = [s for s in seqs if s["name"] in keep]
        return seqs

    def gravity(self, seq):
        """Gravity in the GT frame from VINS-Mono's gravity-aligned estimate of the real recording."""
        peer = os.path.join(self.shared, "data", "vcu-rvi", "peers", "vins-mono", seq["name"] + ".csv")
        if "trajectory" not in seq or not os.path.exists(peer):
            return None
        code, out, err, _ = run([os.path.join(self.bin, "rgbdvio_sim"), "--gravity-from-peer", peer,
                                 "--trajectory", seq["trajectory"]])
        if code != 0:
            log(f"run_suite: gravity of {seq['name']} from {peer} failed ({err.strip()}); held upright")
            return None
        return out.strip().splitlines()[0]

    def simulate(self, seq):
        cmd = [os.path.join(self.bin, "rgbdvio_sim"), "--seed", str(self.args.seed), "--quiet"]
        if "trajectory" in seq:
            cmd += ["--trajectory", seq["trajectory"]]
            g = self.gravity(seq)
            if g:
                cmd += ["--gravity", g]
                seq["gravity"] = g
        else:
            cmd += ["--builtin", seq["builtin"]]
        if seq["duration"]:
            cmd += ["--duration", str(seq["duration"])]
        keyed = self.sim_digest + " ".join(cmd[1:])
        if self.args.sim_config:
            # The key holds the file's content, not its name: an edited config is a new sequence.
            cmd += ["--config", self.args.sim_config]
            keyed += " config " + file_digest(self.args.sim_config)
        key = hashlib.sha1(keyed.encode()).hexdigest()[:16]
        folder = os.path.join(self.cache, f"{seq['name']}-{key}")
        seq["path"] = folder
        seq["sim_command"] = "rgbdvio_sim " + " ".join(self.shown_path(c) for c in cmd[1:])
        if os.path.exists(os.path.join(folder, ".complete")):
            self.progress(f"sequence {seq['name']}: cached")
            return
        shutil.rmtree(folder, ignore_errors=True)
        code, out, err, secs = run(cmd + ["--out", folder])
        if code != 0:
            raise RuntimeError(f"rgbdvio_sim failed for {seq['name']}: {err.strip()[-500:]}")
        open(os.path.join(folder, ".complete"), "w").write(key + "\n")
        seq["sim_seconds"] = secs
        self.progress(f"sequence {seq['name']}: generated in {secs:.0f} s")

    # ---- estimator runs -----------------------------------------------------------------
    def estimate(self, seq, tag, extra):
        base = os.path.join(self.runs_dir, f"{seq['name']}.{tag}")
        cmd = [os.path.join(self.bin, "rgbdvio_run"), seq["path"], "--out", base + ".tum", "--json",
               base + ".json", "--timing-csv", base + ".timing.csv", "--quiet"] + extra
        duration = seq.get("duration") or 200.0
        code, out, err, secs = run(cmd, timeout=max(300.0, 20.0 * duration))
        result = {"sequence": seq["name"], "tag": tag, "exit_code": code, "wall_s": secs,
                  "command": "rgbdvio_run SEQ " + " ".join(extra)}
        if os.path.exists(base + ".json") and code in (0, 3):
            try:
                result.update(json.load(open(base + ".json")))
            except json.JSONDecodeError as e:
                result["error"] = f"bad JSON: {e}"
        if code not in (0, 3):
            result["error"] = err.strip()[-400:]
        result["timing_csv"] = base + ".timing.csv"
        result["trajectory"] = base + ".tum"
        ate = result.get("ate_rmse_m")
        self.progress(f"{seq['name']} {tag}: exit {code}, ATE {ate if ate is None else round(ate, 4)} m, {secs:.0f} s")
        return result

    def estimate_batch(self, seq, runs):
        """Several runs over one reading of the sequence (rgbdvio_run --batch): each frame is
        decoded once for all of them. runs: [(tag, extra arguments)]; returns {tag: result}."""
        bases = {tag: os.path.join(self.runs_dir, f"{seq['name']}.{tag}") for tag, _ in runs}
        batch_file = os.path.join(self.runs_dir, f"{seq['name']}.batch-{runs[0][0]}.txt")
        with open(batch_file, "w") as f:
            for tag, extra in runs:
                b = bases[tag]
                f.write(" ".join(extra + ["--out", b + ".tum", "--json", b + ".json", "--timing-csv",
                                          b + ".timing.csv"]) + "\n")
        for b in bases.values():
            if os.path.exists(b + ".json"):
                os.remove(b + ".json")
        duration = seq.get("duration") or 200.0
        cmd = [os.path.join(self.bin, "rgbdvio_run"), seq["path"], "--batch", batch_file, "--quiet"]
        code, out, err, secs = run(cmd, timeout=max(600.0, 10.0 * duration * len(runs)))
        results = {}
        for tag, extra in runs:
            base = bases[tag]
            result = {"sequence": seq["name"], "tag": tag, "wall_s": secs, "batch_runs": len(runs),
                      "command": "rgbdvio_run SEQ " + " ".join(extra) + f" (one of {len(runs)} runs of a --batch)"}
            if code in (0, 3) and os.path.exists(base + ".json"):
                try:
                    result.update(json.load(open(base + ".json")))
                    result["exit_code"] = 0 if result.get("poses", 0) > 0 else 3
                except json.JSONDecodeError as e:
                    result["exit_code"] = 2
                    result["error"] = f"bad JSON: {e}"
            else:
                result["exit_code"] = code if code not in (0, 3) else 2
                result["error"] = err.strip()[-400:]
            result["timing_csv"] = base + ".timing.csv"
            result["trajectory"] = base + ".tum"
            results[tag] = result
        ates = ", ".join(f"{t} {results[t].get('ate_rmse_m', float('nan')):.4f}" for t, _ in runs[:4])
        self.progress(f"{seq['name']}: batch of {len(runs)} runs, exit {code}, ATE {ates}"
                      f"{' ...' if len(runs) > 4 else ''} m, {secs:.0f} s")
        return results

    # ---- the whole suite ----------------------------------------------------------------
    def main(self):
        seqs = self.sequence_list()
        faults = [f for f in FAULTS if not self.args.quick or f[0] in QUICK_FAULTS]
        fault_seqs = seqs[:1] if self.args.quick else [s for s in seqs if s["name"] in
                                                       ("handheld_loop", "lab_simple1")]
        # Runs that read the same sequence share one decoding (rgbdvio_run --batch): the full
        # mode runs alone (its timings are table 4's), the three ablations together, the faults
        # together. Longest jobs first, so that no long one starts last.
        fault_tag = lambda name: "fault-" + "".join(c if c.isalnum() else "_" for c in name)
        self.total = len(seqs) + 2 * len(seqs) + len(fault_seqs) + 1
        log(f"run_suite: {len(seqs)} sequences x {len(MODES)} modes, {len(faults) - 1} faults on "
            f"{len(fault_seqs)} sequences, {self.args.jobs} jobs")
        pool = concurrent.futures.ThreadPoolExecutor(self.args.jobs)
        for f in [pool.submit(self.simulate, s) for s in seqs]:
            f.result()
        self.generation_s = time.time() - self.t_start
        self.generated = sum(1 for s in seqs if "sim_seconds" in s)
        if self.args.generate_only:
            log(f"run_suite: {len(seqs)} sequences ready in {self.cache}")
            return 0
        for s in seqs:  # frames listed (the csv has a header line)
            s["frames"] = sum(1 for _ in open(os.path.join(s["path"], "cam0", "data.csv"))) - 1
        work = []  # (cost in estimator-frames, submit function)
        for s in fault_seqs:
            runs = [(fault_tag(name), extra) for name, extra in faults[1:]]
            work.append((s["frames"] * len(runs), lambda s=s, runs=runs: ("faults", s, pool.submit(
                self.estimate_batch, s, runs))))
        for s in seqs:
            ablations = [(m, ["--mode", m]) for m in MODES[1:]]
            work.append((s["frames"] * len(ablations), lambda s=s, a=ablations: ("ablations", s, pool.submit(
                self.estimate_batch, s, a))))
            work.append((s["frames"], lambda s=s: ("rgbdvio", s, pool.submit(self.estimate, s, "rgbdvio",
                                                                                ["--mode", "rgbdvio"]))))
        work.append((seqs[0]["frames"], lambda: ("threads2", seqs[0], pool.submit(
            self.estimate, seqs[0], "threads2", ["--threads", "2"]))))
        submitted = [submit() for _, submit in sorted(work, key=lambda w: -w[0])]
        jobs = {}
        for kind, s, future in submitted:
            if kind == "faults":
                for name, _ in faults[1:]:
                    jobs[(s["name"], "fault:" + name)] = (future, fault_tag(name))
            elif kind == "ablations":
                for m in MODES[1:]:
                    jobs[(s["name"], m)] = (future, m)
            else:
                jobs[(s["name"], kind)] = (future, None)
        results = {k: (f.result() if tag is None else f.result()[tag]) for k, (f, tag) in jobs.items()}
        pool.shutdown()

        hpnp = None
        bench = os.path.join(self.bin, "bench_init_hpnp")
        if os.access(bench, os.X_OK):
            code, out, err, secs = run([bench, "--table_only", "--trials", "100" if self.args.quick else "400"])
            hpnp = out if code == 0 else None
        peers = None
        if os.path.isdir(os.path.join(self.shared, "data", "vcu-rvi", "peers")):
            tmp = os.path.join(self.cache, "peers.md")
            code, out, err, _ = run(["bash", "benchmarks/peer_table.sh", os.path.join(self.bin, "rgbdvio_eval"), tmp],
                                    env=dict(os.environ, RGBDVIO_SHARED_DIR=self.shared))
            peers = open(tmp).read() if code == 0 and os.path.exists(tmp) else None

        self.write_report(seqs, faults, fault_seqs, results, hpnp, peers,
                          {"seconds": time.time() - self.t_start, "date": time.strftime("%Y-%m-%d"),
                           "commit": git_commit(), "generation_s": self.generation_s, "generated": self.generated})
        return 1 if any(v["exit_code"] not in (0, 3) for v in results.values()) else 0

    def write_report(self, seqs, faults, fault_seqs, results, hpnp, peers, run_info):
        figures = self.figures(seqs, results)
        report = Report(self, seqs, faults, fault_seqs, results, hpnp, peers, figures, run_info)
        md_path = os.path.join(self.out, "results.md")
        open(md_path, "w").write(report.markdown())
        json.dump({"run": run_info, "sequences": seqs, "runs": [dict(v, key=list(k)) for k, v in results.items()],
                   "hpnp_table": hpnp, "peers_table": peers, "headline": report.headline},
                  open(os.path.join(self.out, "results.json"), "w"), indent=1)
        log(f"run_suite: wrote {md_path} ({run_info['seconds']:.0f} s of suite)")

    def report_only(self):
        """Rewrites results.md (and the figures) from results.json and the cached runs, without
        running anything: for changes to the report's wording or layout."""
        path = os.path.join(self.out, "results.json")
        if not os.path.exists(path):
            sys.exit(f"run_suite: {path} not found: run the suite first")
        data = json.load(open(path))
        results = {tuple(r["key"]): r for r in data["runs"]}
        seqs = data["sequences"]
        faults = [f for f in FAULTS if f[0] == "none" or any(k[1] == "fault:" + f[0] for k in results)]
        fault_seqs = [s for s in seqs if any(k[0] == s["name"] and k[1].startswith("fault:") for k in results)]
        run_info = data.get("run") or {"seconds": float("nan"), "date": "unknown", "commit": "unknown"}
        self.write_report(seqs, faults, fault_seqs, results, data.get("hpnp_table"), data.get("peers_table"), run_info)
        return 0

    # ---- figures ------------------------------------------------------------------------
    def figures(self, seqs, results):
        figs = {}
        for s in seqs:
            r = results.get((s["name"], "rgbdvio"))
            if r and r.get("poses", 0) >= 3:
                png = os.path.join(self.fig_dir, f"trajectory_{s['name']}.png")
                if not os.path.exists(r["trajectory"]) and os.path.exists(png):
                    figs["trajectory_" + s["name"]] = png  # --report-only without the cache: the run's own figure
                    continue
                code, _, _, _ = run([os.path.join(self.bin, "rgbdvio_eval"), os.path.join(s["path"], "groundtruth.tum"),
                                     r["trajectory"], "--plot", png])
                if code == 0:
                    figs["trajectory_" + s["name"]] = png
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            log("run_suite: matplotlib not installed (apt-get install python3-matplotlib): bar and histogram skipped")
            return figs
        names = [s["name"] for s in seqs]
        fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(names)), 4))
        width = 0.8 / len(MODES)
        for k, m in enumerate(MODES):
            vals = [results[(n, m)].get("ate_rmse_m", float("nan")) for n in names]
            ax.bar([i + (k - 1.5) * width for i in range(len(names))], vals, width, label=m)
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names, rotation=30, ha="right")
        ax.set_ylabel("ATE RMSE [m]")
        ax.set_title("ATE per sequence and mode (simulated sequences)")
        ax.legend()
        ax.grid(axis="y", alpha=0.3)
        fig.tight_layout()
        figs["ate_bars"] = os.path.join(self.fig_dir, "ate_bars.png")
        fig.savefig(figs["ate_bars"], dpi=110)
        plt.close(fig)

        totals = []
        for n in names:
            totals += [row["total_ms"] for row in read_timing(results[(n, "rgbdvio")].get("timing_csv"))]
        hist_png = os.path.join(self.fig_dir, "frame_time_hist.png")
        if not totals and os.path.exists(hist_png):
            figs["frame_time_hist"] = hist_png  # --report-only without the cache: the run's own figure
        elif totals:
            fig, ax = plt.subplots(figsize=(6, 3.5))
            ax.hist(totals, bins=80, range=(0, max(60.0, min(max(totals), 150.0))))
            ax.set_xlabel("time per frame [ms] (rgbdvio mode, all sequences)")
            ax.set_ylabel("frames")
            ax.set_yscale("log")
            ax.grid(alpha=0.3)
            fig.tight_layout()
            figs["frame_time_hist"] = os.path.join(self.fig_dir, "frame_time_hist.png")
            fig.savefig(figs["frame_time_hist"], dpi=110)
            plt.close(fig)
        return figs


def git_commit():
    code, out, _, _ = run(["git", "rev-parse", "--short", "HEAD"])
    if code != 0:
        return "unknown"
    dirty, _, _, _ = run(["git", "diff", "--quiet", "HEAD", "--", "src", "include"])
    return out.strip() + ("+local changes" if dirty != 0 else "")


def read_timing(path):
    rows = []
    if not path or not os.path.exists(path):
        return rows
    with open(path) as f:
        header = f.readline().strip().split(",")
        for line in f:
            vals = line.strip().split(",")
            row = dict(zip(header, vals))
            for k in ("total_ms", "frontend_ms", "optimization_ms", "marginalization_ms", "refinement_ms",
                      "resident_mb", "t_s"):
                row[k] = float(row[k])
            row["keyframe"] = row["keyframe"] == "1"
            rows.append(row)
    return rows


def pct(values, q):
    if not values:
        return float("nan")
    v = sorted(values)
    return v[min(len(v) - 1, int(q * (len(v) - 1) + 0.5))]


def mean(values):
    return sum(values) / len(values) if values else float("nan")


def fmt(v, digits=3):
    if v is None or v != v:
        return "—"
    return f"{v:.{digits}f}"


class Report:
    def __init__(self, suite, seqs, faults, fault_seqs, results, hpnp, peers, figures, run_info):
        self.s, self.seqs, self.faults, self.fault_seqs = suite, seqs, faults, fault_seqs
        self.r, self.hpnp, self.peers, self.figs = results, hpnp, peers, figures
        self.run_info = run_info
        self.headline = {}

    def rel(self, path):
        return os.path.relpath(path, self.s.out)

    def accuracy(self):
        lines = ["| sequence | length [m] | " + " | ".join(f"`{m}` ATE [m] (%)" for m in MODES) + " |",
                 "|---|---:|" + "---:|" * len(MODES)]
        per_mode = {m: [] for m in MODES}
        complete = []
        for s in self.seqs:
            length = None
            cells = []
            for m in MODES:
                r = self.r[(s["name"], m)]
                ate = r.get("ate_rmse_m")
                ev = r.get("evaluation") or {}
                length = length or ev.get("length_m")
                if ate is None:
                    cells.append("failed (exit %d)" % r["exit_code"] if r["exit_code"] != 3 else "never initialized")
                else:
                    pc = 100.0 * ate / ev["length_m"] if ev.get("length_m") else float("nan")
                    cells.append(f"{fmt(ate, 4)} ({fmt(pc, 2)})")
            lines.append(f"| {s['name']} | {fmt(length, 1)} | " + " | ".join(cells) + " |")
            if all(self.r[(s["name"], m)].get("ate_rmse_m") is not None for m in MODES):
                complete.append(s["name"])
                for m in MODES:
                    per_mode[m].append(self.r[(s["name"], m)]["ate_rmse_m"])
        means = {m: mean(per_mode[m]) for m in MODES}
        lines.append(f"| **mean** ({len(complete)} sequences where every mode ran) | | " +
                     " | ".join(f"**{fmt(means[m], 4)}**" for m in MODES) + " |")
        imp = []
        for m in MODES[1:]:
            if means[m] == means[m] and means[m] > 0:
                gain = 100.0 * (1.0 - means["rgbdvio"] / means[m])
                imp.append(f"`rgbdvio` vs `{m}`: {gain:+.1f} %")
                self.headline[f"improvement_over_{m}_percent"] = gain
        self.headline["mean_ate_m"] = means
        return "\n".join(lines) + "\n\nImprovement of the full mode in mean ATE (positive = full mode better): " + \
            "; ".join(imp) + ".\n\n" + self.accuracy_losses() + "\n"

    def accuracy_losses(self):
        """Where the full mode is not the best, and the 0.010 m yardstick (ATE <= 0.010 m)."""
        losses, within, ran = [], [], 0
        for s in self.seqs:
            full = self.r[(s["name"], "rgbdvio")].get("ate_rmse_m")
            if full is None:
                losses.append(f"{s['name']} (the full mode has no result)")
                continue
            ran += 1
            if full <= 0.010:
                within.append(s["name"])
            for m in MODES[1:]:
                other = self.r[(s["name"], m)].get("ate_rmse_m")
                if other is not None and other < full - 1e-4:  # 0.1 mm: a tie is no loss
                    losses.append(f"{s['name']} to `{m}` ({fmt(full, 4)} vs {fmt(other, 4)} m)")
        self.headline["sequences_within_10mm"] = f"{len(within)}/{ran}"
        out = (f"The full mode is within the 0.010 m yardstick on {len(within)} of {ran} sequences"
               + (f" ({', '.join(within)})" if within else "") + ". ")
        out += ("Where it loses: " + "; ".join(losses) + "." if losses else "It is the best mode on every sequence.")
        return out

    def init_table(self):
        lines = ["| sequence | `rgbdvio` (HPnP) time to init [s] | attempts | `epnp_init` (EPnP) time to init [s] |",
                 "|---|---:|---:|---:|"]
        for s in self.seqs:
            a, b = self.r[(s["name"], "rgbdvio")], self.r[(s["name"], "epnp_init")]
            ta = a.get("time_to_init_s")
            tb = b.get("time_to_init_s")
            lines.append(f"| {s['name']} | {fmt(ta, 2) if ta is not None and ta >= 0 else 'never'} | "
                         f"{a.get('init_attempts', '—')} | {fmt(tb, 2) if tb is not None and tb >= 0 else 'never'} |")
        out = "\n".join(lines) + "\n"
        if self.hpnp:
            out += "\nTwo-view problems (`bench_init_hpnp --table_only`), success = rotation error < 1° and " \
                   "translation direction/scale error as the tool states:\n\n" + self.hpnp.strip() + "\n"
        return out

    def speed(self):
        stage = {k: [] for k in ("total_ms", "frontend_ms", "optimization_ms", "marginalization_ms", "refinement_ms")}
        rtf, mem, seconds, est = [], [], 0.0, 0.0
        for s in self.seqs:
            r = self.r[(s["name"], "rgbdvio")]
            rows = read_timing(r.get("timing_csv"))
            for row in rows:
                stage["total_ms"].append(row["total_ms"])
                stage["frontend_ms"].append(row["frontend_ms"])
                if row["keyframe"] and row["optimization_ms"] > 0:
                    stage["optimization_ms"].append(row["optimization_ms"])
                if row["marginalization_ms"] > 0:
                    stage["marginalization_ms"].append(row["marginalization_ms"])
                if row["refinement_ms"] > 0:
                    stage["refinement_ms"].append(row["refinement_ms"])
            if r.get("peak_memory_mb"):
                mem.append((r["peak_memory_mb"], s["name"], r.get("sequence_s", 0)))
            seconds += r.get("sequence_s", 0.0)
            est += r.get("estimator_s", 0.0)
        names = {"total_ms": "whole frame (front end + back end)", "frontend_ms": "front end",
                 "optimization_ms": "window optimization (per keyframe)",
                 "marginalization_ms": "marginalization (per keyframe)",
                 "refinement_ms": "non-keyframe refinement (per frame)"}
        lines = ["| stage | mean [ms] | p50 [ms] | p99 [ms] | count |", "|---|---:|---:|---:|---:|"]
        for k, v in stage.items():
            lines.append(f"| {names[k]} | {fmt(mean(v), 2)} | {fmt(pct(v, 0.5), 2)} | {fmt(pct(v, 0.99), 2)} | {len(v)} |")
        self.headline["mean_ms_per_frame"] = mean(stage["total_ms"])
        self.headline["mean_frontend_ms"] = mean(stage["frontend_ms"])
        self.headline["p99_keyframe_optimization_ms"] = pct(stage["optimization_ms"], 0.99)
        verdict = lambda ok: "met" if ok else "**not met**"
        targets = (f"Against the targets: whole frame mean ≤ 8 ms {verdict(mean(stage['total_ms']) <= 8.0)}; "
                   f"front end mean ≤ 4 ms and p99 ≤ 10 ms "
                   f"{verdict(mean(stage['frontend_ms']) <= 4.0 and pct(stage['frontend_ms'], 0.99) <= 10.0)} "
                   f"(measured in the suite: two jobs shared the two cores, this run with its decoding thread beside another run or a batch of runs).\n")
        rt = seconds / est if est > 0 else float("nan")
        self.headline["real_time_factor"] = rt
        out = "\n".join(lines) + "\n\n" + targets + "\n"
        out += f"Single-threaded, all sequences in `rgbdvio` mode: {fmt(seconds, 0)} s of data in {fmt(est, 1)} s of " \
               f"estimator time, real-time factor **{fmt(rt, 1)}×**.\n"
        if mem:
            worst = max(mem)
            self.headline["peak_memory_mb"] = worst[0]
            out += f"Peak resident memory: {fmt(worst[0], 1)} MB (on {worst[1]}, {fmt(worst[2], 0)} s).\n"
        t2 = self.r.get((self.seqs[0]["name"], "threads2"))
        t1 = self.r.get((self.seqs[0]["name"], "rgbdvio"))
        if t2 and t1 and t2.get("mean_ms_per_frame"):
            out += f"With the optimizer's threads on (`--threads 2`) on {self.seqs[0]['name']}: mean " \
                   f"{fmt(t2['mean_ms_per_frame'], 2)} ms per frame, p99 keyframe optimization " \
                   f"{fmt(t2.get('p99_keyframe_optimization_ms'), 1)} ms (single-threaded in the same suite run: " \
                   f"{fmt(t1['mean_ms_per_frame'], 2)} ms, {fmt(t1.get('p99_keyframe_optimization_ms'), 1)} ms).\n"
        return out

    def robustness(self):
        lines = ["| fault | " + " | ".join(f"{s['name']}: ATE [m] / lost [s] / resets" for s in self.fault_seqs) +
                 " | survived |", "|---|" + "---:|" * len(self.fault_seqs) + "---|"]
        survived_all, failed = 0, []
        for name, _ in self.faults:
            cells, ok = [], True
            for s in self.fault_seqs:
                r = self.r[(s["name"], "rgbdvio" if name == "none" else "fault:" + name)]
                # Survived: ended normally and tracking, with the trajectory still usable (ATE under
                # 10x that of the same sequence without the fault, and under 0.5 m).
                base = self.r[(s["name"], "rgbdvio")].get("ate_rmse_m")
                ate = r.get("ate_rmse_m")
                usable = ate is not None and ate < 0.5 and (base is None or ate < 10.0 * base)
                good = r["exit_code"] == 0 and r.get("final_status") in ("ok", "degraded_vio") and usable
                ok = ok and good
                if r["exit_code"] not in (0, 3):
                    cells.append(f"crash/hang (exit {r['exit_code']})")
                else:
                    cells.append(f"{fmt(r.get('ate_rmse_m'), 3)} / {fmt(r.get('lost_s'), 1)} / {r.get('resets', '—')}")
            survived_all += 1 if ok else 0
            if not ok:
                failed.append(name)
            lines.append(f"| {name} | " + " | ".join(cells) + f" | {'yes' if ok else '**no**'} |")
        self.headline["faults_survived"] = f"{survived_all}/{len(self.faults)}"
        return "\n".join(lines) + "\n\n" + (f"Not survived on every sequence: {', '.join(failed)}.\n" if failed else
                                             "Every fault was survived on every sequence.\n")

    def generation_text(self):
        made, total = self.run_info.get("generated"), len(self.seqs)
        if made is None:
            return ""
        if made == 0:
            return " (every sequence was cached)"
        cached = "" if made == total else f"; the other {total - made} were cached"
        return (f", of which {self.run_info['generation_s']:.0f} s went to simulating {made} of the {total} "
                f"sequences{cached}")

    def real_recording(self):
        """The table benchmarks/real_recording.py last wrote (docs/real_recording.json), with its
        own command and commit: it is measured apart from this suite."""
        path = os.path.join(ROOT, "docs", "real_recording.json")
        if not os.path.exists(path):
            return "Not measured: run `/usr/bin/python3 benchmarks/real_recording.py TUM_DIR` (docs/datasets.md).\n"
        from real_recording import table_markdown
        report = json.load(open(path))
        return (f"`{report['recording']}` converted by `rgbdvio_sim --from-recording`, measured by "
                f"`{report['command']}` at commit `{report['commit']}` on {report['date']} "
                f"([details](real_recording.md)):\n\n" + table_markdown(report) + "\n")

    def markdown(self):
        q = self.s.args.quick
        cmd = "/usr/bin/python3 benchmarks/run_suite.py" + (" --quick" if q else "")
        out = [f"# Results{' (quick subset)' if q else ''}\n",
               f"Generated by `{cmd}` on {self.run_info['date']} at commit `{self.run_info['commit']}` in "
               f"{self.run_info['seconds']:.0f} s{self.generation_text()} "
               f"(2-core Debian 12 VM; other jobs may have shared the machine). Every figure below comes from "
               f"that one run; rerun the command to regenerate the whole page. Sequences are simulated by "
               f"`rgbdvio_sim` (seed {self.s.args.seed}) from the real handheld VCU-RVI motion-capture "
               f"trajectories (gravity from VINS-Mono's estimate of the real recording) and the built-in "
               f"trajectories, {self.s.noise_phrase()}.\n",
               "## 1. Accuracy (simulated sequences)\n", self.accuracy(),
               "\nWhat it shows: the ATE RMSE (SE(3) Umeyama alignment, 20 ms association, the protocol of "
               "`evo_ape tum GT EST -a`) of every mode on every sequence. `fixed_depth` is VINS-RGBD's use of "
               "depth, `no_depth` monocular VIO after an RGB-D initialization, `epnp_init` the full method "
               "initialized by EPnP. Where a mode loses, the row says so; one seed per sequence. The same "
               "modes on real camera images are in section 6.\n"]
        if "ate_bars" in self.figs:
            out.append(f"\n![ATE per sequence and mode]({self.rel(self.figs['ate_bars'])})\n")
        traj = [k for k in self.figs if k.startswith("trajectory_")]
        if traj:
            out.append("\nTrajectories (top view, aligned) and error over time, `rgbdvio` mode: " +
                       ", ".join(f"[{k[len('trajectory_'):]}]({self.rel(self.figs[k])})" for k in traj) + ".\n")
        out.append("\n## 2. Peers on the real recordings (other systems, real data)\n")
        if self.peers:
            body = self.peers.split("\n", 1)[1] if self.peers.startswith("#") else self.peers
            out.append("These are **other systems on the real VCU-RVI recordings**, evaluated by this project's "
                       "evaluator (`benchmarks/peer_table.sh`); real data is harder than simulation, so they are a "
                       "reference, not a like-for-like comparison.\n\n" + body.strip() + "\n")
        else:
            out.append("`../shared/data/vcu-rvi/peers` not found: table skipped.\n")
        out += ["\n## 3. Initialization: HPnP vs EPnP\n", self.init_table(),
                "\nWhat it shows: time from the first frame to an accepted initialization on each sequence for the "
                "two initializers, and the success rate of the two solvers on randomized two-view problems as the "
                "number of features with depth shrinks.\n",
                "\n## 4. Speed and memory (this machine, one core unless stated)\n", self.speed()]
        if "frame_time_hist" in self.figs:
            out.append(f"\n![time per frame]({self.rel(self.figs['frame_time_hist'])})\n")
        out += ["\nWhat it shows: wall-clock time per stage measured inside the estimator (image decoding "
                "excluded), over every frame of every sequence in `rgbdvio` mode.\n",
                "\n## 5. Robustness (fault campaign)\n", self.robustness(),
                "\nWhat it shows: each fault injected by `rgbdvio_run --faults` (io/fault_injection.h) into the "
                "cached sequences; 'lost' is the time without a pose after the first initialization, 'survived' "
                "means the run ended normally and tracking at the end, with an ATE under 0.5 m and under 10x that "
                "of the same sequence without the fault. ATE is over the whole run, reset "
                "included (the new session is tied to the old one by dead reckoning), so a loss shows as a "
                "large ATE. Exact commands: `rgbdvio_run SEQ --faults SPEC` with the specs in "
                "`benchmarks/run_suite.py` (FAULTS).\n",
                "\n## 6. A real recording (real colour and depth, every mode)\n", self.real_recording(),
                "\n## Sequences\n", "| sequence | command |", "|---|---|"]
        out += [f"| {s['name']} | `{s['sim_command']}` |" for s in self.seqs]
        return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="CI subset: 2 short sequences, 4 faults (< 5 min)")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"), help="build folder with bin/ (default build)")
    ap.add_argument("--shared", default=os.environ.get("RGBDVIO_SHARED_DIR", os.path.join(ROOT, "..", "shared")))
    ap.add_argument("--cache", default=None, help="sequence cache (default BUILD/bench_cache)")
    ap.add_argument("--out-dir", default=None, help="where results.md goes (default docs/, quick: BUILD/suite_quick)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--generate-only", action="store_true", help="only simulate (fill the cache) and stop")
    ap.add_argument("--sim-config", default=None,
                    help="rgbdvio_sim --config FILE for every sequence (e.g. benchmarks/sim_configs/*.yaml); "
                         "use with --cache elsewhere than the default, whose folders the docs' commands glob")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite results.md from results.json and the cached runs (nothing is run)")
    ap.add_argument("--only", default="", help="comma-separated sequence names (full suite only)")
    args = ap.parse_args()
    args.cache = args.cache or os.path.join(args.build, "bench_cache")
    if args.sim_config:
        if not os.path.isfile(args.sim_config):
            ap.error(f"--sim-config {args.sim_config}: no such file")
        args.sim_config = os.path.abspath(args.sim_config)
    args.out_dir = args.out_dir or (os.path.join(args.build, "suite_quick") if args.quick else os.path.join(ROOT, "docs"))
    suite = Suite(args)
    return suite.report_only() if args.report_only else suite.main()


if __name__ == "__main__":
    sys.exit(main())
