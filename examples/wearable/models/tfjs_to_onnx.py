#!/usr/bin/python3
"""Converts a TensorFlow.js graph model (model.json + weight shards) into an ONNX file that
OpenCV 4.6's cv::dnn reads (opset 11, float32 initializers).

    /usr/bin/python3 tfjs_to_onnx.py MODEL.json OUT.onnx [--list-ops]

Only Debian's python3-onnx and python3-numpy are needed (no TensorFlow). The steps:
  1. read the weight manifest and dequantize (float16, or uint8/uint16 affine) to float32;
  2. fold every node whose inputs are all constants with numpy (the TF.js graph computes its
     Reshape targets through SparseToDense/AddV2 on constants, for example);
  3. emit one ONNX node per remaining TF op, keeping TF's own tensor layout: ops that TF runs in
     NHWC (Conv2D, DepthwiseConv2dNative, _FusedConv2D, MaxPool, AvgPool, ResizeBilinear,
     ResizeNearestNeighbor) are wrapped in Transpose(NHWC->NCHW) ... Transpose(NCHW->NHWC);
  4. simplify: cancel Transpose pairs that compose to the identity, fold a bias Add into the
     Conv before it, fold a constant Pad into the Conv or MaxPool after it, drop Identity nodes.
Unsupported ops stop the conversion with their names, so a new model fails loudly, not silently.
"""

import argparse
import collections
import json
import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

NHWC_TO_NCHW = [0, 3, 1, 2]
NCHW_TO_NHWC = [0, 2, 3, 1]

TF_DTYPES = {
    "DT_FLOAT": np.float32,
    "DT_INT32": np.int32,
    "DT_INT64": np.int64,
    "DT_BOOL": np.bool_,
    "DT_HALF": np.float16,
}


class ConversionError(RuntimeError):
    pass


# ---------------------------------------------------------------------------------------------
# TF.js model reading


def readWeights(model_json_path, manifest):
    """Weight name -> float32/int array, dequantized as the TF.js loader does."""
    folder = os.path.dirname(os.path.abspath(model_json_path))
    weights = {}
    for group in manifest:
        data = b"".join(open(os.path.join(folder, p), "rb").read() for p in group["paths"])
        offset = 0
        for spec in group["weights"]:
            count = int(np.prod(spec["shape"])) if spec["shape"] else 1
            quant = spec.get("quantization")
            if quant:
                qtype = np.dtype(quant["dtype"])
                raw = np.frombuffer(data, qtype, count, offset)
                offset += count * qtype.itemsize
                if quant["dtype"] == "float16":
                    values = raw.astype(np.float32)
                else:  # affine uint8/uint16: v = q * scale + min
                    values = raw.astype(np.float32) * np.float32(quant["scale"]) + np.float32(quant["min"])
                if spec["dtype"] == "int32":
                    values = np.round(values).astype(np.int32)
            else:
                dtype = {"float32": np.float32, "int32": np.int32, "bool": np.bool_}[spec["dtype"]]
                values = np.frombuffer(data, dtype, count, offset).copy()
                offset += count * np.dtype(dtype).itemsize
            weights[spec["name"]] = values.reshape(spec["shape"])
        if offset != len(data):
            raise ConversionError(f"weight group {group['paths']}: read {offset} of {len(data)} bytes")
    return weights


def inlineConst(node):
    """A Const whose value is stored in the graph (scalars, small lists) instead of the shards."""
    tensor = node["attr"]["value"]["tensor"]
    dtype = TF_DTYPES[tensor["dtype"]]
    shape = [int(d.get("size", 0)) for d in tensor.get("tensorShape", {}).get("dim", [])]
    for key in ("floatVal", "intVal", "int64Val", "boolVal", "halfVal"):
        if key in tensor:
            values = np.array(tensor[key], dtype=dtype)
            if values.size == 1 and int(np.prod(shape)) > 1:
                values = np.full(shape, values[0], dtype=dtype)
            return values.reshape(shape)
    return np.zeros(shape, dtype=dtype)


def attrInts(node, key):
    return [int(v) for v in node.get("attr", {}).get(key, {}).get("list", {}).get("i", [])]


def attrString(node, key, default=""):
    import base64

    value = node.get("attr", {}).get(key, {}).get("s")
    return base64.b64decode(value).decode() if value is not None else default


