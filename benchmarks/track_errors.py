#!/usr/bin/env python3
"""Where the front end's track error is: the tracks of a run (`rgbdvio_run SEQ --out T.tum
--tracks-csv TRACKS.csv --frontend-csv FRONTEND.csv --timing-csv TIMING.csv`) against the
tracks the ground truth predicts, and the tracks lost at exposure changes.

    /usr/bin/python3 benchmarks/track_errors.py SEQ_DIR TRACKS.csv [--frontend FRONTEND.csv]
        [--timing TIMING.csv] [--rotvec-deg RX,RY,RZ] [--step 0.05] [--interval T0,T1]
        [--frame-fit MS]

Each track's point is placed where it was first seen with depth (its normalized ray times
that depth, in the world of SEQ_DIR/groundtruth.tum through the calibration's T_b_c, as
`--oracle-tracks` does); every later observation is compared with that point's projection
through the true pose at the frame's stamp (the logged xy is already corrected to the stamp
for the rolling shutter). The error, in pixels (fx, fy times the normalized error), is
reported:
- over all observations and over the keyframes' (--timing gives which frames were keyframes:
  only they enter the window), and how many tracks are new at the first keyframe that sees
  them (that observation anchors the landmark);
- by track length;
- by image region (distance from the image centre over the half diagonal; row third, which a
  rolling shutter would show);
- by the depth discontinuity at the first sight (5 x 5 depth span above 10 % of the depth:
  the point may sit on an edge, where the depth that placed it belongs to another surface);
- its frame-to-frame increment (the error of one step of tracking) at frames whose mean grey
  level changes by more than --step in log (an exposure or gain step) against the others.
With --frontend, the share of the previous frame's tracks that KLT lost or the
forward-backward check rejected, at the step frames and at the others.
--rotvec-deg turns the calibration's camera-body rotation by that rotation vector (degrees,
camera frame: R_b_c <- R_b_c Exp(r)) before predicting, to see what a calibration error
contributes.
--frame-fit MS fits, for each frame on its own, the time shift dt_k (a 1-D search over
+-MS ms in 0.25 ms steps) that minimizes the median prediction error of that frame's
observations (the pose at stamp + dt_k), and separately a small rotation of the frame's camera
(3 DoF, iteratively reweighted Gauss-Newton with Cauchy weights), every point placed at its
first sight's stamp (so each fit is a lower bound of the floor a per-frame correction leaves:
it absorbs that frame's share of the first sights' errors too). It prints the
distribution of dt_k (median, MAD, lag-1 and lag-2 autocorrelation of dt_k minus its median:
a constant offset against jitter), the rotations' sizes, and the error by track length before
and after each fit: if the stamps jitter, the time fit removes what the jitter put there.
"""
import argparse
import csv
import glob
import os
import sys

import cv2
import numpy as np

from calibration_yaml import ground_truth_rows, sequence_camera
from depth_images import DepthImages
from trajectory_math import exp_so3, interpolate_pose


def stats(e):
    e = np.asarray(e)
    if len(e) == 0:
        return "0 observations"
    return (f"{len(e)} obs, median {np.median(e):.2f} px, p90 {np.percentile(e, 90):.2f}, "
            f"p99 {np.percentile(e, 99):.2f}, {100 * np.mean(e > 3):.1f} % > 3 px")


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def autocorr(x, lag):
    x = np.asarray(x) - np.median(x)
    if len(x) <= lag:
        return float("nan")
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


def first_sights(tracks):
    """(observations of one track, index of its first sight with depth, that frame's stamp) for
    every track with a depth reading (tracks sorted by track id, then time)."""
    ids = tracks[:, 1].astype(np.int64)
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    ends = np.r_[starts[1:], len(ids)]
    for s, e in zip(starts, ends):
        obs = tracks[s:e]
        first = np.flatnonzero(obs[:, 7] > 0)
        if len(first):
            yield obs, first[0], int(obs[first[0], 0])


