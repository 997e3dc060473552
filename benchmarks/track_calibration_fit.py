#!/usr/bin/env python3
"""Which calibration errors a real recording's tracks show: fits small corrections of the
calibration to the front end's tracks against the motion capture, and prints how far each set
of corrections lowers the tracks' error.

Each track's point is placed at its first sight with depth through the capture's pose (as
benchmarks/track_errors.py does); every later observation within --max-age frames is compared
with that point's projection. The corrections, fitted by robust least squares (soft-L1, 3 px):
  rot    the camera-body rotation turned by a rotation vector (camera frame)
  lever  the camera centre moved from where the calibration puts it (camera frame, m)
  scale  the depth reading s times the true depth
  K      the focal lengths and the principal point (px)
  k1     a residual radial distortion of the undistorted image
  dt     the capture's clock shifted against the camera's (ms)
  rows   no parameter: each sight is taken from its raw pixel at its row's time,
         t + R (v/H - 1/2) with R the calibration's rolling_shutter_tr, instead of as the front
         end moved it to the middle row's time along its image velocity
  rs     that readout R changed from the calibration's (ms), with the sights at their rows' times
A set that lowers the median error by little names errors the tracks do not show; what no set
removes is the tracks' own error.

It then splits that error along and across each pixel's motion, by image speed, and asks
whether the sights of one frame share their error along the motion, as a wrong stamp of that
frame would: it fits each frame one time shift δ, jointly over all sights (r ≈ δ_t u̇_t − δ_0 u̇_0
for a sight in frame t of a point placed in frame 0; --frame-shifts-csv writes them), and prints
how much of the along-motion error that removes, against the same fit on frames whose sights
were shuffled among them (what one parameter per frame removes from errors that share nothing).

    rgbdvio_run DIR --out T.tum --tracks-csv TRACKS.csv
    /usr/bin/python3 benchmarks/track_calibration_fit.py DIR TRACKS.csv [--max-age 20] [--samples 40000]

DIR is a converted recording (rgbdvio_sim --from-recording), whose groundtruth.tum holds the
capture's poses of the body and calibration.yaml the undistorted camera and T_b_c.
"""
import argparse
import os
import re
import sys

import numpy as np

from calibration_yaml import yaml_matrix, yaml_scalar

try:
    from scipy.optimize import least_squares
    from scipy.spatial.transform import Rotation, Slerp
except ImportError:
    sys.exit("track_calibration_fit: needs scipy (Debian: python3-scipy)")

SETS = [[], ["rot"], ["rot", "dt"], ["rot", "rows"], ["rot", "dt", "rows"], ["rot", "rs"], ["rot", "dt", "rs"],
        ["rot", "lever"], ["rot", "scale"], ["rot", "K"], ["rot", "k1"], ["rot", "lever", "scale", "K", "k1", "dt", "rs"]]
SIZE = {"rot": 3, "lever": 3, "scale": 1, "K": 4, "k1": 1, "dt": 1, "rows": 0, "rs": 1}
SPEED_BINS = [(0, 200), (200, 400), (400, 700), (700, 1000), (1000, float("inf"))]  # px/s