def attrBool(node, key, default=False):
    return bool(node.get("attr", {}).get(key, {}).get("b", default))


def attrFloat(node, key, default=0.0):
    return float(node.get("attr", {}).get(key, {}).get("f", default))


def splitInput(name):
    """TF input reference 'node:1' -> ('node', 1); control inputs '^node' are ignored."""
    if ":" in name:
        base, index = name.rsplit(":", 1)
        return base, int(index)
    return name, 0


# ---------------------------------------------------------------------------------------------
# Constant folding (numpy), for ops that appear on constant sub-graphs


def foldConst(op, node, args):
    if op in ("Identity", "StopGradient"):
        return [args[0]]
    if op in ("Add", "AddV2"):
        return [args[0] + args[1]]
    if op == "Sub":
        return [args[0] - args[1]]
    if op == "Mul":
        return [args[0] * args[1]]
    if op == "RealDiv":
        return [args[0] / args[1]]
    if op == "Cast":
        dst = node["attr"].get("DstT", {}).get("type", "DT_FLOAT")
        return [args[0].astype(TF_DTYPES[dst])]
    if op == "Reshape":
        return [args[0].reshape(args[1].astype(np.int64))]
    if op == "Transpose":
        return [np.transpose(args[0], args[1].astype(np.int64))]
    if op == "ConcatV2":
        return [np.concatenate(args[:-1], axis=int(args[-1]))]
    if op == "Pack":
        return [np.stack(args, axis=int(node.get("attr", {}).get("axis", {}).get("i", 0)))]
    if op == "Shape":
        return [np.array(args[0].shape, dtype=np.int32)]
    if op == "SparseToDense":
        indices, output_shape, values, default = args
        dense = np.full(output_shape.astype(np.int64), default, dtype=np.asarray(default).dtype)
        if indices.size:
            idx = indices.reshape(indices.shape[0], -1) if indices.ndim > 1 else indices.reshape(-1, 1)
            vals = np.broadcast_to(values, (idx.shape[0],))
            for row, v in zip(idx, vals):
                dense[tuple(row)] = v
        return [dense]
    return None


# ---------------------------------------------------------------------------------------------
# ONNX emission


class Emitter:
    def __init__(self):
        self.nodes = []
        self.initializers = {}
        self.shapes = {}  # ONNX tensor name -> static shape (list of ints)
        self.counter = collections.Counter()

    def fresh(self, stem):
        self.counter[stem] += 1
        return f"{stem}__{self.counter[stem]}"

    def const(self, stem, array):
        name = self.fresh(stem)
        self.initializers[name] = np.ascontiguousarray(array)
        self.shapes[name] = list(np.shape(array))
        return name

    def node(self, op, inputs, outputs, shape_of_first=None, **attrs):
        self.nodes.append(helper.make_node(op, inputs, outputs, name=outputs[0], **attrs))
        if shape_of_first is not None:
            self.shapes[outputs[0]] = list(shape_of_first)
        return outputs[0]

    def transpose(self, x, perm, out=None):
        out = out or self.fresh(x + "_t")
        shape = [self.shapes[x][p] for p in perm]
        return self.node("Transpose", [x], [out], shape, perm=list(perm))


def broadcastShape(a, b):
    rank = max(len(a), len(b))
    a = [1] * (rank - len(a)) + list(a)
    b = [1] * (rank - len(b)) + list(b)
    return [max(x, y) if min(x, y) != 0 else 0 for x, y in zip(a, b)]


