// The page build (--features page): the ri-io readers and the ri-sim camera as the page
// uses them, on the nodejs package. Every format carries the same points, so every
// format must give the same RI, and that RI must match an f64 two-pass reference.
import { test } from "node:test";
import assert from "node:assert/strict";

import { loadNodePackage } from "./pkg.mjs";

const ri = loadNodePackage("node-page");

// Two 0.5 m cells side by side, 50 points each, on a millimetre lattice so that every
// format (text with 3 decimals, LAS with a 1 mm scale, f32 binary) holds them exactly.
const POINTS = [];
for (let c = 0; c < 2; c++) {
  const a = c === 0 ? 0.012 : 0.031;
  for (let k = 0; k < 50; k++) {
    const x = 1000.1 + 0.5 * c + 0.007 * (k % 40);
    const y = 2000.1 + 0.006 * ((k * 13) % 50);
    const z = 250.5 + (k % 2 ? a : -a) + 0.001 * (k % 3);
    POINTS.push([x, y, z].map((v) => Math.round(v * 1000) / 1000));
  }
}

function reference(cellIndex) {
  const z = POINTS.slice(50 * cellIndex, 50 * cellIndex + 50).map((p) => p[2]);
  const mean = z.reduce((s, v) => s + v, 0) / z.length;
  return Math.sqrt(z.reduce((s, v) => s + (v - mean) ** 2, 0) / (z.length - 1));
}

const text = (lines) => Buffer.from(lines.join("\n") + "\n", "ascii");
const f32le = (pts) => {
  const b = Buffer.alloc(12 * pts.length);
  pts.forEach((p, i) => p.forEach((v, k) => b.writeFloatLE(v, 12 * i + 4 * k)));
  return b;
};
const fmt = (p) => p.map((v) => v.toFixed(3)).join(" ");

function plyAscii() {
  return text(["ply", "format ascii 1.0", `element vertex ${POINTS.length}`, "property float x", "property float y", "property float z", "end_header", ...POINTS.map(fmt)]);
}

function plyBinary() {
  // f64 properties: f32 at 1000 m resolves only 61 µm, and the point is to compare formats.
  const head = Buffer.from(`ply\nformat binary_little_endian 1.0\nelement vertex ${POINTS.length}\nproperty double x\nproperty double y\nproperty double z\nend_header\n`, "ascii");
  const b = Buffer.alloc(24 * POINTS.length);
  POINTS.forEach((p, i) => p.forEach((v, k) => b.writeDoubleLE(v, 24 * i + 8 * k)));
  return Buffer.concat([head, b]);
}

function pcd(data, n) {
  return `# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH ${n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS ${n}\nDATA ${data}\n`;
}

function pcdAscii() {
  // One NaN point, as PCL writes for a missing return: it must be dropped and counted.
  const lines = [...POINTS.map(fmt), "nan nan nan"];
  return Buffer.concat([Buffer.from(pcd("ascii", POINTS.length + 1), "ascii"), text(lines)]);
}

function pcdBinary() {
  // Relative to a local origin (PCD is f32): the same cells, the same elevations.
  const local = POINTS.map(([x, y, z]) => [x - 1000, y - 2000, z - 250]);
  return Buffer.concat([Buffer.from(pcd("binary", local.length), "ascii"), f32le(local)]);
}

function xyz() {
  return text(["x,y,z", ...POINTS.map((p) => p.map((v) => v.toFixed(3)).join(","))]);
}

function las() {
  // LAS 1.2, point format 0, 1 mm scale.
  const n = POINTS.length;
  const h = Buffer.alloc(227);
  h.write("LASF", 0, "ascii");
  h.writeUInt8(1, 24);
  h.writeUInt8(2, 25);
  h.write("ri wasm test", 26, "ascii");
  h.write("page-features.test.mjs", 58, "ascii");
  h.writeUInt16LE(227, 94); // header size
  h.writeUInt32LE(227, 96); // offset to point data
  h.writeUInt32LE(0, 100); // VLRs
  h.writeUInt8(0, 104); // point data format
  h.writeUInt16LE(20, 105); // point record length
  h.writeUInt32LE(n, 107);
  h.writeUInt32LE(n, 111); // points by return: all first returns
  const [scale, off] = [0.001, [1000, 2000, 250]];
  [scale, scale, scale, ...off].forEach((v, i) => h.writeDoubleLE(v, 131 + 8 * i));
  const ext = (k, f) => f(...POINTS.map((p) => p[k]));
  [ext(0, Math.max), ext(0, Math.min), ext(1, Math.max), ext(1, Math.min), ext(2, Math.max), ext(2, Math.min)].forEach((v, i) => h.writeDoubleLE(v, 179 + 8 * i));
  const body = Buffer.alloc(20 * n);
  POINTS.forEach((p, i) => {
    p.forEach((v, k) => body.writeInt32LE(Math.round((v - off[k]) / scale), 20 * i + 4 * k));
    body.writeUInt8(0b00001001, 20 * i + 14); // return 1 of 1
  });
  return Buffer.concat([h, body]);
}

function gridFor(cloud, base) {
  const lo = cloud.minM.map((v, k) => v - cloud.originM[k]);
  // Cells of 0.5 m from the file's (base x, base y), in the cloud's local frame.
  const origin = [base[0] - cloud.originM[0], base[1] - cloud.originM[1]];
  assert.ok(lo[0] >= origin[0] && lo[1] >= origin[1]);
  const g = new ri.RoughnessGrid({ cols: 3, rows: 1, cellSize: 0.5, clearance: 0.1, minPoints: 30, origin });
  const s = g.ingest(cloud.xyz);
  assert.equal(s.accepted, POINTS.length, "every point lands in the grid");
  return g;
}

