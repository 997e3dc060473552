#!/usr/bin/python3
"""Writes a small TensorFlow.js graph model that exercises the ops tfjs_to_onnx.py knows beyond
the ones NanoDet uses, so that each of them is checked against TF.js itself:

    /usr/bin/python3 make_test_graph.py OUT_DIR     # writes OUT_DIR/model.json, OUT_DIR/model.bin

The graph (NHWC input 1x16x16x3): _FusedConv2D (BiasAdd + Relu6, SAME, stride 2),
DepthwiseConv2dNative (SAME), LeakyRelu, AvgPool (SAME: TF averages over the valid pixels only),
MaxPool, ResizeNearestNeighbor, ResizeBilinear (half-pixel centres), Sub, Mul, ConcatV2, Pad +
Conv2D (VALID), AddV2, Sigmoid, Tanh, Reshape, Softmax; float weights stored as float16 as in
the human models. Weights come from a fixed seed.
"""

import base64
import json
import os
import sys

import numpy as np


def b64(text):
    return base64.b64encode(text.encode()).decode()


def ints(values):
    return {"list": {"i": [str(v) for v in values]}}


class Graph:
    def __init__(self):
        self.nodes = []
        self.weights = []  # (spec, bytes)

    def const(self, name, array):
        array = np.asarray(array)
        if array.dtype.kind == "f":
            spec = {
                "name": name,
                "shape": list(array.shape),
                "dtype": "float32",
                "quantization": {"dtype": "float16", "original_dtype": "float32"},
            }
            data = array.astype(np.float16).tobytes()
            tf_dtype = "DT_FLOAT"
        else:
            spec = {"name": name, "shape": list(array.shape), "dtype": "int32"}
            data = array.astype(np.int32).tobytes()
            tf_dtype = "DT_INT32"
        self.weights.append((spec, data))
        dims = [{"size": str(d)} for d in array.shape]
        self.nodes.append(
            {
                "name": name,
                "op": "Const",
                "attr": {"dtype": {"type": tf_dtype}, "value": {"tensor": {"dtype": tf_dtype, "tensorShape": {"dim": dims}}}},
            }
        )
        return name

    def op(self, op, name, inputs, **attr):
        attr.setdefault("T", {"type": "DT_FLOAT"})
        self.nodes.append({"name": name, "op": op, "input": list(inputs), "attr": attr})
        return name


def build(out_dir):
    rng = np.random.default_rng(7)
    g = Graph()
    shape = [1, 16, 16, 3]
    g.nodes.append(
        {
            "name": "x",
            "op": "Placeholder",
            "attr": {"dtype": {"type": "DT_FLOAT"}, "shape": {"shape": {"dim": [{"size": str(d)} for d in shape]}}},
        }
    )
    nhwc = {"s": b64("NHWC")}
    same, valid = {"s": b64("SAME")}, {"s": b64("VALID")}

    w1 = g.const("w1", rng.normal(0, 0.5, (3, 3, 3, 8)))
    b1 = g.const("b1", rng.normal(0, 0.5, (8,)))
    c1 = g.op(
        "_FusedConv2D",
        "c1",
        ["x", w1, b1],
        num_args={"i": "1"},
        fused_ops={"list": {"s": [b64("BiasAdd"), b64("Relu6")]}},
        strides=ints([1, 2, 2, 1]),
        padding=same,
        data_format=nhwc,
        dilations=ints([1, 1, 1, 1]),
        epsilon={"f": 0.0},
    )
    wd = g.const("wd", rng.normal(0, 0.5, (3, 3, 8, 1)))
    d1 = g.op(
        "DepthwiseConv2dNative", "d1", [c1, wd], strides=ints([1, 1, 1, 1]), padding=same, data_format=nhwc,
        dilations=ints([1, 1, 1, 1]),
    )
    lr = g.op("LeakyRelu", "lr", [d1], alpha={"f": 0.2})
    p1 = g.op("AvgPool", "p1", [lr], ksize=ints([1, 3, 3, 1]), strides=ints([1, 1, 1, 1]), padding=same, data_format=nhwc)
    m1 = g.op("MaxPool", "m1", [p1], ksize=ints([1, 2, 2, 1]), strides=ints([1, 2, 2, 1]), padding=valid, data_format=nhwc)
    size = g.const("size", np.array([8, 8], dtype=np.int32))
    u1 = g.op("ResizeNearestNeighbor", "u1", [m1, size], align_corners={"b": False}, half_pixel_centers={"b": False})
    u2 = g.op("ResizeBilinear", "u2", [m1, size], align_corners={"b": False}, half_pixel_centers={"b": True})
    s = g.op("Sub", "s", [u1, u2])
    k = g.const("k", rng.normal(1, 0.5, (8,)))
    mm = g.op("Mul", "mm", [s, k])
    axis = g.const("axis", np.array(3, dtype=np.int32))
    cat = g.op("ConcatV2", "cat", [mm, c1, axis], N={"i": "2"}, Tidx={"type": "DT_INT32"})
    pads = g.const("pads", np.array([[0, 0], [1, 1], [1, 1], [0, 0]], dtype=np.int32))
    padded = g.op("Pad", "padded", [cat, pads], Tpaddings={"type": "DT_INT32"})
    w2 = g.const("w2", rng.normal(0, 0.3, (3, 3, 16, 4)))
    c2 = g.op(
        "Conv2D", "c2", [padded, w2], strides=ints([1, 1, 1, 1]), padding=valid, data_format=nhwc,
        dilations=ints([1, 1, 1, 1]),
    )
    b2 = g.const("b2", rng.normal(0, 0.5, (4,)))
    a2 = g.op("AddV2", "a2", [c2, b2])
    g.op("Sigmoid", "out_sigmoid", [a2])
    g.op("Tanh", "out_tanh", [a2])
    target = g.const("target", np.array([1, 64, 4], dtype=np.int32))
    r = g.op("Reshape", "r", [a2, target], Tshape={"type": "DT_INT32"})
    g.op("Softmax", "out_softmax", [r])

    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "model.bin"), "wb") as f:
        for _, data in g.weights:
            f.write(data)

    def sig(name, dims):
        return {"name": name, "dtype": "DT_FLOAT", "tensorShape": {"dim": [{"size": str(d)} for d in dims]}}

    model = {
        "format": "graph-model",
        "generatedBy": "make_test_graph.py",
        "convertedBy": "make_test_graph.py",
        "signature": {
            "inputs": {"x:0": sig("x:0", shape)},
            "outputs": {
                "out_sigmoid:0": sig("out_sigmoid:0", [1, 8, 8, 4]),
                "out_tanh:0": sig("out_tanh:0", [1, 8, 8, 4]),
                "out_softmax:0": sig("out_softmax:0", [1, 64, 4]),
            },
        },
        "modelTopology": {"node": g.nodes, "library": {}, "versions": {"producer": 1}},
        "weightsManifest": [{"paths": ["model.bin"], "weights": [spec for spec, _ in g.weights]}],
    }
    with open(os.path.join(out_dir, "model.json"), "w") as f:
        json.dump(model, f, indent=1)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    build(sys.argv[1])
