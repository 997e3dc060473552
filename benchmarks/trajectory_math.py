"""Rotations and alignment shared by the benchmark scripts (numpy only).

Quaternions are (x, y, z, w), as in TUM trajectories."""
import numpy as np


def rotation_matrix(q):
    """The rotation matrix of a quaternion (x, y, z, w); q need not be normalized."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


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
