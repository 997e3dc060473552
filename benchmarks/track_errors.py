#!/usr/bin/env python3
"""Where the front end's track error is: the tracks of a run (`rgbdvio_run SEQ --out T.tum
--tracks-csv TRACKS.csv --frontend-csv FRONTEND.csv --timing-csv TIMING.csv`) against the
tracks the ground truth predicts, and the tracks lost at exposure changes.

    /usr/bin/python3 benchmarks/track_errors.py SEQ_DIR TRACKS.csv [--frontend FRONTEND.csv]
        [--timing TIMING.csv] [--rotvec-deg RX,RY,RZ] [--step 0.05] [--interval T0,T1]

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
"""
import argparse
import csv
import glob
import os
import sys

import cv2
import numpy as np

from calibration_yaml import yaml_matrix, yaml_scalar
from trajectory_math import interpolate_pose


def exp_so3(r):
    a = np.linalg.norm(r)
    if a < 1e-12:
        return np.eye(3)
    k = r / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def stats(e):
    e = np.asarray(e)
    if len(e) == 0:
        return "0 observations"
    return (f"{len(e)} obs, median {np.median(e):.2f} px, p90 {np.percentile(e, 90):.2f}, "
            f"p99 {np.percentile(e, 99):.2f}, {100 * np.mean(e > 3):.1f} % > 3 px")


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
    args = ap.parse_args()
    d = args.sequence
    cal = open(os.path.join(d, "calibration.yaml")).read()
    fx, fy, cx, cy = (yaml_scalar(cal, k) for k in ("fx", "fy", "cx", "cy"))
    W, H = yaml_scalar(cal, "image_width"), yaml_scalar(cal, "image_height")
    R_b_c = yaml_matrix(cal, "extrinsicRotation").reshape(3, 3)
    U, _, Vt = np.linalg.svd(R_b_c)
    R_b_c = U @ Vt @ exp_so3(np.radians([float(x) for x in args.rotvec_deg.split(",")]))
    p_b_c = yaml_matrix(cal, "extrinsicTranslation")
    depth_scale = yaml_scalar(cal, "depth_scale")
    gt = np.array([[float(x) for x in line.split()] for line in open(os.path.join(d, "groundtruth.tum"))
                   if line.strip() and not line.startswith("#")])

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
    depth_cache = {}

    def edge_at(t_ns, u, v):
        if t_ns not in depth_cache:
            f = os.path.join(d, "depth0", "data", f"{t_ns}.png")
            depth_cache.clear()
            depth_cache[t_ns] = cv2.imread(f, cv2.IMREAD_UNCHANGED) / depth_scale if os.path.exists(f) else None
        Z = depth_cache[t_ns]
        if Z is None:
            return False
        iu, iv = int(round(u)), int(round(v))
        w = Z[max(iv - 2, 0):iv + 3, max(iu - 2, 0):iu + 3]
        w = w[w > 0]
        return len(w) > 0 and (w.max() - w.min()) > 0.1 * np.median(w)

    rec = []  # t_ns, length, err_px, inc_px, radius, row third, edge, keyframe, step
    ids = tracks[:, 1].astype(np.int64)
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    ends = np.r_[starts[1:], len(ids)]
    pose_cache = {}

    def pose(t):
        if t not in pose_cache:
            pose_cache[t] = T_w_c(t)
        return pose_cache[t]

    half_diag = 0.5 * np.hypot(W, H)
    for s, e in zip(starts, ends):
        obs = tracks[s:e]
        first = np.flatnonzero(obs[:, 7] > 0)
        if len(first) == 0:
            continue
        k0 = first[0]
        t0 = int(obs[k0, 0])
        P = pose(t0)
        if P is None:
            continue
        R0, c0 = P
        P_w = R0 @ (np.array([obs[k0, 5], obs[k0, 6], 1.0]) * obs[k0, 7]) + c0
        edge = edge_at(t0, obs[k0, 3], obs[k0, 4])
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
