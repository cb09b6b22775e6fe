// The nodejs package against the golden vectors shared with the Rust and C tests
// (tests/golden/vectors.json, from an independent f64 two-pass Python reference), to
// the tolerances stated in that file.
import { test } from "node:test";
import assert from "node:assert/strict";

import { loadGolden, loadNodePackage } from "./pkg.mjs";

const ri = loadNodePackage("node");
const golden = loadGolden();
const tol = golden.tolerance;

const STATE = { empty: "empty", too_few: "tooFew", valid: "valid" };

function rel(got, want) {
  return Math.abs(got - want) / Math.abs(want);
}

/** Row-major 4×4 of R = Rz(yaw) Ry(pitch) Rx(roll) plus translation, in f64 JS. */
function rowMajor(t) {
  const [cr, sr] = [Math.cos(t.roll_rad), Math.sin(t.roll_rad)];
  const [cp, sp] = [Math.cos(t.pitch_rad), Math.sin(t.pitch_rad)];
  const [cy, sy] = [Math.cos(t.yaw_rad), Math.sin(t.yaw_rad)];
  const r = [
    [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
    [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
    [-sp, cp * sr, cp * cr],
  ];
  const [x, y, z] = t.translation_m;
  return Float32Array.of(...r[0], x, ...r[1], y, ...r[2], z, 0, 0, 0, 1);
}

function makeGrid(c) {
  return new ri.RoughnessGrid({
    cols: c.cols,
    rows: c.rows,
    cellSize: c.config.cell_size_m,
    clearance: c.config.clearance_m,
    minPoints: c.config.min_points,
    origin: c.origin_m,
  });
}

function setRpy(grid, c) {
  const e = c.extrinsics;
  const p = c.pose;
  grid.setExtrinsics(...e.translation_m, e.roll_rad, e.pitch_rad, e.yaw_rad);
  grid.setPose(...p.translation_m, p.roll_rad, p.pitch_rad, p.yaw_rad);
}

function checkStats(stats, want) {
  assert.equal(stats.pointsIn, want.points_in, "pointsIn");
  assert.equal(stats.nonFinite, want.non_finite, "nonFinite");
  assert.equal(stats.outOfGrid, want.out_of_grid, "outOfGrid");
  assert.equal(stats.accepted, want.accepted, "accepted");
  assert.equal(stats.cellFull, 0, "cellFull");
}

function checkCells(grid, c) {
  const riFlat = grid.ri();
  const counts = grid.counts();
  const means = grid.meanM();
  const stds = grid.stdM();
  const states = grid.states();
  assert.ok(riFlat instanceof Float32Array, "ri() is a Float32Array");
  assert.ok(counts instanceof Uint32Array, "counts() is a Uint32Array");
  assert.equal(riFlat.length, c.cols * c.rows);
  for (const want of c.cells) {
    const i = want.row * c.cols + want.col;
    const where = `${c.name} cell (${want.col}, ${want.row})`;
    const cell = grid.cell(want.col, want.row);
    assert.equal(cell.state, STATE[want.state], `${where} state`);
    assert.equal(cell.n, want.count, `${where} n`);
    assert.equal(counts[i], want.count, `${where} counts()`);
    assert.equal(states[i], { empty: 0, too_few: 1, valid: 2 }[want.state], `${where} states()`);
    if (want.state === "valid") {
      for (const [got, label] of [
        [riFlat[i], "ri()"],
        [cell.ri, "cell().ri"],
      ]) {
        assert.ok(rel(got, want.ri) <= tol.ri_rel, `${where} ${label} ${got} vs ${want.ri}`);
      }
      assert.ok(rel(stds[i], want.std_m) <= tol.std_rel, `${where} stdM ${stds[i]} vs ${want.std_m}`);
      assert.ok(rel(cell.stdM, want.std_m) <= tol.std_rel, `${where} cell().stdM`);
      assert.ok(Math.abs(means[i] - want.mean_m) <= tol.mean_abs_m, `${where} meanM ${means[i]} vs ${want.mean_m}`);
      assert.ok(Math.abs(cell.meanM - want.mean_m) <= tol.mean_abs_m, `${where} cell().meanM`);
      // Central 95 % band of a normal: 2 · z(0.975) · σ, z(0.975) = 1.959964 (tables).
      const step = 2 * 1.959964 * want.std_m;
      assert.ok(rel(cell.stepHeightM, step) <= tol.std_rel, `${where} stepHeightM ${cell.stepHeightM} vs ${step}`);
      assert.ok(rel(grid.stepHeightM(want.col, want.row), step) <= tol.std_rel, `${where} stepHeightM()`);
      assert.ok(cell.riUpper95 > cell.ri, `${where} riUpper95 above ri`);
    } else {
      assert.ok(Number.isNaN(riFlat[i]), `${where} ri() is NaN`);
      assert.ok(Number.isNaN(means[i]) && Number.isNaN(stds[i]), `${where} meanM/stdM NaN`);
      assert.equal(cell.ri, undefined, `${where} cell().ri absent`);
      assert.equal(grid.stepHeightM(want.col, want.row), undefined, `${where} stepHeightM()`);
      assert.equal(grid.riUpperBound(want.col, want.row), undefined, `${where} riUpperBound()`);
    }
  }
  const s = grid.summary();
  const count = (st) => c.cells.filter((x) => x.state === st).length;
  assert.deepEqual([s.empty, s.tooFew, s.valid], [count("empty"), count("too_few"), count("valid")]);
  const valid = c.cells.filter((x) => x.state === "valid").map((x) => x.ri);
  if (valid.length) {
    assert.ok(rel(s.maxRi, Math.max(...valid)) <= tol.ri_rel, "summary maxRi");
  } else {
    assert.equal(s.maxRi, null);
  }
}

for (const c of golden.cases) {
  test(`golden ${c.name}: interleaved ingest, roll/pitch/yaw frames`, () => {
    const grid = makeGrid(c);
    setRpy(grid, c);
    checkStats(grid.ingest(c.xyz), c.stats);
    checkCells(grid, c);
    grid.free();
  });

  test(`golden ${c.name}: planar ingest, row-major matrix frames`, () => {
    const grid = makeGrid(c);
    grid.setExtrinsicsMatrix(rowMajor(c.extrinsics));
    grid.setPoseMatrix(rowMajor(c.pose));
    const n = c.xyz.length / 3;
    const [x, y, z] = [0, 1, 2].map((k) => Float32Array.from({ length: n }, (_, i) => c.xyz[3 * i + k]));
    checkStats(grid.ingestPlanar(x, y, z), c.stats);
    checkCells(grid, c);
    grid.free();
  });

  test(`golden ${c.name}: two half ingests equal one, clear() empties`, () => {
    const grid = makeGrid(c);
    setRpy(grid, c);
    const half = 3 * Math.floor(c.xyz.length / 6);
    const a = grid.ingest(c.xyz.subarray(0, half));
    const b = grid.ingest(c.xyz.subarray(half));
    assert.equal(a.pointsIn + b.pointsIn, c.stats.points_in);
    assert.equal(a.accepted + b.accepted, c.stats.accepted);
    checkCells(grid, c);
    grid.clear();
    assert.ok(grid.counts().every((v) => v === 0));
    assert.equal(grid.summary().valid, 0);
    grid.free();
  });
}

test("χ² upper bound on RI matches tables (n = 30, 95 %)", () => {
  // χ²_{0.05}(29) = 17.7084 (tables): bound = σ · sqrt(29 / 17.7084) / h.
  const c = golden.cases.find((x) => x.name === "flat_identity");
  const want = c.cells.find((x) => x.state === "valid" && x.count === 30);
  const grid = makeGrid(c);
  setRpy(grid, c);
  grid.ingest(c.xyz);
  const bound = grid.riUpperBound(want.col, want.row, 0.95);
  const expected = (want.std_m * Math.sqrt(29 / 17.7084)) / c.config.clearance_m;
  assert.ok(rel(bound, expected) < 1e-4, `${bound} vs ${expected}`);
  assert.ok(rel(grid.cell(want.col, want.row).riUpper95, expected) < 1e-4);
  grid.free();
});

test("worked example: sigmoid step of 0.15 m, 200 points, h = 0.1 m → RI ≈ 0.66", () => {
  // A seeded PRNG (mulberry32) so the case is reproducible; reference in f64 two-pass.
  let s = 20261214;
  const rand = () => {
    s = (s + 0x6d2b79f5) | 0;
    let t = Math.imul(s ^ (s >>> 15), 1 | s);
    t = (t + Math.imul(t ^ (t >>> 7), 61 | t)) ^ t;
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  const xyz = new Float32Array(600);
  for (let i = 0; i < 200; i++) {
    const x = 2 * rand() - 1;
    const y = 2 * rand() - 1;
    xyz.set([x, y, 0.15 / (1 + Math.exp(-8.5 * x))], 3 * i);
  }
  const e = Array.from({ length: 200 }, (_, i) => xyz[3 * i + 2]);
  const mean = e.reduce((a, b) => a + b, 0) / 200;
  const std = Math.sqrt(e.reduce((a, v) => a + (v - mean) ** 2, 0) / 199);
  const grid = new ri.RoughnessGrid({ cols: 1, rows: 1, cellSize: 2, clearance: 0.1, origin: [-1, -1] });
  assert.equal(grid.ingest(xyz).accepted, 200);
  const cell = grid.cell(0, 0);
  assert.equal(cell.state, "valid");
  assert.ok(rel(cell.ri, std / 0.1) < 1e-4, `${cell.ri} vs ${std / 0.1}`);
  assert.ok(Math.abs(cell.meanM - mean) < 1e-4);
  assert.ok(cell.meanM > 0.07 && cell.meanM < 0.085, `mean ${cell.meanM}`);
  assert.ok(Math.abs(cell.ri - 0.66) < 0.04, `RI ${cell.ri}`);
  grid.free();
});

test("setClearance and setMinPoints re-read the same points", () => {
  const c = golden.cases.find((x) => x.name === "flat_identity");
  const grid = makeGrid(c);
  setRpy(grid, c);
  grid.ingest(c.xyz);
  const want = c.cells.find((x) => x.state === "valid");
  grid.setClearance(2 * c.config.clearance_m);
  assert.ok(rel(grid.cell(want.col, want.row).ri, want.ri / 2) <= tol.ri_rel);
  assert.ok(Math.abs(grid.clearance - 2 * c.config.clearance_m) < 1e-7);
  grid.setMinPoints(5);
  const five = c.cells.filter((x) => x.count >= 5).length;
  assert.equal(grid.summary().valid, five);
  assert.equal(grid.minPoints, 5);
  grid.free();
});

test("getters and defaults", () => {
  const grid = new ri.RoughnessGrid({ cols: 25, rows: 20 });
  assert.deepEqual([grid.cols, grid.rows, grid.minPoints], [25, 20, 30]);
  assert.ok(Math.abs(grid.cellSize - 0.2) < 1e-7 && Math.abs(grid.clearance - 0.09) < 1e-7);
  const [ox, oy] = grid.origin;
  assert.equal(ox, 0);
  assert.ok(Math.abs(oy + 2) < 1e-6, `origin y ${oy}`);
  assert.equal(grid.cell(25, 0), undefined);
  assert.equal(grid.cell(0, 0).state, "empty");
  const paper = ri.paperConfig();
  assert.equal(paper.minPoints, 30);
  assert.ok(Math.abs(paper.cellSize - 0.2) < 1e-7);
  assert.match(ri.version(), /^\d+\.\d+\.\d+/);
  grid.free();
});
