"""Fields of the project's calibration.yaml (OpenCV matrices and scalars), read without a YAML
library, for the benchmark scripts."""
import re
import sys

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
