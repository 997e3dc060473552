#!/usr/bin/python3
"""The benchmark suite's report: docs/results.md, results.json and the figures, from the records
that benchmarks/Snakefile's jobs wrote (benchmarks/suite_jobs.py): the simulated sequences, every
estimator run, the initialization table and the peers' table. Nothing is run here but the
figures' drawing; the workflow passes the plan (which sequences, modes and faults, in the
report's order) as JSON:

    suite_report.py --plan PLAN.json

Needs matplotlib (Debian: python3-matplotlib) for the bar chart and the histogram.
"""

import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(cmd, cwd=ROOT):
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def git_commit():
    code, out, _ = run(["git", "rev-parse", "--short", "HEAD"])
    if code != 0:
        return "unknown"
    dirty, _, _ = run(["git", "diff", "--quiet", "HEAD", "--", "src", "include"])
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
    def __init__(self, plan, seqs, faults, fault_seqs, results, hpnp, peers, figures, run_info, sides=()):
        self.plan, self.seqs, self.faults, self.fault_seqs = plan, seqs, faults, fault_seqs
        self.r, self.hpnp, self.peers, self.figs = results, hpnp, peers, figures
        self.run_info = run_info
        self.headline = {}
        self.sides = [dict(side, headline={}) for side in sides]  # {name, sim_config, seqs, results}

    def noise_phrase(self):
        if not self.plan["sim_config"]:
            return "with the simulator's default realistic noise (docs/simulator.md)"
        return f"with the simulator's defaults changed by `--config {self.plan['sim_config']}`"

    def rel(self, path):
        return os.path.relpath(path, self.plan["out"])

    def accuracy(self, seqs=None, results=None, headline=None):
        """The accuracy table of every mode on every sequence (by default the report's own
        profile), its mean, the gains of the full mode and where it loses; figures into headline."""
        seqs = self.seqs if seqs is None else seqs
        results = self.r if results is None else results
        headline = self.headline if headline is None else headline
        lines = ["| sequence | length [m] | " + " | ".join(f"`{m}` ATE [m] (%)" for m in MODES) + " |",
                 "|---|---:|" + "---:|" * len(MODES)]
        per_mode = {m: [] for m in MODES}
        complete = []
        for s in seqs:
            length = None
            cells = []
            for m in MODES:
                r = results[(s["name"], m)]
                ate = r.get("ate_rmse_m")
                ev = r.get("evaluation") or {}
                length = length or ev.get("length_m")
                if ate is None:
                    cells.append("failed (exit %d)" % r["exit_code"] if r["exit_code"] != 3 else "never initialized")
                else:
                    pc = 100.0 * ate / ev["length_m"] if ev.get("length_m") else float("nan")
                    cells.append(f"{fmt(ate, 4)} ({fmt(pc, 2)})")
            lines.append(f"| {s['name']} | {fmt(length, 1)} | " + " | ".join(cells) + " |")
            if all(results[(s["name"], m)].get("ate_rmse_m") is not None for m in MODES):
                complete.append(s["name"])
                for m in MODES:
                    per_mode[m].append(results[(s["name"], m)]["ate_rmse_m"])
        means = {m: mean(per_mode[m]) for m in MODES}
        lines.append(f"| **mean** ({len(complete)} sequences where every mode ran) | | " +
                     " | ".join(f"**{fmt(means[m], 4)}**" for m in MODES) + " |")
        imp = []
        for m in MODES[1:]:
            if means[m] == means[m] and means[m] > 0:
                gain = 100.0 * (1.0 - means["rgbdvio"] / means[m])
                imp.append(f"`rgbdvio` vs `{m}`: {gain:+.1f} %")
                headline[f"improvement_over_{m}_percent"] = gain
        headline["mean_ate_m"] = means
        return "\n".join(lines) + "\n\nImprovement of the full mode in mean ATE (positive = full mode better): " + \
            "; ".join(imp) + ".\n\n" + self.accuracy_losses(seqs, results, headline) + "\n"

    def accuracy_losses(self, seqs, results, headline):
        """Where the full mode is not the best, the 0.010 m yardstick (ATE <= 0.010 m) and the
        share of sequences within 0.1 % of their path."""
        losses, within, within_path, ran = [], [], [], 0
        for s in seqs:
            r = results[(s["name"], "rgbdvio")]
            full = r.get("ate_rmse_m")
            if full is None:
                losses.append(f"{s['name']} (the full mode has no result)")
                continue
            ran += 1
            if full <= 0.010:
                within.append(s["name"])
            length = (r.get("evaluation") or {}).get("length_m")
            if length and full <= 0.001 * length:
                within_path.append(s["name"])
            for m in MODES[1:]:
                other = results[(s["name"], m)].get("ate_rmse_m")
                if other is not None and other < full - 1e-4:  # 0.1 mm: a tie is no loss
                    losses.append(f"{s['name']} to `{m}` ({fmt(full, 4)} vs {fmt(other, 4)} m)")
        headline["sequences_within_10mm"] = f"{len(within)}/{ran}"
        headline["sequences_within_0.1_percent"] = f"{len(within_path)}/{ran}"
        out = (f"The full mode is within the 0.010 m yardstick on {len(within)} of {ran} sequences"
               + (f" ({', '.join(within)})" if within else "") + f", and within 0.1 % of the path on "
               f"{len(within_path)} of {ran}. ")
        out += ("Where it loses: " + "; ".join(losses) + "." if losses else "It is the best mode on every sequence.")
        return out

    def side_accuracy(self):
        """One accuracy table per side profile: the same sequences, seed and modes."""
        out = []
        for side in self.sides:
            config = f"`--config {side['sim_config']}`" if side["sim_config"] else "the simulator's defaults"
            out += [f"\n### The same sequences on the `{side['name']}` profile\n",
                    f"The same trajectories and seed rendered with {config} (docs/simulator.md): every mode, "
                    "the same evaluation.\n",
                    self.accuracy(side["seqs"], side["results"], side["headline"])]
        return "\n".join(out)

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
        path = self.plan.get("real_recording")
        if not path or not os.path.exists(path):
            return "Not measured: run `/usr/bin/python3 benchmarks/real_recording.py TUM_DIR` (docs/datasets.md).\n"
        from real_recording import table_markdown
        report = json.load(open(path))
        return (f"`{report['recording']}` converted by `rgbdvio_sim --from-recording`, measured by "
                f"`{report['command']}` at commit `{report['commit']}` on {report['date']} "
                f"([details](real_recording.md)):\n\n" + table_markdown(report) + "\n")

    def markdown(self):
        q = self.plan["quick"]
        cmd = self.plan["command"]
        out = [f"# Results{' (quick subset)' if q else ''}\n",
               f"Generated by `{cmd}` on {self.run_info['date']} at commit `{self.run_info['commit']}` in "
               f"{self.run_info['seconds']:.0f} s{self.generation_text()} "
               f"(2-core Debian 12 VM; other jobs may have shared the machine). Every figure below comes from "
               f"that one run; rerun the command to regenerate the whole page. Sequences are simulated by "
               f"`rgbdvio_sim` (seed {self.plan['seed']}) from the real handheld VCU-RVI motion-capture "
               f"trajectories (gravity from VINS-Mono's estimate of the real recording) and the built-in "
               f"trajectories, {self.noise_phrase()}.\n",
               "## 1. Accuracy (simulated sequences)\n", self.accuracy(),
               "\nWhat it shows: the ATE RMSE (SE(3) Umeyama alignment, 20 ms association, the protocol of "
               "`evo_ape tum GT EST -a`) of every mode on every sequence. `fixed_depth` is VINS-RGBD's use of "
               "depth, `no_depth` monocular VIO after an RGB-D initialization, `epnp_init` the full method "
               "initialized by EPnP. Where a mode loses, the row says so; one seed per sequence. The same "
               "modes on real camera images are in section 6.\n", self.side_accuracy()]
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
                "`benchmarks/suite.yaml` (faults).\n",
                "\n## 6. A real recording (real colour and depth, every mode)\n", self.real_recording(),
                "\n## Sequences\n", "| sequence | command |", "|---|---|"]
        out += [f"| {s['name']} | `{s['sim_command']}` |" for s in self.seqs]
        return "\n".join(out) + "\n"




