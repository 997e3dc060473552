"""Rotations and alignment shared by the benchmark scripts (numpy only).

Quaternions are (x, y, z, w), as in TUM trajectories."""
import numpy as np


def rotation_matrix(q):
    """The rotation matrix of a quaternion (x, y, z, w); q need not be normalized."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def exp_so3(r):
    """The rotation matrix of a rotation vector r (radians)."""
    a = np.linalg.norm(r)
    if a < 1e-12:
        return np.eye(3)
    k = r / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def umeyama(src, dst, with_scale):
    """R, t, s minimising |dst - (s R src + t)| over point rows (Umeyama 1991)."""
    ms, md = src.mean(0), dst.mean(0)
    S, D = src - ms, dst - md
    U, sv, Vt = np.linalg.svd(D.T @ S / len(src))
    W = np.eye(3)
    W[2, 2] = np.sign(np.linalg.det(U @ Vt))
    R = U @ W @ Vt
    s = (sv * np.diag(W)).sum() / ((S ** 2).sum() / len(src)) if with_scale else 1.0
    return R, md - s * R @ ms, s


def nearest(t_ref, t, max_diff):
    """For each time in t, the index of the nearest time in the sorted t_ref, and whether it is
    within max_diff (same units)."""
    idx = np.clip(np.searchsorted(t_ref, t), 1, len(t_ref) - 1)
    prev = idx - 1
    pick = np.where(np.abs(t_ref[prev] - t) < np.abs(t_ref[idx] - t), prev, idx)
    return pick, np.abs(t_ref[pick] - t) <= max_diff


def interpolate_pose(gt, t):
    """(R_w_b, p_w_b) at time t (s) from rows (t, p, q(x, y, z, w)) of a TUM trajectory: the
    neighbouring poses blended linearly (quaternions on the same hemisphere, renormalized by
    rotation_matrix); clamped to the first or last interval outside it."""
    i = int(np.clip(np.searchsorted(gt[:, 0], t) - 1, 0, len(gt) - 2))
    a = (t - gt[i, 0]) / (gt[i + 1, 0] - gt[i, 0])
    q0, q1 = gt[i, 4:8], gt[i + 1, 4:8]
    q1 = q1 if q0 @ q1 > 0 else -q1
    return rotation_matrix((1 - a) * q0 + a * q1), (1 - a) * gt[i, 1:4] + a * gt[i + 1, 1:4]