def observations(tracks_csv, max_age, t_min, t_max, samples, rng):
    """(t0, x0, y0, z0, t, x, y, image speed [px/s], age [frames], u̇, v̇, u̇0, v̇0 [px/s], u0, v0,
    u, v [raw px]) for each later sight of a track within max_age frames of its first sight with
    depth; at most `samples` of them, drawn at random. The velocity u̇ is the pixel's motion since the track's previous
    frame; u̇0 is the one at the first sight (to it, or from it when the track starts there)."""
    try:
        tr = np.loadtxt(tracks_csv, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError) as e:
        sys.exit(f"track_calibration_fit: cannot read {tracks_csv}: {e}")
    if tr.shape[1] < 8:
        sys.exit(f"track_calibration_fit: {tracks_csv} is not rgbdvio_run's --tracks-csv")
    tr = tr[np.lexsort((tr[:, 0], tr[:, 1]))]
    ids = tr[:, 1].astype(np.int64)
    starts = np.flatnonzero(np.r_[True, ids[1:] != ids[:-1]])
    ends = np.r_[starts[1:], len(ids)]
    rows = []
    for s, e in zip(starts, ends):
        o = tr[s:e]
        with_depth = np.flatnonzero(o[:, 7] > 0)
        if not len(with_depth):
            continue
        k0 = with_depth[0]
        if len(o) < 2:
            continue
        a, b = (k0 - 1, k0) if k0 > 0 else (k0, k0 + 1)
        dt0 = 1e-9 * (o[b, 0] - o[a, 0])
        du0, dv0 = (o[b, 3] - o[a, 3]) / dt0, (o[b, 4] - o[a, 4]) / dt0
        for k in range(k0 + 1, min(len(o), k0 + 1 + max_age)):
            dt = 1e-9 * (o[k, 0] - o[k - 1, 0])
            du, dv = (o[k, 3] - o[k - 1, 3]) / dt, (o[k, 4] - o[k - 1, 4]) / dt
            rows.append((o[k0, 0] * 1e-9, o[k0, 5], o[k0, 6], o[k0, 7], o[k, 0] * 1e-9, o[k, 5], o[k, 6],
                         np.hypot(du, dv), k - k0, du, dv, du0, dv0, o[k0, 3], o[k0, 4], o[k, 3], o[k, 4]))
    a = np.array(rows)
    if len(a) == 0:
        sys.exit("track_calibration_fit: no track seen again after a sight with depth")
    a = a[(a[:, 0] > t_min) & (a[:, 4] < t_max)]
    if len(a) > samples:
        a = a[rng.choice(len(a), samples, replace=False)]
    return a


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sequence")
    ap.add_argument("tracks")
    ap.add_argument("--max-age", type=int, default=20, help="frames after the first sight with depth")
    ap.add_argument("--samples", type=int, default=40000, help="observations used (drawn at random)")
    ap.add_argument("--seed", type=int, default=1, help="of the draw")
    ap.add_argument("--frame-shifts-csv", help="write each frame's fitted time shift here (t [s], shift [s])")
    args = ap.parse_args()
    if args.max_age < 1 or args.samples < 100:
        sys.exit("track_calibration_fit: --max-age must be >= 1 and --samples >= 100")
    cal = open(os.path.join(args.sequence, "calibration.yaml")).read()
    fx, fy = yaml_scalar(cal, "fx"), yaml_scalar(cal, "fy")
    cx, cy, height = yaml_scalar(cal, "cx"), yaml_scalar(cal, "cy"), yaml_scalar(cal, "image_height")
    readout = yaml_scalar(cal, "rolling_shutter_tr") if re.search(r"^\s*rolling_shutter:\s*1", cal, re.M) else 0.0
    R_b_c = yaml_matrix(cal, "extrinsicRotation").reshape(3, 3)
    U, _, Vt = np.linalg.svd(R_b_c)
    R_b_c = U @ Vt
    p_b_c = yaml_matrix(cal, "extrinsicTranslation")
    gt = np.loadtxt(os.path.join(args.sequence, "groundtruth.tum"), comments="#", ndmin=2)
    A = observations(args.tracks, args.max_age, gt[0, 0] + 0.05, gt[-1, 0] - 0.05, args.samples,
                     np.random.default_rng(args.seed))
    # Times from the capture's first pose: a shift of a millisecond's fraction must not drown in
    # the rounding of seconds since 1970.
    t_ref = gt[0, 0]
    gt[:, 0] -= t_ref
    A[:, 0] -= t_ref
    A[:, 4] -= t_ref
    slerp = Slerp(gt[:, 0], Rotation.from_quat(gt[:, 4:8]))
    n = len(A)

    def camera_pose(t):
        R_w_b = slerp(t).as_matrix()
        p_w_b = np.stack([np.interp(t, gt[:, 0], gt[:, 1 + i]) for i in range(3)], 1)
        return R_w_b @ R_b_c, np.einsum("nij,j->ni", R_w_b, p_b_c) + p_w_b

    def unpack(theta, names):
        p = {"rot": np.zeros(3), "lever": np.zeros(3), "scale": 1.0, "K": np.zeros(4), "k1": 0.0, "dt": 0.0,
             "rs": 0.0, "rows": "rows" in names or "rs" in names}
        i = 0
        for name in names:
            if SIZE[name] == 0:
                continue
            v = theta[i:i + SIZE[name]]
            p[name] = v if SIZE[name] > 1 else v[0]
            i += SIZE[name]
        return p

    def residuals(theta, names):
        p = unpack(theta, names)
        dK = p["K"]
        sx, sy, ox, oy = 1 + dK[0] / fx, 1 + dK[1] / fy, dK[2] / fx, dK[3] / fy

        def corrected(x, y):
            x, y = (x - ox) / sx, (y - oy) / sy
            r2 = x * x + y * y
            return x * (1 + p["k1"] * r2), y * (1 + p["k1"] * r2)

        if not p["rows"]:  # the front end's sights, moved to the middle row's time
            x0, y0 = corrected(A[:, 1], A[:, 2])
            x1, y1 = corrected(A[:, 5], A[:, 6])
            t0, t1 = A[:, 0], A[:, 4]
        else:  # the raw pixels, each at its row's time
            R = readout + 1e-3 * p["rs"]
            x0, y0 = corrected((A[:, 13] - cx) / fx, (A[:, 14] - cy) / fy)
            x1, y1 = corrected((A[:, 15] - cx) / fx, (A[:, 16] - cy) / fy)
            t0 = A[:, 0] + R * (A[:, 14] / height - 0.5)
            t1 = A[:, 4] + R * (A[:, 16] / height - 0.5)
        Rc = Rotation.from_rotvec(p["rot"]).as_matrix()
        R0, c0 = camera_pose(t0 + 1e-3 * p["dt"])
        R1, c1 = camera_pose(t1 + 1e-3 * p["dt"])
        ray = np.stack([x0, y0, np.ones(n)], 1) * (A[:, 3] / p["scale"])[:, None]
        P_w = np.einsum("nij,nj->ni", R0, ray @ Rc.T + p["lever"]) + c0
        q = (np.einsum("nji,nj->ni", R1, P_w - c1) - p["lever"]) @ Rc
        return np.concatenate([fx * (x1 - q[:, 0] / q[:, 2]), fy * (y1 - q[:, 1] / q[:, 2])])

    print(f"{n} observations of tracks up to {args.max_age} frames after their first sight with depth")
    rot_residuals = None
    print("| corrections | median error [px] | p90 [px] | fitted |")
    print("|---|---:|---:|---|")
    for names in SETS:
        theta = np.concatenate([np.ones(1) if k == "scale" else np.zeros(SIZE[k]) for k in names]) if names else []
        if len(theta):
            theta = least_squares(residuals, theta, args=(names,), loss="soft_l1", f_scale=3.0, x_scale="jac",
                                  diff_step=1e-3).x
        r = residuals(np.asarray(theta, float), names)
        e = np.hypot(r[:n], r[n:])
        p = unpack(np.asarray(theta, float), names)
        fitted = []
        if "rot" in names:
            fitted.append("rotation (%.2f, %.2f, %.2f)°" % tuple(np.degrees(p["rot"])))
        if "lever" in names:
            fitted.append("lever (%.1f, %.1f, %.1f) mm" % tuple(1e3 * p["lever"]))
        if "scale" in names:
            fitted.append("depth scale %.4f" % p["scale"])
        if "K" in names:
            fitted.append("fx %+.1f fy %+.1f cx %+.1f cy %+.1f px" % tuple(p["K"]))
        if "k1" in names:
            fitted.append("k1 %+.4f" % p["k1"])
        if "dt" in names:
            fitted.append("dt %+.1f ms" % p["dt"])
        if "rs" in names:
            fitted.append("readout %.1f ms" % (1e3 * readout + p["rs"]))
        elif "rows" in names:
            fitted.append("readout %.1f ms (the calibration's)" % (1e3 * readout))
        print(f"| {' + '.join(names) or 'none'} | {np.median(e):.2f} | {np.percentile(e, 90):.2f} | {'; '.join(fitted)} |")
        if names == ["rot"]:
            rot_residuals = r
    # The error by the pixel's speed, with the rotation corrected: motion blur and any error of
    # the rows' timing grow with it.
    by_speed = np.hypot(rot_residuals[:n], rot_residuals[n:])
    print("\nerror by image speed, rotation corrected (median [px] / observations): "
          "all ages | 1-3 frames after the first sight")
    for lo, hi in SPEED_BINS:
        m = (A[:, 7] >= lo) & (A[:, 7] < hi)
        young = m & (A[:, 8] <= 3)
        cells = [f"{np.median(by_speed[x]):.2f} / {int(x.sum())}" if x.sum() else "- / 0" for x in (m, young)]
        print(f"  {lo:4.0f}-{hi:<5.0f} px/s: {cells[0]} | {cells[1]}")
    # Blur spreads a feature along its motion: an error mostly along it is the KLT's uncertainty
    # in a smeared patch, one as large across it is not blur.
    speed = np.maximum(A[:, 7], 1e-9)
    along = (rot_residuals[:n] * A[:, 9] + rot_residuals[n:] * A[:, 10]) / speed
    across = (rot_residuals[n:] * A[:, 9] - rot_residuals[:n] * A[:, 10]) / speed
    print("\nerror along and across the pixel's motion, rotation corrected (median |along| / |across| [px], "
          "mean along [px])")
    for lo, hi in SPEED_BINS:
        m = (A[:, 7] >= lo) & (A[:, 7] < hi)
        if m.sum():
            print(f"  {lo:4.0f}-{hi:<5.0f} px/s: {np.median(np.abs(along[m])):.2f} / {np.median(np.abs(across[m])):.2f}, "
                  f"{np.mean(along[m]):+.2f}")
    times, shifts = frame_time_shifts(A, rot_residuals[:n], rot_residuals[n:], np.random.default_rng(args.seed + 1))
    if args.frame_shifts_csv:
        np.savetxt(args.frame_shifts_csv, np.c_[times + t_ref, shifts], delimiter=",", fmt="%.6f,%.6f",
                   header="t_s,shift_s", comments="")