def figures(plan, seqs, results):
    """The trajectory figures the workflow drew (benchmarks/suite_jobs.py plot), then the bar
    chart of every mode's ATE and the histogram of the time per frame, drawn here."""
    figs = {"trajectory_" + s["name"]: plan["trajectory_figures"][s["name"]] for s in seqs}
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.exit("suite_report: matplotlib not installed (apt-get install python3-matplotlib)")
    names = [s["name"] for s in seqs]
    fig, ax = plt.subplots(figsize=(max(6, 1.3 * len(names)), 4))
    width = 0.8 / len(MODES)
    for k, m in enumerate(MODES):
        vals = [results[(n, m)].get("ate_rmse_m", float("nan")) for n in names]
        ax.bar([i + (k - (len(MODES) - 1) / 2) * width for i in range(len(names))], vals, width, label=m)
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, rotation=30, ha="right")
    ax.set_ylabel("ATE RMSE [m]")
    ax.set_title("ATE per sequence and mode (simulated sequences)")
    ax.legend()
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    figs["ate_bars"] = plan["ate_bars"]
    fig.savefig(figs["ate_bars"], dpi=110)
    plt.close(fig)

    totals = []
    for n in names:
        totals += [row["total_ms"] for row in read_timing(results[(n, MODES[0])].get("timing_csv"))]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(totals, bins=80, range=(0, max(60.0, min(max(totals or [0.0]), 150.0))))
    ax.set_xlabel(f"time per frame [ms] ({MODES[0]} mode, all sequences)")
    ax.set_ylabel("frames")
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    figs["frame_time_hist"] = plan["frame_time_hist"]
    fig.savefig(figs["frame_time_hist"], dpi=110)
    plt.close(fig)
    return figs


