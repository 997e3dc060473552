#!/usr/bin/env python3
"""The depth camera's error at the tracked features, against the ground truth: what the depth
edges dr_kj and the depth prior dr_k read, and how it compares with the estimator's depth
noise model.

    rgbdvio_run SEQ --out T.tum --tracks-csv TRACKS.csv
    /usr/bin/python3 benchmarks/depth_errors.py SEQ TRACKS.csv [--min-sights 4]
        [--noise structure_core|constant:S|disparity:SIGMA_PX,F_PX,BASELINE_M]

TRACKS.csv holds every observation's normalized xy (corrected to the frame's stamp for the
rolling shutter) and the depth the front end associated with it (0 = none), as the estimator
reads them. Each observation with depth places the track's point in the world through the
true camera pose at its stamp (SEQ/groundtruth.tum through the calibration's T_b_c); the
track's reference point is the per-axis median of those placements (tracks with at least
--min-sights sights with depth), so one bad reading does not move it. The error of a reading
is its depth minus the reference point's depth in that camera, e = Z - z.

Printed:
- e over all readings, in metres and over the model's σ_z(z) (a robust σ of 1 means the model
  fits; more, the model is too confident);
- by depth, against the model's σ_z at that depth;
- the error against the track's first sight instead (e_k - e_0 plus what the pose transfer
  adds: what dr_kj sees when λ is fixed at the anchor's depth);
- the correlation of e/σ between a track's readings k sights apart (how long an error lasts);
- the share of the error shared within a frame: each frame's median relative error e/z (a
  frame-wide scale or offset error, which every dr_kj of that frame then pulls the same way)
  against the spread the per-reading noise alone would give it;
- the relative error by image cell (a fixed pattern over the image, as a depth camera's
  unmodelled distortion gives) and by the camera's rotation rate;
- a lookup time (per frame, against the same fit on shuffled readings, and constant, with a
  share varying with the row): what a depth captured at another time than its colour explains;
- by the depth image's slope at the reading (its 5 x 5 least-squares plane), and the
  registration shift δ in e ≈ ∇Z·δ (a depth image registered off its colour image);
- with --slope-px, the same over the model with the slope's share, √(σ_z² + (|∇Z| σ_u)²);
- against the plane at the reading where the reference point projects (Z + ∇Z·(π(P) − x));
- by the window's relative spread, and at depth discontinuities (5 x 5 span > 10 % of the
  depth) against elsewhere.
"""
import argparse
import sys

import numpy as np

from calibration_yaml import ground_truth_rows, sequence_camera
from depth_images import DepthImages
from trajectory_math import exp_so3, interpolate_pose


def robust_sigma(x):
    x = np.asarray(x)
    return 1.4826 * np.median(np.abs(x - np.median(x))) if len(x) else float("nan")


def noise_model(spec):
    """σ_z(z) of the estimator's depth noise models (DepthNoiseModel's defaults)."""
    if spec == "structure_core":
        return lambda z: np.where(z > 0.75, 0.00155816 * z * z - 0.00362021 * z + 0.00452812, 0.0007)
    kind, _, args = spec.partition(":")
    if kind == "constant":
        s = float(args)
        return lambda z: np.full_like(np.asarray(z, dtype=float), s)
    if kind == "disparity":
        sg, f, l = (float(x) for x in args.split(","))
        return lambda z: np.asarray(z) ** 2 * sg / (f * l)
    sys.exit(f"--noise {spec}: expected structure_core, constant:S or disparity:SIGMA_PX,F_PX,BASELINE_M")


