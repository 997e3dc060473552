#!/usr/bin/python3
"""Runs an ONNX file through OpenCV's cv2.dnn on the input stored in a reference file written by
tfjs_reference.js and compares every output with the stored TF.js outputs:

    /usr/bin/python3 check_onnx_reference.py MODEL.onnx REFERENCE.bin [--tolerance 1e-3]

Prints the largest absolute error per output and exits 1 when one exceeds the tolerance. Uses
Debian's python3-opencv and python3-numpy.
"""

import argparse
import os
import struct
import sys

import numpy as np


def readReference(path):
    """[(name, array)] in file order; the first entry is the network input."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"WRREF1\0\0":
        raise ValueError(f"{path}: not a reference file (bad magic)")
    (count,) = struct.unpack_from("<I", data, 8)
    offset, tensors = 12, []
    for _ in range(count):
        (name_len,) = struct.unpack_from("<I", data, offset)
        offset += 4
        name = data[offset : offset + name_len].decode()
        offset += name_len
        (rank,) = struct.unpack_from("<I", data, offset)
        offset += 4
        dims = struct.unpack_from(f"<{rank}I", data, offset)
        offset += 4 * rank
        n = int(np.prod(dims))
        tensors.append((name, np.frombuffer(data, "<f4", n, offset).reshape(dims)))
        offset += 4 * n
    if offset != len(data):
        raise ValueError(f"{path}: {len(data) - offset} trailing bytes")
    return tensors


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("onnx")
    parser.add_argument("reference")
    parser.add_argument("--tolerance", type=float, default=1e-3)
    args = parser.parse_args()

    import cv2

    tensors = readReference(args.reference)
    (input_name, blob), outputs = tensors[0], tensors[1:]
    net = cv2.dnn.readNetFromONNX(args.onnx)
    net.setPreferableBackend(cv2.dnn.DNN_BACKEND_OPENCV)
    net.setPreferableTarget(cv2.dnn.DNN_TARGET_CPU)
    net.setInput(np.ascontiguousarray(blob), input_name)
    results = net.forward([name for name, _ in outputs])
    worst = 0.0
    for (name, expected), got in zip(outputs, results):
        got = np.asarray(got).reshape(expected.shape)
        err = float(np.max(np.abs(got - expected)))
        worst = max(worst, err)
        print(f"  {name} {list(expected.shape)}: max |onnx - tfjs| = {err:.3g} (values in [{expected.min():.3g}, {expected.max():.3g}])")
    verdict = "ok" if worst <= args.tolerance else "FAILED"
    print(f"check_onnx_reference: {os.path.basename(args.onnx)} vs {os.path.basename(args.reference)}: max abs error {worst:.3g} (tolerance {args.tolerance:g}) {verdict}")
    return 0 if worst <= args.tolerance else 1


if __name__ == "__main__":
    sys.exit(main())