def run_info(plan, seqs, results):
    """When and how long: the seconds are those of the workflow's invocation that wrote this
    report (from its start, which the Snakefile puts in RGBDVIO_SUITE_START, to now), and the
    simulation's share is the span of the sequences simulated by that invocation."""
    now = time.time()
    start = float(os.environ.get("RGBDVIO_SUITE_START", "nan"))
    if start != start:  # not started by the workflow: from the earliest job of this report
        start = min([s.get("sim_started", now) for s in seqs] + [r.get("started", now) for r in results.values()])
    made = [s for s in seqs if s.get("sim_started", -1.0) >= start]
    generation_s = (max(s["sim_finished"] for s in made) - start) if made else 0.0
    return {"seconds": now - start, "date": time.strftime("%Y-%m-%d"), "commit": git_commit(),
            "generation_s": generation_s, "generated": len(made)}


def read_runs(run_dirs):
    """{(sequence, mode or fault): record} from the runs' records.json files."""
    results = {}
    for run_dir in run_dirs:
        for r in json.load(open(os.path.join(run_dir, "records.json"))):
            results[tuple(r.pop("key"))] = r
    return results


def main():
    global MODES
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plan", required=True, help="the report's plan as JSON (see benchmarks/Snakefile)")
    plan = json.loads(ap.parse_args().plan)
    MODES = plan["modes"]
    seqs = [json.load(open(path)) for path in plan["sequences"]]
    results = read_runs(plan["runs"])
    sides = [{"name": side["name"], "sim_config": side["sim_config"],
              "seqs": [json.load(open(path)) for path in side["sequences"]], "results": read_runs(side["runs"])}
             for side in plan.get("side_profiles", [])]
    faults = [tuple(f) for f in plan["faults"]]
    fault_seqs = [s for s in seqs if s["name"] in plan["fault_sequences"]]
    hpnp = open(plan["hpnp"]).read() if plan.get("hpnp") else None
    peers = open(plan["peers"]).read() if plan.get("peers") else None
    info = run_info(plan, seqs, results)
    figs = figures(plan, seqs, results)
    report = Report(plan, seqs, faults, fault_seqs, results, hpnp, peers, figs, info, sides)
    with open(plan["results_md"], "w") as f:
        f.write(report.markdown())
    with open(plan["results_json"], "w") as f:
        json.dump({"run": info, "sequences": seqs, "runs": [dict(v, key=list(k)) for k, v in results.items()],
                   "hpnp_table": hpnp, "peers_table": peers, "headline": report.headline,
                   "side_profiles": [{"name": side["name"], "sim_config": side["sim_config"],
                                      "sequences": side["seqs"], "headline": side["headline"],
                                      "runs": [dict(v, key=list(k)) for k, v in side["results"].items()]}
                                     for side in report.sides]}, f, indent=1)
    print(f"suite_report: wrote {plan['results_md']} ({info['seconds']:.0f} s of suite)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