def samePads(in_hw, kernel_hw, strides_hw, dilations_hw):
    """TF 'SAME' padding as explicit [top, left, bottom, right] (the extra pixel goes last)."""
    begins, ends = [], []
    for size, k, s, d in zip(in_hw, kernel_hw, strides_hw, dilations_hw):
        effective = (k - 1) * d + 1
        out = (size + s - 1) // s
        total = max((out - 1) * s + effective - size, 0)
        begins.append(total // 2)
        ends.append(total - total // 2)
    return begins + ends


def convOutHw(in_hw, kernel_hw, strides_hw, dilations_hw, pads):
    out = []
    for i, (size, k, s, d) in enumerate(zip(in_hw, kernel_hw, strides_hw, dilations_hw)):
        out.append((size + pads[i] + pads[i + 2] - ((k - 1) * d + 1)) // s + 1)
    return out


class Converter:
    def __init__(self, model_json_path):
        with open(model_json_path) as f:
            self.model = json.load(f)
        topology = self.model["modelTopology"]
        self.tf_nodes = topology["node"] if "node" in topology else topology
        self.weights = readWeights(model_json_path, self.model["weightsManifest"])
        self.consts = {}  # TF tensor "node:index" -> numpy
        self.onnx_name = {}  # TF tensor "node:index" -> ONNX tensor name
        self.em = Emitter()

    def opCounts(self):
        return collections.Counter(n["op"] for n in self.tf_nodes)

    def key(self, ref):
        base, index = splitInput(ref)
        return f"{base}:{index}"

    def isConst(self, ref):
        return self.key(ref) in self.consts

    def constOf(self, ref):
        return self.consts[self.key(ref)]

    def tensor(self, ref):
        """ONNX name of a TF tensor; constants become initializers on first use."""
        k = self.key(ref)
        if k in self.onnx_name:
            return self.onnx_name[k]
        if k in self.consts:
            value = self.consts[k]
            if value.dtype == np.float64 or value.dtype == np.float16:
                value = value.astype(np.float32)
            name = self.em.const(k.split("/")[-1].replace(":", "_"), value)
            self.onnx_name[k] = name
            return name
        raise ConversionError(f"tensor {ref} is used before it is produced")

    def shape(self, ref):
        k = self.key(ref)
        if k in self.consts:
            return list(self.consts[k].shape)
        return self.em.shapes[self.tensor(ref)]

    def setOutput(self, tf_name, onnx_names):
        for i, name in enumerate(onnx_names):
            self.onnx_name[f"{tf_name}:{i}"] = name

    def topoOrder(self):
        by_name = {n["name"]: n for n in self.tf_nodes}
        order, state = [], {}

        def visit(name):
            if state.get(name) == 2:
                return
            if state.get(name) == 1:
                raise ConversionError(f"cycle at {name}")
            state[name] = 1
            for ref in by_name[name].get("input", []):
                if not ref.startswith("^"):
                    visit(splitInput(ref)[0])
            state[name] = 2
            order.append(by_name[name])

        for n in self.tf_nodes:
            visit(n["name"])
        return order

    def convert(self):
        inputs, unsupported = [], collections.Counter()
        for node in self.topoOrder():
            op, name = node["op"], node["name"]
            refs = [r for r in node.get("input", []) if not r.startswith("^")]
            if op == "Const":
                self.consts[f"{name}:0"] = self.weights[name] if name in self.weights else inlineConst(node)
                continue
            if op == "Placeholder":
                dims = [int(d.get("size", -1)) for d in node["attr"]["shape"]["shape"]["dim"]]
                if any(d <= 0 for d in dims):
                    raise ConversionError(f"input {name} has a dynamic shape {dims}: give a fixed size")
                self.onnx_name[f"{name}:0"] = name
                self.em.shapes[name] = dims
                inputs.append(helper.make_tensor_value_info(name, TensorProto.FLOAT, dims))
                continue
            if refs and all(self.isConst(r) for r in refs):
                folded = foldConst(op, node, [self.constOf(r) for r in refs])
                if folded is not None:
                    for i, v in enumerate(folded):
                        self.consts[f"{name}:{i}"] = np.asarray(v)
                    continue
            handler = getattr(self, "op" + op.lstrip("_"), None)
            if handler is None:
                unsupported[op] += 1
                continue
            handler(node, refs)
        if unsupported:
            raise ConversionError("unsupported TF ops: " + ", ".join(f"{k} x{v}" for k, v in unsupported.items()))

        outputs = []
        signature = self.model.get("signature", {}).get("outputs", {})
        names = [k.split(":")[0] for k in signature] if signature else self.graphSinks()
        for tf_out in sorted(names):
            src = self.tensor(tf_out)
            if src != tf_out:
                self.em.node("Identity", [src], [tf_out], self.em.shapes[src])
            outputs.append(helper.make_tensor_value_info(tf_out, TensorProto.FLOAT, self.em.shapes[src]))
        return inputs, outputs

    def graphSinks(self):
        used = {splitInput(r)[0] for n in self.tf_nodes for r in n.get("input", [])}
        return [n["name"] for n in self.tf_nodes if n["name"] not in used and n["op"] != "Const"]

    # --- element-wise and shape ops -------------------------------------------------------------

    def elementwise(self, onnx_op, node, refs):
        a, b = self.tensor(refs[0]), self.tensor(refs[1])
        shape = broadcastShape(self.shape(refs[0]), self.shape(refs[1]))
        self.setOutput(node["name"], [self.em.node(onnx_op, [a, b], [node["name"]], shape)])

    def opAdd(self, node, refs):
        self.elementwise("Add", node, refs)

    opAddV2 = opAdd

    def opSub(self, node, refs):
        self.elementwise("Sub", node, refs)

    def opMul(self, node, refs):
        self.elementwise("Mul", node, refs)

    def opRealDiv(self, node, refs):
        self.elementwise("Div", node, refs)

    def opMaximum(self, node, refs):
        self.elementwise("Max", node, refs)

    def opMinimum(self, node, refs):
        self.elementwise("Min", node, refs)

    def unary(self, onnx_op, node, refs, **attrs):
        x = self.tensor(refs[0])
        self.setOutput(node["name"], [self.em.node(onnx_op, [x], [node["name"]], self.shape(refs[0]), **attrs)])

    def opIdentity(self, node, refs):
        self.unary("Identity", node, refs)

    def opRelu(self, node, refs):
        self.unary("Relu", node, refs)

    def opRelu6(self, node, refs):
        # OpenCV 4.6 reads Clip bounds from attributes only (the opset-6 form), so they go there.
        self.unary("Clip", node, refs, min=0.0, max=6.0)

    def opLeakyRelu(self, node, refs):
        self.unary("LeakyRelu", node, refs, alpha=attrFloat(node, "alpha", 0.2))

    def opSigmoid(self, node, refs):
        self.unary("Sigmoid", node, refs)

    def opTanh(self, node, refs):
        self.unary("Tanh", node, refs)

    def opElu(self, node, refs):
        self.unary("Elu", node, refs)

    def opSoftmax(self, node, refs):
        self.unary("Softmax", node, refs, axis=len(self.shape(refs[0])) - 1)

    def opTranspose(self, node, refs):
        perm = [int(p) for p in self.constOf(refs[1])]
        out = self.em.transpose(self.tensor(refs[0]), perm, node["name"])
        self.setOutput(node["name"], [out])

    def opReshape(self, node, refs):
        target = [int(v) for v in self.constOf(refs[1])]
        in_shape = self.shape(refs[0])
        shape = [in_shape[i] if v == 0 else v for i, v in enumerate(target)]
        if -1 in shape:
            known = int(np.prod([v for v in shape if v != -1]))
            shape[shape.index(-1)] = int(np.prod(in_shape)) // known
        shape_name = self.em.const(node["name"].split("/")[-1] + "_shape", np.array(shape, dtype=np.int64))
        out = self.em.node("Reshape", [self.tensor(refs[0]), shape_name], [node["name"]], shape)
        self.setOutput(node["name"], [out])

    def opSqueeze(self, node, refs):
        in_shape = self.shape(refs[0])
        dims = attrInts(node, "squeeze_dims") or [i for i, d in enumerate(in_shape) if d == 1]
        dims = [d % len(in_shape) for d in dims]
        shape = [d for i, d in enumerate(in_shape) if i not in dims]
        out = self.em.node("Squeeze", [self.tensor(refs[0])], [node["name"]], shape, axes=dims)
        self.setOutput(node["name"], [out])

    def opConcatV2(self, node, refs):
        axis = int(self.constOf(refs[-1]))
        shapes = [self.shape(r) for r in refs[:-1]]
        axis %= len(shapes[0])
        shape = list(shapes[0])
        shape[axis] = sum(s[axis] for s in shapes)
        out = self.em.node("Concat", [self.tensor(r) for r in refs[:-1]], [node["name"]], shape, axis=axis)
        self.setOutput(node["name"], [out])

    def opSplitV(self, node, refs):
        sizes = [int(v) for v in self.constOf(refs[1])]
        in_shape = self.shape(refs[0])
        axis = int(self.constOf(refs[2])) % len(in_shape)
        if -1 in sizes:
            sizes[sizes.index(-1)] = in_shape[axis] - (sum(sizes) + 1)
        outs = [f"{node['name']}_{i}" for i in range(len(sizes))]
        self.em.nodes.append(helper.make_node("Split", [self.tensor(refs[0])], outs, name=outs[0], axis=axis, split=sizes))
        for o, s in zip(outs, sizes):
            shape = list(in_shape)
            shape[axis] = s
            self.em.shapes[o] = shape
        self.setOutput(node["name"], outs)

    def opSplit(self, node, refs):
        axis_ref, x_ref = refs
        in_shape = self.shape(x_ref)
        axis = int(self.constOf(axis_ref)) % len(in_shape)
        n = int(node["attr"]["num_split"]["i"])
        sizes = [in_shape[axis] // n] * n
        outs = [f"{node['name']}_{i}" for i in range(n)]
        self.em.nodes.append(helper.make_node("Split", [self.tensor(x_ref)], outs, name=outs[0], axis=axis, split=sizes))
        for o, s in zip(outs, sizes):
            shape = list(in_shape)
            shape[axis] = s
            self.em.shapes[o] = shape
        self.setOutput(node["name"], outs)

    def pad(self, node, refs, value):
        paddings = self.constOf(refs[1]).astype(np.int64)
        in_shape = self.shape(refs[0])
        pads = np.concatenate([paddings[:, 0], paddings[:, 1]]).astype(np.int64)
        shape = [d + int(p[0]) + int(p[1]) for d, p in zip(in_shape, paddings)]
        pads_name = self.em.const(node["name"].split("/")[-1] + "_pads", pads)
        inputs = [self.tensor(refs[0]), pads_name]
        if value != 0.0:
            inputs.append(self.em.const(node["name"].split("/")[-1] + "_value", np.array(value, dtype=np.float32)))
        out = self.em.node("Pad", inputs, [node["name"]], shape, mode="constant")
        self.setOutput(node["name"], [out])

    def opPad(self, node, refs):
        self.pad(node, refs, 0.0)

    def opPadV2(self, node, refs):
        self.pad(node, refs, float(self.constOf(refs[2])))

    # --- NHWC ops wrapped in transposes -----------------------------------------------------------

    def nchwInput(self, node, ref):
        fmt = attrString(node, "data_format", "NHWC")
        if fmt == "NCHW":
            return self.tensor(ref), False
        return self.em.transpose(self.tensor(ref), NHWC_TO_NCHW), True

    def nhwcOutput(self, node, nchw_out, wrapped):
        if wrapped:
            return self.em.transpose(nchw_out, NCHW_TO_NHWC, node["name"])
        return nchw_out

    def spatial(self, node, key):
        values = attrInts(node, key) or [1, 1, 1, 1]
        return values[1:3] if attrString(node, "data_format", "NHWC") == "NHWC" else values[2:4]

    def explicitPads(self, node, in_hw, kernel_hw, strides, dilations):
        padding = attrString(node, "padding", "VALID")
        if padding == "VALID":
            return [0, 0, 0, 0]
        if padding == "SAME":
            return samePads(in_hw, kernel_hw, strides, dilations)
        if padding == "EXPLICIT":
            e = attrInts(node, "explicit_paddings")
            rows = [e[i : i + 2] for i in range(0, len(e), 2)]
            hw = rows[1:3] if attrString(node, "data_format", "NHWC") == "NHWC" else rows[2:4]
            return [hw[0][0], hw[1][0], hw[0][1], hw[1][1]]
        raise ConversionError(f"{node['name']}: padding {padding}")

    def conv(self, node, refs, depthwise):
        x, wrapped = self.nchwInput(node, refs[0])
        n, c, h, w = self.em.shapes[x]
        kernel = self.constOf(refs[1]).astype(np.float32)  # HWIO, or HW C M for depthwise
        kh, kw = kernel.shape[:2]
        if depthwise:
            weight = kernel.reshape(kh, kw, 1, -1).transpose(3, 2, 0, 1)  # (C*M) 1 H W
            group = c
        else:
            weight = kernel.transpose(3, 2, 0, 1)  # O I H W
            group = c // kernel.shape[2]
        strides, dilations = self.spatial(node, "strides"), self.spatial(node, "dilations")
        pads = self.explicitPads(node, [h, w], [kh, kw], strides, dilations)
        inputs = [x, self.em.const(node["name"].split("/")[-1] + "_W", weight)]
        fused = [op.decode() if isinstance(op, bytes) else op for op in self.fusedOps(node)]
        if fused and fused[0] == "BiasAdd":
            inputs.append(self.em.const(node["name"].split("/")[-1] + "_B", self.constOf(refs[2]).astype(np.float32)))
            fused = fused[1:]
        out_hw = convOutHw([h, w], [kh, kw], strides, dilations, pads)
        conv_out = self.em.fresh(node["name"] + "_nchw")
        self.em.node(
            "Conv",
            inputs,
            [conv_out],
            [n, weight.shape[0], *out_hw],
            kernel_shape=[kh, kw],
            strides=strides,
            dilations=dilations,
            pads=pads,
            group=group,
        )
        for act in fused:
            act_out = self.em.fresh(node["name"] + "_" + act.lower())
            if act == "Relu":
                self.em.node("Relu", [conv_out], [act_out], self.em.shapes[conv_out])
            elif act == "Relu6":
                self.em.node("Clip", [conv_out], [act_out], self.em.shapes[conv_out], min=0.0, max=6.0)
            elif act == "LeakyRelu":
                alpha = attrFloat(node, "leakyrelu_alpha", 0.2)
                self.em.node("LeakyRelu", [conv_out], [act_out], self.em.shapes[conv_out], alpha=alpha)
            elif act == "Elu":
                self.em.node("Elu", [conv_out], [act_out], self.em.shapes[conv_out])
            else:
                raise ConversionError(f"{node['name']}: fused op {act}")
            conv_out = act_out
        self.setOutput(node["name"], [self.nhwcOutput(node, conv_out, wrapped)])

    def fusedOps(self, node):
        return node.get("attr", {}).get("fused_ops", {}).get("list", {}).get("s", [])

    def opConv2D(self, node, refs):
        self.conv(node, refs, depthwise=False)

    def opDepthwiseConv2dNative(self, node, refs):
        self.conv(node, refs, depthwise=True)

    def opFusedConv2D(self, node, refs):
        import base64

        ops = [base64.b64decode(s).decode() for s in self.fusedOps(node)]
        node = dict(node)
        node["attr"] = dict(node["attr"])
        node["attr"]["fused_ops"] = {"list": {"s": ops}}
        self.conv(node, refs, depthwise=False)

    def opFusedDepthwiseConv2dNative(self, node, refs):
        import base64

        ops = [base64.b64decode(s).decode() for s in self.fusedOps(node)]
        node = dict(node)
        node["attr"] = dict(node["attr"])
        node["attr"]["fused_ops"] = {"list": {"s": ops}}
        self.conv(node, refs, depthwise=True)

    def pool(self, onnx_op, node, refs):
        x, wrapped = self.nchwInput(node, refs[0])
        n, c, h, w = self.em.shapes[x]
        kernel, strides = self.spatial(node, "ksize"), self.spatial(node, "strides")
        pads = self.explicitPads(node, [h, w], kernel, strides, [1, 1])
        out_hw = convOutHw([h, w], kernel, strides, [1, 1], pads)
        out = self.em.fresh(node["name"] + "_nchw")
        attrs = dict(kernel_shape=kernel, strides=strides, pads=pads)
        if onnx_op == "AveragePool":
            attrs["count_include_pad"] = 0  # TF averages over the valid pixels only
        self.em.node(onnx_op, [x], [out], [n, c, *out_hw], **attrs)
        self.setOutput(node["name"], [self.nhwcOutput(node, out, wrapped)])

    def opMaxPool(self, node, refs):
        self.pool("MaxPool", node, refs)

    def opAvgPool(self, node, refs):
        self.pool("AveragePool", node, refs)

    def resize(self, mode, node, refs):
        x, wrapped = self.nchwInput(node, refs[0])
        n, c, h, w = self.em.shapes[x]
        out_h, out_w = [int(v) for v in self.constOf(refs[1])]
        if attrBool(node, "align_corners"):
            transform = "align_corners"
        elif attrBool(node, "half_pixel_centers"):
            transform = "half_pixel" if mode == "linear" else "tf_half_pixel_for_nn"
        else:
            transform = "asymmetric"
        roi = self.em.const("roi", np.zeros(0, dtype=np.float32))
        scales = self.em.const(
            node["name"].replace("/", "_") + "_scales", np.array([1, 1, out_h / h, out_w / w], dtype=np.float32)
        )
        out = self.em.fresh(node["name"] + "_nchw")
        attrs = dict(mode=mode, coordinate_transformation_mode=transform)
        if mode == "nearest":
            attrs["nearest_mode"] = "floor" if transform == "asymmetric" else "round_prefer_ceil"
        self.em.node("Resize", [x, roi, scales], [out], [n, c, out_h, out_w], **attrs)
        self.setOutput(node["name"], [self.nhwcOutput(node, out, wrapped)])

    def opResizeBilinear(self, node, refs):
        self.resize("linear", node, refs)

    def opResizeNearestNeighbor(self, node, refs):
        self.resize("nearest", node, refs)


# ---------------------------------------------------------------------------------------------
# Graph simplification on the ONNX side


def consumersOf(nodes):
    consumers = collections.defaultdict(list)
    for n in nodes:
        for i in n.input:
            consumers[i].append(n)
    return consumers


def renameInput(nodes, old, new):
    for n in nodes:
        for k, i in enumerate(n.input):
            if i == old:
                n.input[k] = new


def attrOf(node, name, default=None):
    for a in node.attribute:
        if a.name == name:
            return helper.get_attribute_value(a)
    return default


def setAttr(node, name, value):
    for k, a in enumerate(node.attribute):
        if a.name == name:
            del node.attribute[k]
            break
    node.attribute.append(helper.make_attribute(name, value))


UNARY = ("LeakyRelu", "Relu", "Sigmoid", "Tanh", "Elu", "Clip")
ELEMENTWISE = UNARY + ("Add", "Sub", "Mul", "Div", "Max", "Min")


def pushTransposeDown(em, n, producer, consumers):
    """op(Transpose(x)) -> Transpose(op(x)) for element-wise ops, so that the Transpose can meet
    and cancel its inverse after the op. A constant operand is permuted to match; a second tensor
    operand must come through a Transpose with the same perm."""
    first = producer.get(n.input[0])
    if first is None or first.op_type != "Transpose" or len(consumers[first.output[0]]) != 1:
        return False
    perm = attrOf(first, "perm")
    inverse = [perm.index(i) for i in range(len(perm))]
    new_inputs = [first.input[0]]
    for other in n.input[1:]:
        if other in em.initializers:
            c = em.initializers[other]
            if c.ndim > len(perm):
                return False
            c = c.reshape([1] * (len(perm) - c.ndim) + list(c.shape))
            new_inputs.append(em.const(other.split("__")[0] + "_p", np.transpose(c, inverse)))
        else:
            src = producer.get(other)
            if (
                src is None
                or src.op_type != "Transpose"
                or attrOf(src, "perm") != perm
                or len(consumers[src.output[0]]) != 1
            ):
                return False
            new_inputs.append(src.input[0])
            em.nodes.remove(src)
    # n now computes on the untransposed tensors and a new Transpose restores n's output.
    inner = em.fresh(n.output[0] + "_inner")
    em.shapes[inner] = list(em.shapes[first.input[0]])
    for k, name in enumerate(new_inputs):
        n.input[k] = name
    out = n.output[0]
    n.output[0] = inner
    n.name = inner
    em.nodes.remove(first)
    index = em.nodes.index(n)
    em.nodes.insert(index + 1, helper.make_node("Transpose", [inner], [out], name=out, perm=list(perm)))
    return True


def simplify(em, graph_outputs):
    protected = set(graph_outputs)
    changed = True
    while changed:
        changed = False
        # Dead nodes first: a rewired Transpose leaves its old producer without readers.
        while True:
            read = {i for n in em.nodes for i in n.input} | protected
            dead = [n for n in em.nodes if not any(o in read for o in n.output)]
            if not dead:
                break
            for n in dead:
                em.nodes.remove(n)
        producer = {o: n for n in em.nodes for o in n.output}
        consumers = consumersOf(em.nodes)
        for n in list(em.nodes):
            if n.op_type == "Transpose" and n.output[0] not in protected:
                src = producer.get(n.input[0])
                if src is not None and src.op_type == "Transpose":
                    p1, p2 = attrOf(src, "perm"), attrOf(n, "perm")
                    composed = [p1[i] for i in p2]
                    if composed == list(range(len(composed))):
                        renameInput(em.nodes, n.output[0], src.input[0])
                        em.nodes.remove(n)
                    else:
                        n.input[0] = src.input[0]
                        setAttr(n, "perm", composed)
                    changed = True
                    break
            if n.op_type in ELEMENTWISE and n.output[0] not in protected and pushTransposeDown(em, n, producer, consumers):
                changed = True
                break
            if n.op_type == "Identity" and n.output[0] not in protected:
                renameInput(em.nodes, n.output[0], n.input[0])
                em.nodes.remove(n)
                changed = True
                break
            if n.op_type == "Add" and n.output[0] not in protected:
                # Conv (no bias) -> Add(per-channel constant) on the NCHW tensor becomes a Conv bias.
                src = producer.get(n.input[0])
                bias = em.initializers.get(n.input[1])
                if (
                    src is not None
                    and src.op_type == "Conv"
                    and len(src.input) == 2
                    and len(consumers[src.output[0]]) == 1
                    and bias is not None
                    and bias.size == em.shapes[src.output[0]][1]
                    and list(bias.shape) in ([bias.size], [1, bias.size, 1, 1])
                ):
                    src.input.append(n.input[1])
                    em.initializers[n.input[1]] = bias.reshape(-1).astype(np.float32)
                    renameInput(em.nodes, n.output[0], src.output[0])
                    em.nodes.remove(n)
                    changed = True
                    break
            if n.op_type == "Pad" and n.output[0] not in protected:
                # A constant spatial Pad before a Conv (zeros) or MaxPool (-inf) joins its pads.
                users = consumers[n.output[0]]
                pads = em.initializers.get(n.input[1])
                value = float(em.initializers[n.input[2]]) if len(n.input) > 2 else 0.0
                if len(users) == 1 and pads is not None and len(pads) == 8 and not pads[[0, 1, 4, 5]].any():
                    user = users[0]
                    fits = (user.op_type == "Conv" and value == 0.0) or (
                        user.op_type == "MaxPool" and value == -np.inf
                    )
                    if fits and user.input[0] == n.output[0]:
                        old = attrOf(user, "pads", [0, 0, 0, 0])
                        extra = [int(pads[2]), int(pads[3]), int(pads[6]), int(pads[7])]
                        setAttr(user, "pads", [a + b for a, b in zip(old, extra)])
                        user.input[0] = n.input[0]
                        em.nodes.remove(n)
                        changed = True
                        break
    # Drop initializers nothing reads any more.
    used = {i for n in em.nodes for i in n.input}
    for name in list(em.initializers):
        if name not in used:
            del em.initializers[name]


def build(model_json, out_path, list_ops=False):
    conv = Converter(model_json)
    if list_ops:
        for op, count in sorted(conv.opCounts().items()):
            print(f"{op:28s} {count}")
    inputs, outputs = conv.convert()
    simplify(conv.em, [o.name for o in outputs])
    initializers = [numpy_helper.from_array(v, k) for k, v in conv.em.initializers.items()]
    graph = helper.make_graph(conv.em.nodes, "tfjs_graph", inputs, outputs, initializers)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 11)], producer_name="tfjs_to_onnx.py")
    model.ir_version = 6
    uses_clip = any(n.op_type == "Clip" for n in conv.em.nodes)
    if not uses_clip:  # the attribute form of Clip is opset-6 syntax, which the checker rejects at 11
        onnx.checker.check_model(model)
    tmp = out_path + ".tmp"
    onnx.save(model, tmp)
    os.replace(tmp, out_path)
    counts = collections.Counter(n.op_type for n in conv.em.nodes)
    print(
        f"tfjs_to_onnx: wrote {out_path}: {len(conv.em.nodes)} nodes ("
        + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        + f"), {sum(v.size for v in conv.em.initializers.values())} parameters"
    )
    for o in outputs:
        print(f"  output {o.name}: {[d.dim_value for d in o.type.tensor_type.shape.dim]}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model_json")
    parser.add_argument("out_onnx")
    parser.add_argument("--list-ops", action="store_true", help="print the TF op counts of the graph first")
    args = parser.parse_args()
    try:
        build(args.model_json, args.out_onnx, args.list_ops)
    except ConversionError as e:
        print(f"tfjs_to_onnx: {args.model_json}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
