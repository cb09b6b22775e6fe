// Column-major matrices (three.js Matrix4.elements, gl-matrix mat4) through
// setExtrinsicsMatrixColMajor / setPoseMatrixColMajor, against a hand computation:
// a yaw of +90° maps (x, y) to (−y, x). 40 points at sensor (0.3, 0.1, ±0.01 m) in a
// 10 × 10 grid of 0.2 m cells from map (−1, −1):
//   with the translation (0.2, 0.2, 0.5): (0.1, 0.5), cell (5, 7), mean elevation 0.5 m;
//   the pure rotation: (−0.1, 0.3), cell (4, 6); its inverse would give cell (5, 3).
import { test } from "node:test";
import assert from "node:assert/strict";

import { loadNodePackage } from "./pkg.mjs";

const ri = loadNodePackage("node");

// Columns R·e_x = (0, 1, 0), R·e_y = (−1, 0, 0), R·e_z = (0, 0, 1), then the translation.
const YAW_T = Float32Array.of(0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0.2, 0.2, 0.5, 1);
const YAW = Float32Array.of(0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);

function probe(setup) {
  const g = new ri.RoughnessGrid({ cols: 10, rows: 10, cellSize: 0.2, origin: [-1, -1] });
  setup(g);
  const xyz = new Float32Array(3 * 40);
  for (let i = 0; i < 40; i++) xyz.set([0.3, 0.1, i % 2 ? 0.01 : -0.01], 3 * i);
  assert.equal(g.ingest(xyz).accepted, 40);
  return g;
}

test("column-major extrinsics and pose land where the hand computation says", () => {
  const e = probe((g) => g.setExtrinsicsMatrixColMajor(YAW_T));
  const c = e.cell(5, 7);
  assert.equal(c.n, 40);
  assert.ok(Math.abs(c.meanM - 0.5) < 1e-5, `mean ${c.meanM}`);
  e.free();

  const p = probe((g) => g.setPoseMatrixColMajor(YAW));
  assert.equal(p.cell(4, 6).n, 40);
  assert.equal(p.cell(5, 3).n, 0);
  p.free();

  // The trap: the same floats read row-major rotate the other way (or, with a
  // translation, are refused because it lands in the bottom row).
  const r = probe((g) => g.setPoseMatrix(YAW));
  assert.equal(r.cell(5, 3).n, 40);
  assert.throws(() => r.setExtrinsicsMatrix(YAW_T), /bottom row/);
  r.free();
});

test("column-major setters refuse bad input with a reason and keep the old transform", () => {
  const g = new ri.RoughnessGrid({ cols: 10, rows: 10, cellSize: 0.2, origin: [-1, -1] });
  assert.throws(
    () => g.setExtrinsicsMatrixColMajor(new Float32Array(12)),
    /^Error: setExtrinsicsMatrixColMajor needs 16 numbers \(a column-major 4×4 rigid transform\), got 12/,
  );
  const notAffine = YAW_T.slice();
  notAffine[3] = 0.5; // bottom row, column-major
  assert.throws(() => g.setPoseMatrixColMajor(notAffine), /^Error: setPoseMatrixColMajor: .*bottom row/);
  const shear = YAW.slice();
  shear[0] = 0.5;
  assert.throws(() => g.setExtrinsicsMatrixColMajor(shear), /^Error: setExtrinsicsMatrixColMajor: the rotation part/);
  g.free();
});
