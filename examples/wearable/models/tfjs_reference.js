// Runs the original TF.js graph model on a fixed input with TensorFlow.js's pure-JavaScript CPU
// backend and writes the input and every output to one binary file, so that the ONNX conversion
// can be checked against it (fetch_nanodet.sh with OpenCV's Python binding, the C++ test with
// cv::dnn):
//   node tfjs_reference.js MODEL.json OUT.bin
// Needs @tensorflow/tfjs-core, -backend-cpu and -converter (4.x) in NODE_PATH or node_modules.
//
// OUT.bin, little-endian: "WRREF1\0\0", uint32 tensor count, then per tensor uint32 name length,
// the name, uint32 rank, uint32 dims[rank], float32 data. The first tensor is the input.
'use strict';

const fs = require('fs');
const path = require('path');
const tf = require('@tensorflow/tfjs-core');
require('@tensorflow/tfjs-backend-cpu');
const converter = require('@tensorflow/tfjs-converter');

// The input: smooth colour gradients with deterministic noise (a 32-bit LCG), in [0, 1] like the
// detector's RGB/255 tensors. Shape from the model's own signature.
function fixedInput(dims) {
  const [n, c, h, w] = dims;
  const data = new Float32Array(n * c * h * w);
  let state = 12345 >>> 0;
  let i = 0;
  for (let b = 0; b < n; ++b) {
    for (let ch = 0; ch < c; ++ch) {
      for (let y = 0; y < h; ++y) {
        for (let x = 0; x < w; ++x) {
          state = (Math.imul(state, 1664525) + 1013904223) >>> 0;
          const noise = state / 4294967296 - 0.5;
          const v = 0.5 + 0.35 * Math.sin((x + 7 * ch) / 23) * Math.cos((y - 5 * ch) / 31) + 0.2 * noise;
          data[i++] = Math.min(1, Math.max(0, v));
        }
      }
    }
  }
  return tf.tensor(data, dims, 'float32');
}

function tensorRecord(name, dims, values) {
  const nameBytes = Buffer.from(name, 'utf8');
  const header = Buffer.alloc(4 + nameBytes.length + 4 + 4 * dims.length);
  let o = header.writeUInt32LE(nameBytes.length, 0);
  o += nameBytes.copy(header, o);
  o = header.writeUInt32LE(dims.length, o);
  for (const d of dims) o = header.writeUInt32LE(d, o);
  const data = Buffer.from(new Float32Array(values).buffer);
  return Buffer.concat([header, data]);
}

async function main() {
  const [modelJson, outPath] = process.argv.slice(2);
  if (!modelJson || !outPath) {
    console.error('usage: node tfjs_reference.js MODEL.json OUT.bin');
    process.exit(2);
  }
  await tf.setBackend('cpu');
  const model = JSON.parse(fs.readFileSync(modelJson, 'utf8'));
  const folder = path.dirname(modelJson);
  const weightSpecs = [];
  const shards = [];
  for (const group of model.weightsManifest) {
    weightSpecs.push(...group.weights);
    for (const p of group.paths) shards.push(fs.readFileSync(path.join(folder, p)));
  }
  const all = Buffer.concat(shards);
  const weightData = all.buffer.slice(all.byteOffset, all.byteOffset + all.byteLength);
  const graph = await converter.loadGraphModel(
      tf.io.fromMemory({modelTopology: model.modelTopology, weightSpecs, weightData, format: model.format}));

  const inputName = Object.keys(model.signature.inputs)[0];
  const dims = model.signature.inputs[inputName].tensorShape.dim.map((d) => parseInt(d.size, 10));
  const input = fixedInput(dims);
  const outputNames = Object.keys(model.signature.outputs).sort();
  const outputs = graph.execute({[inputName]: input}, outputNames);

  const records = [tensorRecord(inputName.split(':')[0], dims, input.dataSync())];
  for (let k = 0; k < outputNames.length; ++k) {
    records.push(tensorRecord(outputNames[k].split(':')[0], outputs[k].shape, outputs[k].dataSync()));
  }
  const head = Buffer.alloc(12);
  head.write('WRREF1\0\0', 0, 'latin1');
  head.writeUInt32LE(records.length, 8);
  fs.writeFileSync(outPath, Buffer.concat([head, ...records]));
  console.log(`tfjs_reference: ${outPath}: input ${dims.join('x')}, outputs ` +
              outputNames.map((n, k) => `${n} [${outputs[k].shape.join(',')}]`).join(' '));
}

main().catch((e) => {
  console.error(`tfjs_reference: ${e.stack || e}`);
  process.exit(1);
});
