#!/usr/bin/env node
// SPDX-License-Identifier: Apache-2.0
// ONNX Runtime peer: times the graphs that onnx_export.py wrote, with the measurements defined in README.md
// beside this file (median of --runs after 2 warm-ups, wall clock, ms), after checking their outputs against
// the PyTorch fp32 outputs saved with them.
//
//   node bench/peers/ort_peer.js --dir DIR [--threads N] [--refs 64,128,256] [--runs R] --json OUT
'use strict';

const fs = require('fs');
const path = require('path');
const ort = require('onnxruntime-node');

const WARMUPS = 2;
const WARMUP_SECONDS = 0.3;
const SEED = 20261215;

function usage(message) {
  console.error(`ort_peer.js: ${message}\n` +
    'usage: node ort_peer.js --dir DIR [--threads N] [--refs 64,128,256] [--runs R] --json OUT');
  process.exit(2);
}

function positiveInt(name, text) {
  const value = Number(text);
  if (!Number.isInteger(value) || value < 1) usage(`${name} needs a positive integer, got ${text}`);
  return value;
}

function parseArgs(argv) {
  const args = { threads: 1, refs: [64, 128, 256], runs: 10 };
  for (let i = 0; i < argv.length; i += 2) {
    const [flag, value] = [argv[i], argv[i + 1]];
    if (value === undefined) usage(`${flag} needs a value`);
    if (flag === '--dir') args.dir = value;
    else if (flag === '--json') args.json = value;
    else if (flag === '--threads') args.threads = positiveInt(flag, value);
    else if (flag === '--runs') args.runs = positiveInt(flag, value);
    else if (flag === '--refs') args.refs = value.split(',').filter((s) => s.trim()).map((s) => positiveInt(flag, s));
    else usage(`unknown option ${flag}`);
  }
  if (!args.dir || !args.json) usage('--dir and --json are required');
  if (args.refs.length === 0) usage('--refs needs at least one value');
  return args;
}

