#!/usr/bin/env python3
"""The estimator's whole state against a ground truth that has one: position, velocity and both
biases over time, the estimate aligned to the truth by the SE(3) that best fits the positions.

    rgbdvio_run DIR --out T.tum --states STATES.csv
    /usr/bin/python3 benchmarks/state_errors.py DIR/state_groundtruth_estimate0/data.csv STATES.csv [--step 15] [--until 10]

The truth is the EuRoC-style state file that rgbdvio_sim writes (simulated sequences and
converted recordings: t_ns, p, q_wxyz, v, b_g, b_a); STATES.csv is rgbdvio_run's --states.
Every STEP rows it prints the time since the truth's first row, the position and velocity
errors, the speed, the estimated and the true accelerometer bias and the gyroscope bias error.
Where the errors are large while the speed is small, the state (velocity, biases), not the
motion, is what the window has wrong.
"""
import argparse
import sys

import numpy as np

from trajectory_math import nearest, umeyama


def load(path, columns, what):
    try:
        a = np.genfromtxt(path, delimiter=",", comments="#", usecols=range(columns))
    except (OSError, ValueError) as e:
        sys.exit(f"state_errors: cannot read {path}: {e}")
    if a.ndim != 2 or len(a) < 3:
        sys.exit(f"state_errors: {path} is not {what}")
    return a


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("truth")
    ap.add_argument("states")
    ap.add_argument("--step", type=int, default=15, help="print every STEP estimated states")
    ap.add_argument("--until", type=float, default=float("inf"), help="seconds since the truth's first row")
    ap.add_argument("--max-diff-ms", type=float, default=6.0, help="association tolerance")
    a = ap.parse_args()
    if a.step < 1:
        sys.exit("state_errors: --step must be >= 1")
    gt = load(a.truth, 17, "a state ground truth (t_ns, p, q, v, b_g, b_a)")
    est = load(a.states, 17, "rgbdvio_run's --states")
    pick, ok = nearest(gt[:, 0], est[:, 0], a.max_diff_ms * 1e6)
    if ok.sum() < 3:
        sys.exit("state_errors: fewer than 3 states associated")
    E, G = est[ok], gt[pick[ok]]
    R, p, _ = umeyama(E[:, 1:4], G[:, 1:4], with_scale=False)
    print("t [s]  position error [m]  velocity error [m/s]  speed [m/s]  accel bias, estimated  true [m/s²]"
          "  gyro bias error [rad/s]")
    t0 = gt[0, 0]
    for k in range(0, len(E), a.step):
        t = 1e-9 * (E[k, 0] - t0)
        if t > a.until:
            break
        dp = np.linalg.norm(R @ E[k, 1:4] + p - G[k, 1:4])
        dv = np.linalg.norm(R @ E[k, 8:11] - G[k, 8:11])
        ba = " ".join(f"{x:+.3f}" for x in E[k, 14:17])
        ba_true = " ".join(f"{x:+.3f}" for x in G[k, 14:17])
        print(f"{t:6.2f}  {dp:.4f}  {dv:.4f}  {np.linalg.norm(G[k, 8:11]):.3f}  ({ba})  ({ba_true})  "
              f"{np.linalg.norm(E[k, 11:14] - G[k, 11:14]):.4f}")


if __name__ == "__main__":
    main()
