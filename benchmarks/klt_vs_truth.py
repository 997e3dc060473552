#!/usr/bin/env python3
"""KLT tracks against the truth on a simulated sequence (rgbdvio_sim's output folder): corners
detected in frame K (Shi-Tomasi, as the front end: 150 at most, quality 0.01, 30 px apart) and
backprojected with the frame's depth image, tracked frame to frame for N frames with OpenCV's
pyramidal KLT at the front end's defaults (17 px window, 3 levels, 30 iterations, epsilon
0.01, forward-backward check 0.5 px on the finest level, tracker.* in rgbdvio_run
--print-options), and compared with the true projection of those points (the ground-truth
pose, interpolated at the frame's stamp, and the calibration's T_b_c). Reports per start frame
the median track error along the true flow, which a tracker lagging or leading the image
motion would bias, and the RMS error (occlusions included). Use an ideal-depth sequence
(render: depth_noise 0, quantize_depth 0), or the backprojection adds the depth noise.

  /usr/bin/python3 benchmarks/klt_vs_truth.py SEQ_DIR [--start 30,60,...] [--frames 3]

Needs numpy and OpenCV's Python binding (python3-opencv).
"""
import argparse
import glob
import os

import cv2
import numpy as np

from calibration_yaml import yaml_matrix, yaml_scalar
from trajectory_math import interpolate_pose


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sequence")
    ap.add_argument("--start", default="30,60,100,150,200,250,300,350,400,450,500,550,600")
    ap.add_argument("--frames", type=int, default=3)
    args = ap.parse_args()
    d = args.sequence
    cal = open(os.path.join(d, "calibration.yaml")).read()
    fx, fy, cx, cy = (yaml_scalar(cal, k) for k in ("fx", "fy", "cx", "cy"))
    R_b_c = yaml_matrix(cal, "extrinsicRotation").reshape(3, 3)
    U, _, Vt = np.linalg.svd(R_b_c)
    R_b_c = U @ Vt
    p_b_c = yaml_matrix(cal, "extrinsicTranslation")
    depth_scale = yaml_scalar(cal, "depth_scale")
    stamps = sorted(int(os.path.basename(f)[:-4]) for f in glob.glob(os.path.join(d, "cam0", "data", "*.png")))
    gt = np.array([[float(x) for x in line.split()] for line in open(os.path.join(d, "groundtruth.tum"))
                   if line.strip() and not line.startswith("#")])

    def T_w_c(t_ns):
        t = 1e-9 * t_ns
        R_w_b, p_w_b = interpolate_pose(gt, t)
        return R_w_b @ R_b_c, R_w_b @ p_b_c + p_w_b

    def image(k):
        return cv2.imread(os.path.join(d, "cam0", "data", f"{stamps[k]}.png"), cv2.IMREAD_GRAYSCALE)

    def depth(k):
        return cv2.imread(os.path.join(d, "depth0", "data", f"{stamps[k]}.png"), cv2.IMREAD_UNCHANGED) / depth_scale

    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 0.01)
    all_along, all_flow = [], []
    for k0 in (int(s) for s in args.start.split(",")):
        if k0 + args.frames >= len(stamps):
            continue
        I0, Z0 = image(k0), depth(k0)
        pts = cv2.goodFeaturesToTrack(I0, 150, 0.01, 30, blockSize=3).reshape(-1, 2)
        z = np.array([Z0[int(round(p[1])), int(round(p[0]))] for p in pts])
        ok = (z > 0.3) & (z < 5.0)
        pts, z = pts[ok], z[ok]
        R0, t0 = T_w_c(stamps[k0])
        P_w = (R0 @ np.stack([(pts[:, 0] - cx) / fx * z, (pts[:, 1] - cy) / fy * z, z], 1).T).T + t0
        cur = pts.astype(np.float32).copy()
        alive = np.ones(len(pts), bool)
        prev = I0
        for k in range(k0 + 1, k0 + args.frames + 1):
            I = image(k)
            nxt, st, _ = cv2.calcOpticalFlowPyrLK(prev, I, cur, cur.copy(), winSize=(17, 17), maxLevel=3,
                                                  criteria=criteria, flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
            back, st2, _ = cv2.calcOpticalFlowPyrLK(I, prev, nxt, cur.copy(), winSize=(17, 17), maxLevel=0,
                                                    criteria=criteria, flags=cv2.OPTFLOW_USE_INITIAL_FLOW)
            alive &= (st.reshape(-1) == 1) & (st2.reshape(-1) == 1) & (np.linalg.norm(back - cur, axis=1) < 0.5)
            cur, prev = nxt, I
        R, t = T_w_c(stamps[k0 + args.frames])
        P_c = (R.T @ (P_w - t).T).T
        proj = np.stack([fx * P_c[:, 0] / P_c[:, 2] + cx, fy * P_c[:, 1] / P_c[:, 2] + cy], 1)
        e, flow = (cur - proj)[alive], (proj - pts)[alive]
        n = np.linalg.norm(flow, axis=1) + 1e-9
        along = (e * flow / n[:, None]).sum(1)
        all_along += list(along)
        all_flow += list(n)
        print(f"frame {k0}: {alive.sum()} tracks, mean flow {n.mean():.1f} px, error along the flow: median "
              f"{np.median(along):+.3f} px, rms error {np.sqrt((e ** 2).sum(1).mean()):.3f} px")
    a = np.array(all_along)
    print(f"all: {len(a)} tracks, median error along the flow {np.median(a):+.3f} px over a median flow of "
          f"{np.median(all_flow):.1f} px")


if __name__ == "__main__":
    main()
