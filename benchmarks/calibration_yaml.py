"""Fields of the project's calibration.yaml (OpenCV matrices and scalars), read without a YAML
library, for the benchmark scripts."""
import os
import re
import sys
from types import SimpleNamespace

import numpy as np


def yaml_matrix(text, key):
    """The `data: [...]` list of the matrix named `key`, flat."""
    m = re.search(key + r":.*?data:\s*\[([^\]]*)\]", text, re.S)
    if not m:
        sys.exit(f"calibration.yaml: no {key}")
    return np.array([float(x) for x in m.group(1).replace("\n", " ").split(",")])


def yaml_scalar(text, key):
    """The number on the line `key: value`."""
    m = re.search(r"^\s*" + key + r":\s*([-+0-9.eE]+)", text, re.M)
    if not m:
        sys.exit(f"calibration.yaml: no {key}")
    return float(m.group(1))


def sequence_camera(sequence_dir, turn_rotation=np.eye(3)):
    """A sequence folder's camera (fx, fy, cx, cy, width, height, depth_scale) and T_b_c (R_b_c
    made orthonormal, then turned by `turn_rotation` in the camera frame: R_b_c <- R_b_c turn)
    from its calibration.yaml."""
    cal = open(os.path.join(sequence_dir, "calibration.yaml")).read()
    R_b_c = yaml_matrix(cal, "extrinsicRotation").reshape(3, 3)
    U, _, Vt = np.linalg.svd(R_b_c)
    return SimpleNamespace(
        fx=yaml_scalar(cal, "fx"), fy=yaml_scalar(cal, "fy"), cx=yaml_scalar(cal, "cx"), cy=yaml_scalar(cal, "cy"),
        width=yaml_scalar(cal, "image_width"), height=yaml_scalar(cal, "image_height"),
        depth_scale=yaml_scalar(cal, "depth_scale"), R_b_c=U @ Vt @ turn_rotation,
        p_b_c=yaml_matrix(cal, "extrinsicTranslation"))


def ground_truth_rows(sequence_dir):
    """The rows (t, p, q(x, y, z, w)) of a sequence folder's groundtruth.tum."""
    return np.array([[float(x) for x in row.split()] for row in open(os.path.join(sequence_dir, "groundtruth.tum"))
                     if row.strip() and not row.startswith("#")])
