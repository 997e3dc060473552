#!/usr/bin/env python3
"""Systematic errors of an estimated trajectory that the ATE alone does not tell apart:

- scale, two ways: the Sim(3) alignment's (which drift and noise also move) and the local
  scale, sum(de . dg) / sum(dg . dg) over all pairs of poses DT seconds apart (de, dg: the
  estimate's and the truth's displacements; noise in de does not bias it);
- the local scale per camera axis (x right, y down, z forward) with --calibration, whose
  extrinsicRotation gives R_b_c;
- a lag: the ATE with the estimate's stamps shifted by -10..+10 ms (best shift and its ATE).

  /usr/bin/python3 benchmarks/trajectory_bias.py GT.tum EST.tum [EST2.tum ...]
                                                 [--dt 1.0] [--calibration calibration.yaml]

Trajectories in TUM format (stamps in seconds, or nanoseconds when they exceed 1e12); the truth
is interpolated linearly at the estimate's stamps. Needs numpy.
"""
import argparse
import re
import sys

import numpy as np

from trajectory_math import rotation_matrix, umeyama


def load_tum(path):
    rows = []
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            rows.append([float(x) for x in line.replace(",", " ").split()[:8]])
    a = np.array(rows)
    if a.size == 0:
        sys.exit(f"{path}: no poses")
    if a[0, 0] > 1e12:
        a[:, 0] *= 1e-9
    return a


def truth_at(gt, t):
    return np.stack([np.interp(t, gt[:, 0], gt[:, k]) for k in (1, 2, 3)], 1)


def ate(gt, est, shift=0.0):
    t = est[:, 0] + shift
    ok = (t >= gt[0, 0]) & (t <= gt[-1, 0])
    P, E = truth_at(gt, t[ok]), est[ok, 1:4]
    R, tr, _ = umeyama(E, P, False)
    return float(np.sqrt((((R @ E.T).T + tr - P) ** 2).sum(1).mean()))


def read_r_b_c(path):
    text = open(path).read()
    m = re.search(r"extrinsicRotation:.*?data:\s*\[([^\]]*)\]", text, re.S)
    if not m:
        sys.exit(f"{path}: no extrinsicRotation")
    R = np.array([float(x) for x in m.group(1).replace("\n", " ").split(",")]).reshape(3, 3)
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def analyse(gt, est, dt, R_b_c):
    ok = (est[:, 0] >= gt[0, 0]) & (est[:, 0] <= gt[-1, 0])
    est = est[ok]
    t = est[:, 0]
    P, E = truth_at(gt, t), est[:, 1:4]
    R, tr, _ = umeyama(E, P, False)
    A = (R @ E.T).T + tr
    _, _, s = umeyama(E, P, True)
    # Pairs (i, j) with t_j the first stamp at least dt after t_i.
    j = np.searchsorted(t, t + dt)
    i = np.nonzero(j < len(t))[0]
    j = j[i]
    dg, de = P[j] - P[i], A[j] - A[i]
    out = {"ate": ate(gt, est), "sim3_scale": s, "local_scale": float((de * dg).sum() / (dg * dg).sum())}
    if R_b_c is not None:
        # Displacements in the camera frame of pose i (the truth's rotation for both: the
        # alignment leaves the estimate's rotations within a fraction of a degree of it).
        qi = np.stack([np.interp(t[i], gt[:, 0], gt[:, k]) for k in (4, 5, 6, 7)], 1)
        num, den = np.zeros(3), np.zeros(3)
        for n, q in enumerate(qi):
            R_w_c = rotation_matrix(q) @ R_b_c
            g, e = R_w_c.T @ dg[n], R_w_c.T @ de[n]
            num += e * g
            den += g * g
        out["axis_scale"] = num / den
    shifts = np.arange(-10, 11) * 1e-3
    errors = [ate(gt, est, sh) for sh in shifts]
    k = int(np.argmin(errors))
    out["best_shift_ms"], out["best_shift_ate"] = 1e3 * shifts[k], errors[k]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gt")
    ap.add_argument("estimates", nargs="+")
    ap.add_argument("--dt", type=float, default=1.0, help="seconds between the poses of a pair (1)")
    ap.add_argument("--calibration", help="calibration.yaml: also the local scale per camera axis")
    args = ap.parse_args()
    gt = load_tum(args.gt)
    R_b_c = read_r_b_c(args.calibration) if args.calibration else None
    for path in args.estimates:
        r = analyse(gt, load_tum(path), args.dt, R_b_c)
        line = (f"{path}: ATE {r['ate']:.4f} m, Sim(3) scale {r['sim3_scale']:.5f}, local scale "
                f"({args.dt:g} s) {r['local_scale']:.5f}")
        if "axis_scale" in r:
            line += " (camera x/y/z " + "/".join(f"{v:.4f}" for v in r["axis_scale"]) + ")"
        line += f", best shift {r['best_shift_ms']:+.0f} ms (ATE {r['best_shift_ate']:.4f} m)"
        print(line)


if __name__ == "__main__":
    main()
