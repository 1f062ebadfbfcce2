// tests/tools/gltf_check.js FILE.{gltf,glb} [VALIDATOR-MODULE-DIR]
// Re-reads a glTF written by `facerender export`, independently of its writer: parses the
// JSON (or the GLB container), decodes the POSITION accessor from the buffer, and prints
//     vertices N triangles T targets K min X Y Z max X Y Z names A,B,...
// With a validator folder (node_modules/gltf-validator) it also runs the Khronos glTF
// validator and prints "validator errors E warnings W", exiting 1 when E > 0.
'use strict';
const fs = require('fs');
const path = require('path');

const file = process.argv[2];
const vdir = process.argv[3];
const bytes = fs.readFileSync(file);

let json, bin = null;
if (bytes.readUInt32LE(0) === 0x46546c67) {
  if (bytes.readUInt32LE(4) !== 2) throw new Error('GLB version');
  if (bytes.readUInt32LE(8) !== bytes.length) throw new Error('GLB length');
  let off = 12;
  while (off < bytes.length) {
    const len = bytes.readUInt32LE(off), type = bytes.readUInt32LE(off + 4);
    const data = bytes.subarray(off + 8, off + 8 + len);
    if (type === 0x4e4f534a) json = JSON.parse(data.toString('utf8'));
    else if (type === 0x004e4942) bin = data;
    off += 8 + len;
  }
} else {
  json = JSON.parse(bytes.toString('utf8'));
}
function buffer(i) {
  const b = json.buffers[i];
  if (b.uri === undefined) return bin;
  const m = /^data:application\/octet-stream;base64,(.*)$/.exec(b.uri);
  if (m) return Buffer.from(m[1], 'base64');
  return fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(b.uri)));
}
function floats(accIndex) {
  const a = json.accessors[accIndex], v = json.bufferViews[a.bufferView];
  const buf = buffer(v.buffer), n = { VEC2: 2, VEC3: 3 }[a.type];
  const base = (v.byteOffset || 0) + (a.byteOffset || 0), stride = v.byteStride || 4 * n;
  const out = [];
  for (let i = 0; i < a.count; i++) {
    const row = [];
    for (let k = 0; k < n; k++) row.push(buf.readFloatLE(base + i * stride + 4 * k));
    out.push(row);
  }
  return out;
}
const prim = json.meshes[0].primitives[0];
const pos = floats(prim.attributes.POSITION);
const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
for (const p of pos) for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
const ntri = json.accessors[prim.indices].count / 3;
const targets = prim.targets ? prim.targets.length : 0;
const names = (json.meshes[0].extras && json.meshes[0].extras.targetNames) || [];
const g = (x) => Number(x.toPrecision(9));
console.log(`vertices ${pos.length} triangles ${ntri} targets ${targets} min ${lo.map(g).join(' ')} max ${hi.map(g).join(' ')} names ${names.join(',')}`);

if (vdir) {
  const validator = require(path.resolve(vdir));
  const full = path.resolve(file);
  validator.validateBytes(new Uint8Array(bytes), {
    uri: path.basename(full),
    maxIssues: 100,
    externalResourceFunction: (uri) => new Promise((resolve, reject) => {
      fs.readFile(path.resolve(path.dirname(full), decodeURIComponent(uri)), (err, data) => {
        if (err) reject(err.toString()); else resolve(new Uint8Array(data));
      });
    }),
  }).then((report) => {
    const i = report.issues;
    console.log(`validator errors ${i.numErrors} warnings ${i.numWarnings} infos ${i.numInfos}`);
    for (const m of i.messages) if (m.severity <= 1) console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer || ''} ${m.message}`);
    process.exit(i.numErrors > 0 ? 1 : 0);
  }, (err) => { console.log('validator failed: ' + err); process.exit(1); });
}