def frame_fits(tracks, T_w_c, fx, fy, max_ms):
    """Per-frame time shift and per-frame rotation (see --frame-fit); returns the text."""
    frame_t = np.unique(tracks[:, 0].astype(np.int64))
    shifts = np.arange(-max_ms, max_ms + 1e-9, 0.25) * 1e6  # ns
    pose_cache = {}

    def pose(t):
        t = int(t)
        if t not in pose_cache:
            pose_cache[t] = T_w_c(t)
        return pose_cache[t]

    def observations(dt, dR):
        """(frame t, length, observed xy, point) of every later observation, points placed at the
        first sight with depth through the corrected pose of its frame."""
        out = []
        for obs, k0, t0 in first_sights(tracks):
            P = pose(t0 + dt.get(t0, 0))
            if P is None:
                continue
            R0 = P[0] @ dR.get(t0, np.eye(3))
            P_w = R0 @ (np.array([obs[k0, 5], obs[k0, 6], 1.0]) * obs[k0, 7]) + P[1]
            for k in range(k0 + 1, len(obs)):
                out.append((int(obs[k, 0]), obs[k, 2], obs[k, 5], obs[k, 6], P_w))
        return out

    def errors(obs_list, t, dt_ns, dR):
        P = pose(t + dt_ns)
        if P is None:
            return None
        R, c = P[0] @ dR, P[1]
        pts = np.array([o[4] for o in obs_list])
        xy = np.array([[o[2], o[3]] for o in obs_list])
        p = (pts - c) @ R  # R^T (P - c), row-wise
        ok = p[:, 2] > 1e-3
        e = np.full(len(obs_list), np.nan)
        d = xy[ok] - p[ok, :2] / p[ok, 2:3]
        e[ok] = np.hypot(fx * d[:, 0], fy * d[:, 1])
        return e

    def by_frame(obs_list):
        g = {}
        for o in obs_list:
            g.setdefault(o[0], []).append(o)
        return g

    def fit_rotation(obs_list, t, dt_ns):
        P = pose(t + dt_ns)
        if P is None:
            return np.eye(3)
        R, c = P
        pts = np.array([o[4] for o in obs_list])
        xy = np.array([[o[2], o[3]] for o in obs_list])
        dR = np.eye(3)
        for _ in range(6):
            p = (pts - c) @ (R @ dR)
            ok = p[:, 2] > 1e-3
            if ok.sum() < 6:
                return np.eye(3)
            q, z = p[ok], p[ok, 2]
            r = (xy[ok] - q[:, :2] / z[:, None]) * np.array([fx, fy])
            # p' = Exp(-w) p for dR <- dR Exp(w): dp/dw = [p]x, and r = xy - pi(p) falls by
            # Jp [p]x w; Gauss-Newton: w = (J^T W J)^-1 J^T W r with J = Jp [p]x
            H = np.zeros((3, 3))
            b = np.zeros(3)
            scale = max(1.4826 * np.median(np.hypot(r[:, 0], r[:, 1])) / 1.18, 0.5)
            for qi, zi, ri in zip(q, z, r):
                Jp = np.array([[fx / zi, 0, -fx * qi[0] / zi ** 2], [0, fy / zi, -fy * qi[1] / zi ** 2]])
                J = Jp @ skew(qi)
                wgt = 1.0 / (1.0 + (ri @ ri) / (scale * scale))
                H += wgt * J.T @ J
                b += wgt * J.T @ ri
            w = np.linalg.solve(H + 1e-9 * np.eye(3), b)
            dR = dR @ exp_so3(w)
            if np.linalg.norm(w) < 1e-7:
                break
        return dR

    def floors(obs_list, dt, dR, frames=None):
        g = by_frame(obs_list)
        rows = []
        for t, lst in g.items():
            if frames is not None and t not in frames:
                continue
            e = errors(lst, t, dt.get(t, 0), dR.get(t, np.eye(3)))
            if e is None:
                continue
            for o, ei in zip(lst, e):
                if np.isfinite(ei):
                    rows.append((o[1], ei))
        r = np.array(rows)
        out = [f"all {np.median(r[:, 1]):.2f}"]
        for lo, hi in ((2, 2), (3, 4), (5, 9), (10, 19), (20, 39), (40, 79)):
            m = (r[:, 0] >= lo) & (r[:, 0] <= hi)
            if m.any():
                out.append(f"{lo}-{hi} {np.median(r[m, 1]):.2f}")
        return "median [px] by track length: " + ", ".join(out)

    lines = []
    none_dt, none_R = {}, {}
    obs0 = observations(none_dt, none_R)
    lines.append("frame fits: no fit, " + floors(obs0, none_dt, none_R))
    # Time shift per frame: each frame's best shift with the points placed at their first
    # sights' stamps (a lower bound of what a per-frame shift explains: the points keep the
    # first sight's own error).
    g0 = by_frame(obs0)
    dt = {}
    for t, lst in g0.items():
        if len(lst) < 10:
            continue
        best, best_m = 0, np.inf
        for sh in shifts:
            e = errors(lst, t, int(sh), np.eye(3))
            if e is None or not np.isfinite(e).any():
                continue
            m = np.nanmedian(e)
            if m < best_m:
                best, best_m = int(sh), m
        dt[t] = best
    v = np.array([dt[t] for t in sorted(dt)]) * 1e-6  # ms
    mad = 1.4826 * np.median(np.abs(v - np.median(v)))
    at_edge = np.mean(np.abs(v) >= max_ms - 1e-6)
    lines.append(f"frame fits: time shift dt_k over {len(v)} frames: median {np.median(v):+.2f} ms, "
                 f"1.4826 MAD {mad:.2f} ms, p10 {np.percentile(v, 10):+.2f}, p90 {np.percentile(v, 90):+.2f} ms, "
                 f"{100 * at_edge:.1f} % at the +-{max_ms:g} ms bound; autocorrelation of dt_k - median: "
                 f"lag 1 {autocorr(v, 1):.2f}, lag 2 {autocorr(v, 2):.2f}, lag 5 {autocorr(v, 5):.2f}")
    # Where the camera turns fast a shift is well determined (at 1 rad/s and fx = 517 px, 1 ms is
    # 0.5 px): the same statistics over the third of the frames that turn fastest.
    rates = []
    for t in sorted(dt):
        a, b = pose(t - 5_000_000), pose(t + 5_000_000)
        rates.append(np.nan if a is None or b is None else
                     np.arccos(np.clip((np.trace(a[0].T @ b[0]) - 1) / 2, -1, 1)) / 0.01)
    rates = np.array(rates)
    fast = rates >= np.nanpercentile(rates, 66.7)
    vf = v[fast]
    lines.append(f"frame fits: the fastest third (>= {np.degrees(np.nanpercentile(rates, 66.7)):.0f} deg/s, "
                 f"{int(fast.sum())} frames): dt_k median {np.median(vf):+.2f} ms, 1.4826 MAD "
                 f"{1.4826 * np.median(np.abs(vf - np.median(vf))):.2f} ms")
    dv = np.diff(v)
    lines.append(f"frame fits: dt_k - dt_k-1: 1.4826 MAD {1.4826 * np.median(np.abs(dv - np.median(dv))):.2f} ms "
                 f"(white jitter of sigma s gives sqrt(2) s)")
    const = {t: int(np.median(v) * 1e6) for t in frame_t}
    lines.append("frame fits: constant shift (the median), points placed with it, " +
                 floors(observations(const, none_R), const, none_R))
    lines.append("frame fits: time shift per frame, " + floors(obs0, dt, none_R))
    fast_t = {t for t, f in zip(sorted(dt), fast) if f}
    lines.append("frame fits: the fastest third, no fit, " + floors(obs0, none_dt, none_R, fast_t))
    lines.append("frame fits: the fastest third, time shift per frame, " + floors(obs0, dt, none_R, fast_t))
    # Rotation per frame, the same way.
    dR = {t: fit_rotation(lst, t, 0) for t, lst in g0.items() if len(lst) >= 10}
    ang = np.degrees([np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)) for R in dR.values()])
    lines.append(f"frame fits: rotation per frame over {len(ang)} frames: angle median {np.median(ang):.3f} deg, "
                 f"p90 {np.percentile(ang, 90):.3f} deg")
    lines.append("frame fits: rotation per frame, " + floors(obs0, none_dt, dR))
    lines.append("frame fits: the fastest third, rotation per frame, " + floors(obs0, none_dt, dR, fast_t))
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sequence")
    ap.add_argument("tracks")
    ap.add_argument("--frontend")
    ap.add_argument("--timing")
    ap.add_argument("--rotvec-deg", default="0,0,0")
    ap.add_argument("--pixels", action="store_true", help="compare the logged pixels (at their row time), not xy")
    ap.add_argument("--interval", help="T0,T1 in seconds of the sequence's stamps (e.g. a mover's span in the "
                    "simulator's metadata.yaml): the observations inside against those outside")
    ap.add_argument("--step", type=float, default=0.05, help="|d log mean grey| of an exposure step")
    ap.add_argument("--frame-fit", type=float, default=0.0, metavar="MS",
                    help="fit each frame's time shift within +-MS ms, and its rotation (see above)")
    args = ap.parse_args()
    d = args.sequence
    camera = sequence_camera(d, exp_so3(np.radians([float(x) for x in args.rotvec_deg.split(",")])))
    fx, fy, cx, cy = camera.fx, camera.fy, camera.cx, camera.cy
    W, H = camera.width, camera.height
    R_b_c, p_b_c, depth_scale = camera.R_b_c, camera.p_b_c, camera.depth_scale
    gt = ground_truth_rows(d)

    def T_w_c(t_ns):
        t = 1e-9 * t_ns
        if t < gt[0, 0] or t > gt[-1, 0]:
            return None
        R_w_b, p_w_b = interpolate_pose(gt, t)
        return R_w_b @ R_b_c, R_w_b @ p_b_c + p_w_b

    # Exposure steps: |d log mean grey| between consecutive frames.
    image_files = sorted(glob.glob(os.path.join(d, "cam0", "data", "*.png")), key=lambda f: int(os.path.basename(f)[:-4]))
    stamps = np.array([int(os.path.basename(f)[:-4]) for f in image_files], dtype=np.int64)
    mean_grey = np.array([cv2.imread(f, cv2.IMREAD_GRAYSCALE).mean() for f in image_files])
    dlog = np.zeros(len(stamps))
    dlog[1:] = np.abs(np.diff(np.log(np.maximum(mean_grey, 1.0))))
    step_frame = dict(zip(stamps.tolist(), (dlog > args.step).tolist()))
    print(f"frames: {len(stamps)}, |d log mean grey| p50 {np.median(dlog[1:]):.4f}, p90 "
          f"{np.percentile(dlog[1:], 90):.4f}, p99 {np.percentile(dlog[1:], 99):.4f}; "
          f"{int((dlog > args.step).sum())} step frames (> {args.step})")

    keyframe_t = None
    if args.timing:
        rows = list(csv.DictReader(open(args.timing)))
        # The timing log's t is seconds since the first frame, 4 decimals: match to the stamps.
        t_rel = 1e-9 * (stamps - stamps[0])
        keyframe_t = set()
        for r in rows:
            if r["keyframe"] == "1":
                keyframe_t.add(int(stamps[int(np.argmin(np.abs(t_rel - float(r["t_s"]))))]))

    tracks = np.loadtxt(args.tracks, delimiter=",", skiprows=1)
    order = np.lexsort((tracks[:, 0], tracks[:, 1]))  # by id, then time
    tracks = tracks[order]
    if args.frame_fit > 0:
        print(frame_fits(tracks, T_w_c, fx, fy, args.frame_fit))
    depth = DepthImages(d, depth_scale)

    rec = []  # t_ns, length, err_px, inc_px, radius, row third, edge, keyframe, step
    pose_cache = {}

    def pose(t):
        if t not in pose_cache:
            pose_cache[t] = T_w_c(t)
        return pose_cache[t]

    half_diag = 0.5 * np.hypot(W, H)
    for obs, k0, t0 in first_sights(tracks):
        P = pose(t0)
        if P is None:
            continue
        R0, c0 = P
        P_w = R0 @ (np.array([obs[k0, 5], obs[k0, 6], 1.0]) * obs[k0, 7]) + c0
        edge = depth.at_edge(t0, obs[k0, 3], obs[k0, 4])
        prev_e = np.zeros(2)
        for k in range(k0 + 1, len(obs)):
            t = int(obs[k, 0])
            P = pose(t)
            if P is None:
                break
            R, c = P
            p = R.T @ (P_w - c)
            if p[2] <= 1e-3:
                break
            if args.pixels:
                ev = np.array([obs[k, 3] - (fx * p[0] / p[2] + cx), obs[k, 4] - (fy * p[1] / p[2] + cy)])
            else:
                ev = np.array([fx * (obs[k, 5] - p[0] / p[2]), fy * (obs[k, 6] - p[1] / p[2])])
            u, v = obs[k, 3], obs[k, 4]
            rec.append((t, obs[k, 2], np.linalg.norm(ev), np.linalg.norm(ev - prev_e),
                        np.hypot(u - 0.5 * W, v - 0.5 * H) / half_diag, min(int(3 * v / H), 2), edge,
                        keyframe_t is not None and t in keyframe_t, step_frame.get(t, False)))
            prev_e = ev
    r = np.array(rec, dtype=float)
    if len(r) == 0:
        sys.exit("no observation could be compared with the ground truth")
    err, inc = r[:, 2], r[:, 3]
    print(f"all observations after the first sight: {stats(err)}")
    if keyframe_t is not None:
        print(f"keyframes only (what the window sees): {stats(err[r[:, 7] > 0])}")
    if keyframe_t is not None:
        # A landmark's anchor is its first observation at a keyframe: how many are first sights.
        at_kf = tracks[np.isin(tracks[:, 0].astype(np.int64), np.array(sorted(keyframe_t), dtype=np.int64))]
        _, first_rows, counts = np.unique(at_kf[:, 1].astype(np.int64), return_index=True, return_counts=True)
        multi = counts >= 2
        print(f"tracks seen at {len(keyframe_t)} keyframes: {len(first_rows)}, {int(multi.sum())} of them at two or "
              f"more; new (length 1) at the first keyframe that sees them: {100 * np.mean(at_kf[first_rows, 2] == 1):.1f} "
              f"% of all, {100 * np.mean(at_kf[first_rows[multi], 2] == 1):.1f} % of those seen twice or more")
    print("by track length:")
    for lo, hi in ((2, 2), (3, 4), (5, 9), (10, 19), (20, 39), (40, 79), (80, 10 ** 9)):
        m = (r[:, 1] >= lo) & (r[:, 1] <= hi)
        if m.any():
            print(f"  {lo}-{hi if hi < 10 ** 9 else ''}: {stats(err[m])}")
    print("by distance from the image centre (over the half diagonal), tracks 5-19 frames long:")
    mid = (r[:, 1] >= 5) & (r[:, 1] <= 19)
    for lo, hi in ((0, 0.33), (0.33, 0.66), (0.66, 1.01)):
        m = mid & (r[:, 4] >= lo) & (r[:, 4] < hi)
        print(f"  {lo:.2f}-{min(hi, 1):.2f}: {stats(err[m])}")
    print("by row third (top, middle, bottom), tracks 5-19 frames long:")
    for k in range(3):
        print(f"  {k}: {stats(err[mid & (r[:, 5] == k)])}")
    print("by the depth at the first sight, tracks 5-19 frames long:")
    print(f"  on a depth edge: {stats(err[mid & (r[:, 6] > 0)])}")
    print(f"  not on an edge: {stats(err[mid & (r[:, 6] == 0)])}")
    print("frame-to-frame increment of the error (one step of tracking):")
    print(f"  at exposure-step frames: {stats(inc[r[:, 8] > 0])}")
    print(f"  at the other frames: {stats(inc[r[:, 8] == 0])}")

    if args.interval:
        t0, t1 = (float(x) for x in args.interval.split(","))
        inside = (r[:, 0] * 1e-9 >= t0) & (r[:, 0] * 1e-9 <= t1)
        kf = r[:, 7] > 0 if keyframe_t is not None else np.ones(len(r), bool)
        for name, m in ((f"inside {t0}-{t1} s", inside), ("outside", ~inside)):
            e = err[m & kf]
            print(f"{'keyframe ' if keyframe_t is not None else ''}observations {name}: {stats(e)}, "
                  f"{100 * np.mean(e > 20) if len(e) else 0:.2f} % > 20 px")

    if args.frontend:
        f = np.loadtxt(args.frontend, delimiter=",", skiprows=1)
        # KLT and the forward-backward check act on the previous frame's tracks.
        prev_total = np.r_[0, f[:-1, 1] + f[:-1, 2]]
        lost = f[:, 3]
        fb = f[:, 4]
        ransac = f[:, 6]
        step = np.array([step_frame.get(int(t), False) for t in f[:, 0]])
        ok = prev_total > 0
        for name, m in (("exposure-step frames", step & ok), ("other frames", ~step & ok)):
            n = prev_total[m].sum()
            print(f"{name}: {int(m.sum())} frames, of the previous frame's tracks lost by KLT "
                  f"{100 * lost[m].sum() / n:.2f} %, rejected forward-backward {100 * fb[m].sum() / n:.2f} %, "
                  f"by the RANSAC {100 * ransac[m].sum() / n:.2f} %")


if __name__ == "__main__":
    main()