def line(name, e, sig):
    """e [m] and e / σ_model: robust σ, median (a bias), p90 |.|, share beyond 3 model σ."""
    if len(e) == 0:
        return f"  {name}: no reading"
    w = e / sig
    return (f"  {name}: {len(e)} readings, e robust sigma {1000 * robust_sigma(e):.1f} mm, median "
            f"{1000 * np.median(e):+.1f} mm, p90 |e| {1000 * np.percentile(np.abs(e), 90):.1f} mm; "
            f"e/sigma_model robust sigma {robust_sigma(w):.2f}, {100 * np.mean(np.abs(w) > 3):.1f} % beyond 3")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sequence")
    ap.add_argument("tracks")
    ap.add_argument("--min-sights", type=int, default=4, help="sights with depth a track needs")
    ap.add_argument("--noise", default="structure_core", help="the model to compare with (see above)")
    ap.add_argument("--rotvec-deg", default="0,0,0",
                    help="turn the calibration's camera-body rotation by this rotation vector (degrees, camera "
                    "frame: R_b_c <- R_b_c Exp(r)), e.g. the one the estimator calibrated online")
    ap.add_argument("--slope-px", type=float, default=0.0,
                    help="also compare with the model plus the slope's share |grad Z| times this pixel error")
    args = ap.parse_args()
    sigma_z = noise_model(args.noise)
    d = args.sequence
    camera = sequence_camera(d, exp_so3(np.radians([float(x) for x in args.rotvec_deg.split(",")])))
    W, H, fx, fy = camera.width, camera.height, camera.fx, camera.fy
    R_b_c, p_b_c, depth_scale = camera.R_b_c, camera.p_b_c, camera.depth_scale
    gt = ground_truth_rows(d)

    pose_cache = {}

    def pose(t_ns):
        if t_ns not in pose_cache:
            t = 1e-9 * t_ns
            if t < gt[0, 0] or t > gt[-1, 0]:
                pose_cache[t_ns] = None
            else:
                R_w_b, p_w_b = interpolate_pose(gt, t)
                pose_cache[t_ns] = (R_w_b @ R_b_c, R_w_b @ p_b_c + p_w_b)
        return pose_cache[t_ns]

    def rate(t_ns):
        a, b = pose(t_ns - 5_000_000), pose(t_ns + 5_000_000)
        if a is None or b is None:
            return np.nan
        return np.degrees(np.arccos(np.clip((np.trace(a[0].T @ b[0]) - 1) / 2, -1, 1))) / 0.01

    tracks = np.loadtxt(args.tracks, delimiter=",", skiprows=1)
    tracks = tracks[np.lexsort((tracks[:, 0], tracks[:, 1]))]  # by id, then time
    tracks = tracks[tracks[:, 7] > 0]
    ids = tracks[:, 1].astype(np.int64)
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    ends = np.r_[starts[1:], len(ids)]

    rec = []  # t, z_ref, e, e_vs_first, u, v, u_dot, v_dot, track, x_ref - x, y_ref - y
    for s, e_ in zip(starts, ends):
        obs = tracks[s:e_]
        if len(obs) < args.min_sights:
            continue
        placed, cams = [], []
        for o in obs:
            P = pose(int(o[0]))
            if P is None:
                break
            placed.append(P[0] @ (np.array([o[5], o[6], 1.0]) * o[7]) + P[1])
            cams.append(P)
        if len(placed) < args.min_sights:
            continue
        placed = np.array(placed)
        ref = np.median(placed, axis=0)
        first = placed[0]
        for o, (R, c) in zip(obs, cams):
            p_ref = R.T @ (ref - c)
            z = p_ref[2]
            z0 = (R.T @ (first - c))[2]
            if z <= 0.1:
                continue
            # The reference point's image velocity (px/s) at this sight, from the poses 5 ms apart.
            vel = np.full(2, np.nan)
            a, b = pose(int(o[0]) - 5_000_000), pose(int(o[0]) + 5_000_000)
            if a is not None and b is not None:
                pa, pb = a[0].T @ (ref - a[1]), b[0].T @ (ref - b[1])
                if pa[2] > 0.1 and pb[2] > 0.1:
                    vel = (np.array([fx, fy]) * (pb[:2] / pb[2] - pa[:2] / pa[2])) / 0.01
            rec.append((o[0], z, o[7] - z, o[7] - z0, o[3], o[4], vel[0], vel[1], o[1],
                        p_ref[0] / p_ref[2] - o[5], p_ref[1] / p_ref[2] - o[6]))
    if not rec:
        sys.exit("no track with enough depth readings inside the ground truth")
    r = np.array(rec)
    t, z, e, e_first, u, v, vu, vv, track, dx, dy = r.T
    sig = sigma_z(z)
    print(f"tracks with >= {args.min_sights} depth sights: {len(set(tracks[:, 1].astype(int)))} tracks read, "
          f"{len(r)} readings compared; noise model {args.noise}")
    print("against the track's median point:")
    print(line("all", e, sig))
    print("by depth:")
    for lo, hi in ((0.3, 0.75), (0.75, 1.0), (1.0, 1.25), (1.25, 1.5), (1.5, 2.0), (2.0, 3.0), (3.0, 5.0)):
        m = (z >= lo) & (z < hi)
        if m.sum() >= 20:
            print(line(f"{lo:.2f}-{hi:.2f} m (model sigma {1000 * sigma_z(np.array(0.5 * (lo + hi))):.1f} mm)",
                       e[m], sig[m]))
    later = e_first != 0
    print("against the track's first sight (what dr_kj sees with the anchor's depth fixed):")
    print(line("all later readings", e_first[later], np.sqrt(2) * sig[later]) + " (over sqrt(2) sigma)")

    # How long a reading's error lasts along its track: the correlation of e/σ between a
    # track's readings k sights apart (the readings of one track are in time order). Errors
    # that persist make the depth edges of one landmark count one error many times.
    w = np.clip(e / sig, -5, 5)
    corr = []
    for k in (1, 2, 4, 8):
        m = (track[k:] == track[:-k])
        if m.sum() > 100:
            a, b = w[:-k][m], w[k:][m]
            corr.append(f"{k} {np.corrcoef(a, b)[0, 1]:+.2f} ({int(m.sum())})")
    print("correlation of e/sigma (clipped at 5) between a track's readings k sights apart: " + ", ".join(corr))

    # The share of the error that a frame's readings have in common.
    rel = e / z
    frames = {}
    for i, ti in enumerate(t.astype(np.int64)):
        frames.setdefault(ti, []).append(i)
    med, n = [], []
    for ti in sorted(frames):
        idx = frames[ti]
        if len(idx) >= 10:
            med.append(np.median(rel[idx]))
            n.append(len(idx))
    med, n = np.array(med), np.array(n)
    # The median of n independent readings has σ ≈ 1.2533 σ / sqrt(n).
    alone = 1.2533 * robust_sigma(rel) / np.sqrt(n)
    x = med - np.median(med)
    lag1 = float(np.dot(x[:-1], x[1:]) / np.dot(x, x)) if len(x) > 2 else float("nan")
    print(f"per frame (>= 10 readings, {len(med)} frames): median of e/z over a frame: robust sigma "
          f"{100 * robust_sigma(med):.2f} %, noise alone would give {100 * np.median(alone):.2f} %; "
          f"lag-1 autocorrelation {lag1:.2f}; all readings e/z robust sigma {100 * robust_sigma(rel):.2f} %")
    resid = rel.copy()
    for ti, idx in frames.items():
        if len(idx) >= 10:
            resid[idx] -= np.median(rel[idx])
    print(f"  e/z less its frame's median: robust sigma {100 * robust_sigma(resid):.2f} %")

    print("relative error e/z by image cell (median %, 4 x 4, rows top to bottom; readings):")
    for gy in range(4):
        cells = []
        for gx in range(4):
            m = (u * 4 // W == gx) & (v * 4 // H == gy)
            cells.append(f"{100 * np.median(rel[m]):+6.2f} ({int(m.sum()):5d})" if m.sum() >= 20 else "      -       ")
        print("  " + "  ".join(cells))

    rates = np.array([rate(int(ti)) for ti in t])
    print("by the camera's rotation rate:")
    for lo, hi in ((0, 20), (20, 50), (50, 100), (100, 1e9)):
        m = (rates >= lo) & (rates < hi)
        if m.sum() >= 20:
            print(line(f"{lo}-{hi if hi < 1e9 else ''} deg/s", e[m], sig[m]))

    depth = DepthImages(d, depth_scale)

    def gradient_at(t_ns, uu, vv):
        """The depth image's slope (m/px) at the reading: the least-squares plane through the
        valid readings of the 5 x 5 window, as the front end fits it."""
        w = depth.window(t_ns, uu, vv)
        if w is None or w.shape != (5, 5):
            return np.full(2, np.nan)
        ys, xs = np.nonzero(w > 0)
        if len(xs) < 6:
            return np.full(2, np.nan)
        A = np.c_[xs - 2, ys - 2, np.ones(len(xs))]
        (gx, gy, _), *_ = np.linalg.lstsq(A, w[ys, xs], rcond=None)
        return np.array([gx, gy])

    # One pass over the depth images in time order: the discontinuity, the slope and the 5 x 5
    # window's spread (max - min over the median of its readings, which the front end refuses
    # above tracker.depth.max_relative_spread, 0.08 by default) at each reading.
    edge = np.zeros(len(t), bool)
    grad = np.full((len(t), 2), np.nan)
    spread = np.full(len(t), np.nan)
    for i in np.argsort(t, kind="stable"):
        edge[i] = depth.at_edge(int(t[i]), u[i], v[i])
        grad[i] = gradient_at(int(t[i]), u[i], v[i])
        w = depth.window(int(t[i]), u[i], v[i])
        w = w[w > 0] if w is not None else []
        if len(w):
            spread[i] = (w.max() - w.min()) / np.median(w)
    # ∇Z·u̇ (m/s): what a depth read τ late is off by, per second of τ.
    g = grad[:, 0] * vu + grad[:, 1] * vv
    # A depth read at the wrong time, per frame: a depth image whose capture time jitters
    # against its colour frame's reads each frame's features τ_k late. Fitted per frame (>= 15
    # readings with |g| > 5 mm/s), with the variance it explains there, against the same fit on
    # frames of shuffled readings.
    okf = np.isfinite(g) & ~edge & (np.abs(e) < 5 * robust_sigma(e)) & (np.abs(g) > 0.005)
    rng = np.random.default_rng(1)
    for label, ee in (("per frame", e), ("per frame, readings shuffled among frames", None)):
        taus, before, after = [], 0.0, 0.0
        perm = rng.permutation(np.flatnonzero(okf))
        shuffled = e.copy()
        shuffled[np.flatnonzero(okf)] = e[perm]
        src = e if ee is not None else shuffled
        for ti, idx in frames.items():
            idx = np.array(idx)
            idx = idx[okf[idx]]
            if len(idx) < 15:
                continue
            tk = np.dot(src[idx], g[idx]) / np.dot(g[idx], g[idx])
            taus.append(tk)
            before += np.sum(src[idx] ** 2)
            after += np.sum((src[idx] - tk * g[idx]) ** 2)
        if taus:
            taus = np.array(taus) * 1000
            print(f"the depth lookup's time {label} ({len(taus)} frames): tau_k median {np.median(taus):+.2f} ms, "
                  f"robust sigma {robust_sigma(taus):.2f} ms, explains {100 * (1 - after / before):.1f} % of sum e^2")
    # A depth read at the wrong time: read τ late, the depth is that of the pixel the feature
    # will be at, Z(uv + u̇ τ) ≈ Z + τ ∇Z·u̇. Least squares of e on g = ∇Z·u̇ (m/s) over the
    # readings off discontinuities with |e| < 5 robust σ, and with τ varying linearly with the
    # row (a readout time the lookup gets wrong).
    ok = np.isfinite(g) & ~edge & (np.abs(e) < 5 * robust_sigma(e))
    if ok.sum() > 100:
        tau = np.dot(e[ok], g[ok]) / np.dot(g[ok], g[ok])
        explained = 1 - np.sum((e[ok] - tau * g[ok]) ** 2) / np.sum(e[ok] ** 2)
        row = v[ok] / H - 0.5
        A = np.c_[g[ok], g[ok] * row]
        (t0, t1), *_ = np.linalg.lstsq(A, e[ok], rcond=None)
        print(f"the depth lookup's time (e ~ tau grad Z . u_dot, {int(ok.sum())} readings): tau {1000 * tau:+.2f} ms, "
              f"explains {100 * explained:.1f} % of sum e^2; with the row: tau {1000 * t0:+.2f} ms at the middle row "
              f"{1000 * t1:+.2f} ms from top to bottom")
    # A track's pixel error δu reads the depth of a neighbouring surface point, Z + ∇Z·δu:
    # on a slanted surface the depth error grows with the depth image's slope.
    slope = np.hypot(grad[:, 0], grad[:, 1])

    def by_slope(err, sigma):
        for lo, hi in ((0, 0.001), (0.001, 0.003), (0.003, 0.01), (0.01, 0.03), (0.03, 1e9)):
            m = np.isfinite(slope) & (slope >= lo) & (slope < hi)
            if m.sum() >= 20:
                print(line(f"{1000 * lo:g}-{f'{1000 * hi:g}' if hi < 1e9 else ''} mm/px", err[m], sigma[m]))

    print("by the depth image's slope at the reading (|grad Z|, the 5 x 5 window's plane):")
    by_slope(e, sig)
    # The depth image registered a shift δ off the colour image: e ≈ ∇Z·δ at every reading, a
    # bias along the slope that no noise model averages out. Least squares over the readings
    # off discontinuities with |e| < 5 robust σ, by image third (a registration that is off
    # by a rotation or scale shifts each region differently).
    okg = np.isfinite(slope) & ~edge & (np.abs(e) < 5 * robust_sigma(e))
    if okg.sum() > 100:
        parts = [("all", okg)] + [(f"columns {k + 1}/3", okg & (u * 3 // W == k)) for k in range(3)] + \
                [(f"rows {k + 1}/3", okg & (v * 3 // H == k)) for k in range(3)]
        for name, m in parts:
            if m.sum() < 100:
                continue
            A = grad[m]
            delta, *_ = np.linalg.lstsq(A, e[m], rcond=None)
            explained = 1 - np.sum((e[m] - A @ delta) ** 2) / np.sum(e[m] ** 2)
            print(f"  depth registration shift (e ~ grad Z . delta), {name}: "
                  f"delta ({delta[0]:+.2f}, {delta[1]:+.2f}) px, explains {100 * explained:.1f} % of sum e^2 "
                  f"({int(m.sum())} readings)")
    if args.slope_px > 0:
        # The model with the slope's share: σ² = σ_z(z)² + (|∇Z| σ_u)², σ_u = --slope-px.
        sig_slope = np.sqrt(sig ** 2 + (np.nan_to_num(slope) * args.slope_px) ** 2)
        print(f"with the slope's share (sigma_u {args.slope_px:g} px):")
        print(line("all", e, sig_slope))
        by_slope(e, sig_slope)
    # Against the depth image's plane at the reading instead of the reading itself: the plane's
    # depth where the reference point projects, Z + ∇Z·(π(P) − x) (∇Z per normalized unit). The
    # track's own error then drops out of the depth.
    e_plane = e + np.nan_to_num(grad[:, 0]) * fx * dx + np.nan_to_num(grad[:, 1]) * fy * dy
    print("against the plane at the reading, where the reference point projects:")
    print(line("all", e_plane, sig))
    by_slope(e_plane, sig)
    print("by the window's relative spread:")
    for lo, hi in ((0, 0.01), (0.01, 0.02), (0.02, 0.04), (0.04, 0.08), (0.08, 1e9)):
        m = np.isfinite(spread) & (spread >= lo) & (spread < hi)
        if m.sum() >= 20:
            print(line(f"{lo:g}-{f'{hi:g}' if hi < 1e9 else ''}", e[m], sig[m]))
    print("by the depth image around the reading:")
    print(line("at a depth discontinuity", e[edge], sig[edge]))
    print(line("elsewhere", e[~edge], sig[~edge]))


if __name__ == "__main__":
    main()