const WORLD = [1000, 2000];
const FILES = [
  ["cloud.ply", plyAscii, "PLY", WORLD],
  ["cloud-binary.ply", plyBinary, "PLY", WORLD],
  ["cloud.pcd", pcdAscii, "PCD", WORLD],
  ["cloud-binary.pcd", pcdBinary, "PCD", [0, 0]],
  ["cloud.xyz", xyz, "XYZ", WORLD],
  ["cloud.las", las, "LAS", WORLD],
];

for (const [name, make, format, base] of FILES) {
  test(`readCloud ${name}: ${format}, same RI as the f64 reference`, () => {
    const cloud = ri.readCloud(new Uint8Array(make()), name);
    assert.equal(cloud.format, format);
    assert.equal(cloud.count, POINTS.length);
    assert.ok(cloud.xyz instanceof Float32Array && cloud.xyz.length === 3 * POINTS.length);
    assert.equal(cloud.nonFinite, name === "cloud.pcd" ? 1 : 0);
    const g = gridFor(cloud, base);
    for (const c of [0, 1]) {
      const cell = g.cell(c, 0);
      assert.equal(cell.state, "valid");
      assert.equal(cell.n, 50);
      const want = reference(c) / 0.1;
      assert.ok(Math.abs(cell.ri - want) / want < 2e-4, `${name} cell ${c}: RI ${cell.ri} vs ${want}`);
    }
    assert.equal(g.cell(2, 0).state, "empty");
    g.free();
  });
}

test("readCloud: the format comes from the content before the name; errors say why", () => {
  assert.equal(ri.readCloud(new Uint8Array(plyAscii()), "misnamed.xyz").format, "PLY");
  assert.equal(ri.readCloud(new Uint8Array(xyz())).format, "XYZ");
  assert.throws(() => ri.readCloud(new Uint8Array([0, 1, 2, 3, 255]), "cloud.bin"), (e) => e instanceof Error && /unknown point-cloud format/.test(e.message));
  const truncated = plyBinary().subarray(0, 400);
  assert.throws(() => ri.readCloud(new Uint8Array(truncated), "t.ply"), (e) => e instanceof Error && /PLY/.test(e.message));
  assert.throws(() => ri.readCloud(new Uint8Array(xyz()), "c.xyz", "w"), (e) => e instanceof Error && /up axis/.test(e.message));
  // y-up input: the y column becomes the elevation.
  const yUp = ri.readCloud(new Uint8Array(xyz()), "c.xyz", "y");
  assert.ok(Math.abs(yUp.maxM[2] - Math.max(...POINTS.map((p) => p[1]))) < 1e-6);
});

test("SimDrive: terrains, frames and the paper's ordering (roots rougher than pavement)", () => {
  const names = ri.SimDrive.terrains();
  assert.deepEqual(names, ["pavement", "gravel", "grass", "roots", "step", "ramp", "trees"]);
  assert.throws(() => new ri.SimDrive("lava", 1), (e) => e instanceof Error && /unknown terrain "lava"/.test(e.message));
  // The mount: a preset, overrides, and the folding rule's refusal with its reason.
  const paper = new ri.SimDrive("trees", 1, 5, "preset=paper");
  assert.ok(Math.abs(paper.maxRangeM - 4.99) < 1e-3, `paper max range ${paper.maxRangeM}`);
  assert.ok(Math.abs(paper.extrinsicsMatrix()[11] - 0.3) < 1e-6, "paper mount height 0.3 m");
  assert.ok(paper.nextCloud().xyz.length > 0);
  paper.free();
  assert.throws(() => new ri.SimDrive("pavement", 1, 5, "pitch_deg=20"),
    (e) => e instanceof Error && /unambiguous range/.test(e.message) && /at least 27\.7° down/.test(e.message));
  assert.throws(() => new ri.SimDrive("pavement", 1, 5, "max_range=7"),
    (e) => e instanceof Error && /max range 7 m/.test(e.message));
  assert.throws(() => new ri.SimDrive("roots", 1, -5), (e) => e instanceof Error && /frame_rate_hz/.test(e.message));
  const maxRi = {};
  for (const terrain of ["pavement", "roots"]) {
    const sim = new ri.SimDrive(terrain, 7, 5);
    const ext = sim.extrinsicsMatrix();
    assert.equal(ext.length, 16);
    const f = sim.nextCloud();
    assert.equal(f.pose.length, 16);
    assert.equal(f.xyz.length % 3, 0);
    assert.ok(f.xyz.length / 3 > 10_000, `${terrain}: ${f.xyz.length / 3} points`);
    const g = new ri.RoughnessGrid({ cols: 25, rows: 20, cellSize: 0.2, clearance: 0.09, origin: [0, -2] });
    g.setExtrinsicsMatrix(ext);
    g.setPoseMatrix(f.pose);
    const s = g.ingest(f.xyz);
    assert.ok(s.accepted > 0.9 * s.pointsIn, `${terrain}: ${s.accepted} of ${s.pointsIn} in the grid`);
    const sum = g.summary();
    assert.ok(sum.valid > 50, `${terrain}: ${sum.valid} valid cells`);
    maxRi[terrain] = sum.meanRi;
    sim.free();
    g.free();
  }
  assert.ok(maxRi.roots > 2 * maxRi.pavement, `mean RI roots ${maxRi.roots} vs pavement ${maxRi.pavement}`);
  assert.ok(maxRi.pavement < 0.2, `pavement mean RI ${maxRi.pavement}`);
});
