#!/usr/bin/env python3
"""Error of an estimate over time against a ground truth (both TUM: t x y z qx qy qz qw).

Prints, every STEP matched poses, the time since the ground truth's first pose, the position
error after an SE(3) alignment of the positions (Umeyama, as rgbdvio_eval) and the tilt error:
the angle between the estimate's and the truth's gravity direction in the body frame
(R_w_bᵀ ẑ), which no alignment about the vertical changes. Both files must be gravity-aligned
(z up), as rgbdvio_run's output and rgbdvio_sim's ground truth are.

    /usr/bin/python3 benchmarks/error_over_time.py GT.tum EST.tum [--step 30] [--max-diff 0.02] [--after 4,6,10]

--after S1,S2 also splits the estimate S seconds after its first pose and gives the ATE of the
part before and of the part from then on, each aligned on itself: where the whole figure's error is.
"""
import argparse
import sys

import numpy as np

from trajectory_math import nearest, rotation_matrix, umeyama


def load(path):
    try:
        a = np.loadtxt(path, comments="#", ndmin=2)
    except (OSError, ValueError) as e:
        sys.exit(f"error_over_time: cannot read {path}: {e}")
    if a.shape[1] < 8 or len(a) == 0:
        sys.exit(f"error_over_time: {path} is not a TUM trajectory (t x y z qx qy qz qw)")
    return a


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("gt")
    ap.add_argument("est")
    ap.add_argument("--step", type=int, default=30, help="print every STEP matched poses")
    ap.add_argument("--max-diff", type=float, default=0.02, help="association tolerance, s")
    ap.add_argument("--after", default="", metavar="S1,S2,...",
                    help="also split the estimate S seconds after its first pose: the ATE of each part, aligned on itself")
    a = ap.parse_args()
    if a.step < 1:
        sys.exit("error_over_time: --step must be >= 1")
    try:
        after = [float(x) for x in a.after.split(",") if x.strip()]
    except ValueError:
        sys.exit(f"error_over_time: --after wants seconds separated by commas, got '{a.after}'")
    gt, est = load(a.gt), load(a.est)
    pick, ok = nearest(gt[:, 0], est[:, 0], a.max_diff)
    if ok.sum() < 3:
        sys.exit("error_over_time: fewer than 3 poses associated")
    E, G = est[ok], gt[pick[ok]]
    P, Q = E[:, 1:4], G[:, 1:4]
    R, t, _ = umeyama(P, Q, with_scale=False)
    err = np.linalg.norm(P @ R.T + t - Q, axis=1)
    tilt = np.array([np.degrees(np.arccos(np.clip((rotation_matrix(e[4:8]).T @ [0, 0, 1]) @ (rotation_matrix(g[4:8]).T @ [0, 0, 1]),
                                                  -1.0, 1.0))) for e, g in zip(E, G)])
    print(f"matched {len(err)}  ATE rmse {np.sqrt((err ** 2).mean()):.4f} m  "
          f"tilt error median {np.median(tilt):.2f} max {tilt.max():.2f} deg")
    def part_ate(part):
        Rp, tp, _ = umeyama(P[part], Q[part], with_scale=False)
        return np.sqrt((np.linalg.norm(P[part] @ Rp.T + tp - Q[part], axis=1) ** 2).mean())

    for s in after:
        later = E[:, 0] >= E[0, 0] + s
        if later.sum() < 3 or (~later).sum() < 3:
            sys.exit(f"error_over_time: --after {s:g}: fewer than 3 poses on one side")
        print(f"split {s:g} s after the first pose: before {part_ate(~later):.4f} m ({(~later).sum()} poses), "
              f"from then on {part_ate(later):.4f} m ({later.sum()} poses), each part aligned on itself")
    print("t [s]  position error [m]  tilt error [deg]")
    for i in range(0, len(err), a.step):
        print(f"{E[i, 0] - gt[0, 0]:6.2f}  {err[i]:.4f}  {tilt[i]:.2f}")


if __name__ == "__main__":
    main()