// A small seeded generator (mulberry32), so every run times the same inputs.
function uniformGenerator(seed) {
  let state = seed >>> 0;
  return () => {
    state = (state + 0x6d2b79f5) >>> 0;
    let t = Math.imul(state ^ (state >>> 15), 1 | state);
    t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

function randomData(count, next) {
  const data = new Float32Array(count);
  for (let i = 0; i < count; i++) data[i] = 2 * next() - 1;
  return data;
}

// meta.json shapes name their dynamic axes ("batch", "refs"); `sizes` gives them values.
function concreteShape(spec, sizes) {
  return spec.map((d) => (typeof d === 'string' ? sizes[d] : d));
}

function elementCount(shape) {
  return shape.reduce((a, b) => a * b, 1);
}

function readFloat32(file) {
  const bytes = fs.readFileSync(file);
  // Copied into a buffer of its own: readFileSync may return a view at an offset that is not 4-aligned.
  return new Float32Array(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.length));
}

function loadTensors(dir, entries) {
  const tensors = {};
  for (const [name, { file, shape }] of Object.entries(entries)) {
    tensors[name] = new ort.Tensor('float32', readFloat32(path.join(dir, file)), shape);
  }
  return tensors;
}

function maxAbsDiff(a, b) {
  if (a.length !== b.length) throw new Error(`length ${a.length} != ${b.length}`);
  let max = 0;
  for (let i = 0; i < a.length; i++) max = Math.max(max, Math.abs(a[i] - b[i]));
  return max;
}

// Runs one graph on the saved inputs; the largest difference from PyTorch fp32 over its outputs.
async function checkAgainstTorch(session, dir, check) {
  const outputs = await session.run(loadTensors(dir, check.inputs));
  const expected = loadTensors(dir, check.outputs);
  let diff = 0;
  for (const name of Object.keys(expected)) diff = Math.max(diff, maxAbsDiff(outputs[name].data, expected[name].data));
  return diff;
}

async function medianMs(fn, runs) {
  // At least WARMUPS calls and WARMUP_SECONDS (peer_common.py says why).
  const warmStart = process.hrtime.bigint();
  for (let i = 0; i < WARMUPS || Number(process.hrtime.bigint() - warmStart) / 1e9 < WARMUP_SECONDS; i++) await fn();
  const times = [];
  for (let i = 0; i < runs; i++) {
    const start = process.hrtime.bigint();
    await fn();
    times.push(Number(process.hrtime.bigint() - start) / 1e6);
  }
  times.sort((a, b) => a - b);
  const mid = Math.floor(times.length / 2);
  return times.length % 2 ? times[mid] : (times[mid - 1] + times[mid]) / 2;
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  const meta = JSON.parse(fs.readFileSync(path.join(args.dir, 'meta.json'), 'utf8'));
  const options = {
    intraOpNumThreads: args.threads, interOpNumThreads: 1, graphOptimizationLevel: 'all', executionMode: 'sequential',
  };
  // One session at a time: both graphs hold the ViT weights, and two copies would inflate peak RSS.
  async function withSession(name, use) {
    const session = await ort.InferenceSession.create(path.join(args.dir, meta[name].file), options);
    const check = meta.check[name];
    const diff = await checkAgainstTorch(session, args.dir, check);
    if (!(diff <= check.tolerance)) {
      throw new Error(`${name}: ONNX Runtime differs from PyTorch fp32 by ${diff} (> ${check.tolerance})`);
    }
    const result = await use(session);
    await session.release();
    return { diff, ...result };
  }

  const next = uniformGenerator(SEED);
  const randomTensor = (shape) => new ort.Tensor('float32', randomData(elementCount(shape), next), shape);

  const encoder = await withSession('encoder', async (session) => {
    const pixelsSpec = meta.encoder.inputs.pixels;
    const oneFrame = { pixels: randomTensor(concreteShape(pixelsSpec, { batch: 1 })) };
    const eightFrames = { pixels: randomTensor(concreteShape(pixelsSpec, { batch: 8 })) };
    return {
      encoderMs: await medianMs(() => session.run(oneFrame), args.runs),
      batch8Ms: (await medianMs(() => session.run(eightFrames), args.runs)) / 8,
    };
  });

  const step = await withSession('step', async (session) => {
    const spec = meta.step.inputs;
    const fixed = { frame: randomTensor(spec.frame), cached_pooled: randomTensor(spec.cached_pooled) };
    // K/V are generated once for the largest M; each M feeds a prefix view of them, as a cache would.
    const maxRefs = Math.max(...args.refs);
    const cache = {};
    for (const name of ['ref_keys', 'ref_values']) {
      cache[name] = randomData(elementCount(concreteShape(spec[name], { refs: maxRefs })), next);
    }
    const stepMs = {};
    for (const refs of args.refs) {
      const feeds = { ...fixed };
      for (const name of ['ref_keys', 'ref_values']) {
        const shape = concreteShape(spec[name], { refs });
        feeds[name] = new ort.Tensor('float32', cache[name].subarray(0, elementCount(shape)), shape);
      }
      stepMs[String(refs)] = await medianMs(() => session.run(feeds), args.runs);
    }
    return { stepMs };
  });

  const report = {
    runtime: 'onnxruntime',
    version: require('onnxruntime-node/package.json').version,
    model: meta.model,
    threads: args.threads,
    runs: args.runs,
    refs: args.refs,
    encoder_ms: encoder.encoderMs,
    encoder_batch8_ms_per_frame: encoder.batch8Ms,
    step_ms: step.stepMs,
    peak_rss_mb: process.resourceUsage().maxRSS / 1024,
    max_abs_diff_vs_fp32: step.diff,
    notes: `onnxruntime-node CPU, opset ${meta.opset}, exported by torch ${meta.torch_version}; ` +
      `intra-op ${args.threads}, inter-op 1, graph optimisation all, sequential; ` +
      `max_abs_diff_vs_fp32 = step scores on ${meta.check.step.inputs.ref_keys.shape[0]} saved references ` +
      `vs PyTorch fp32 (tolerance ${meta.check.step.tolerance.toExponential(1)}), ` +
      `encoder output diff ${encoder.diff.toExponential(2)}; pooling as a matrix product (onnx_export.py); ` +
      'the two graphs run in turn, one session alive at a time; timing inputs uniform random in [-1, 1)',
  };
  fs.mkdirSync(path.dirname(path.resolve(args.json)), { recursive: true });
  fs.writeFileSync(args.json, `${JSON.stringify(report, null, 2)}\n`);
  const steps = Object.entries(step.stepMs).map(([m, v]) => `M=${m} ${v.toFixed(2)}`).join(', ');
  console.log(`onnxruntime (${meta.model}, ${args.threads} threads, ${args.runs} runs): ` +
    `encoder ${encoder.encoderMs.toFixed(2)} ms, batch8 ${encoder.batch8Ms.toFixed(2)} ms/frame, step ${steps} ms, ` +
    `peak RSS ${report.peak_rss_mb.toFixed(0)} MB`);
}

main().catch((error) => {
  console.error(`ort_peer.js: ${error.message}`);
  process.exit(1);
});