def per_frame_shift(frame0, frame1, du0, dv0, du1, dv1, ru, rv):
    """Each frame's time shift δ, fitted jointly to every sight: a sight's error is
    r ≈ δ_t u̇_t − δ_0 u̇_0, its later frame's shift moving the pixel and its first frame's the
    point placed from it. Damped sparse least squares, twice, the second time without the sights
    beyond 3× the first pass's median absolute residual. Returns the shifts and the residual left."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.linalg import lsqr
    frames, idx = np.unique(np.r_[frame0, frame1], return_inverse=True)
    n = len(frame0)
    i0, i1 = idx[:n], idx[n:]
    rows = np.r_[np.arange(n), np.arange(n), n + np.arange(n), n + np.arange(n)]
    cols = np.r_[i1, i0, i1, i0]
    vals = np.r_[du1, -du0, dv1, -dv0]
    b = np.r_[ru, rv]
    keep = np.ones(n, bool)
    for _ in range(2):
        w = np.r_[keep, keep].astype(float)
        M = coo_matrix((vals * w[rows], (rows, cols)), shape=(2 * n, len(frames))).tocsr()
        delta = lsqr(M, b * w, damp=1.0)[0]  # 1 px/s against a shift of 1 s: a frame seen by none stays at 0
        left_u = ru - (delta[i1] * du1 - delta[i0] * du0)
        left_v = rv - (delta[i1] * dv1 - delta[i0] * dv0)
        res = np.hypot(left_u, left_v)
        keep = res <= 3.0 * np.median(res)
    return frames, delta, left_u, left_v


def frame_time_shifts(A, ru, rv, rng):
    """Prints the per-frame time shifts that the sights of each frame share, and the control."""
    frame0 = np.round(A[:, 0] * 1e4).astype(np.int64)  # stamps to 0.1 ms
    frame1 = np.round(A[:, 4] * 1e4).astype(np.int64)
    du0, dv0, du1, dv1 = A[:, 11], A[:, 12], A[:, 9], A[:, 10]
    speed = np.maximum(A[:, 7], 1e-9)

    def along(u, v):
        return np.abs(u * du1 + v * dv1) / speed

    fast = A[:, 7] >= 400
    frames, delta, lu, lv = per_frame_shift(frame0, frame1, du0, dv0, du1, dv1, ru, rv)
    all_frames = np.r_[frame0, frame1]
    shuffled = rng.permutation(all_frames)
    n = len(frame0)
    _, _, su, sv = per_frame_shift(shuffled[:n], shuffled[n:], du0, dv0, du1, dv1, ru, rv)
    print(f"\nper-frame time shift shared by a frame's sights ({len(frames)} frames)")
    print(f"  δ: median {1e3 * np.median(delta):+.1f} ms, std {1e3 * np.std(delta):.1f} ms, "
          f"MAD {1e3 * 1.4826 * np.median(np.abs(delta - np.median(delta))):.1f} ms, "
          f"lag-1 correlation {np.corrcoef(delta[:-1], delta[1:])[0, 1]:+.2f}")
    print("  median |along| [px]: all sights | >= 400 px/s")
    for name, u, v in (("none", ru, rv), ("per frame", lu, lv), ("per shuffled frame", su, sv)):
        a = along(u, v)
        print(f"    {name:<19} {np.median(a):.2f} | {np.median(a[fast]):.2f}")
    return frames * 1e-4, delta


if __name__ == "__main__":
    main()
