// Every refusal is a JS Error whose message names the field and the allowed range.
import { test } from "node:test";
import assert from "node:assert/strict";

import { loadNodePackage } from "./pkg.mjs";

const { RoughnessGrid } = loadNodePackage("node");

function throwsError(fn, pattern) {
  assert.throws(fn, (e) => {
    assert.ok(e instanceof Error, `an Error, got ${e}`);
    assert.match(e.message, pattern);
    return true;
  });
}

const base = { cols: 4, rows: 3 };

test("invalid options throw an Error naming the field and its range", () => {
  const cases = [
    [{ ...base, cols: 0 }, /^cols must be an integer in \[1, 16384\] \(got 0\)/],
    [{ ...base, cols: 2.5 }, /^cols must be an integer in \[1, 16384\] \(got 2\.5\)/],
    [{ rows: 3 }, /^cols must be an integer in \[1, 16384\] \(it is required\)/],
    [{ ...base, rows: "3" }, /^rows must be an integer in \[1, 16384\] \(got the string "3"\)/],
    [{ ...base, rows: -1 }, /^rows must be an integer/],
    [{ cols: 16384, rows: 16384 }, /^cols × rows must be at most 4194304 cells/],
    [{ ...base, cellSize: 0 }, /^cellSize must be a number of metres in \[0\.001, 10000\] \(got 0\)/],
    [{ ...base, cellSize: NaN }, /^cellSize must be a number of metres in \[0\.001, 10000\]/],
    [{ ...base, cellSize: Infinity }, /^cellSize must be a number of metres in \[0\.001, 10000\]/],
    [{ ...base, cellSize: 1e38 }, /^cellSize must be a number of metres in \[0\.001, 10000\]/],
    [{ ...base, clearance: -0.09 }, /^clearance must be a number of metres in \[0\.001, 1000\] \(the vehicle's ground clearance h\) \(got -0\.09\)/],
    [{ ...base, clearance: 1e-38 }, /^clearance must be a number of metres in \[0\.001, 1000\]/],
    [{ ...base, clearance: true }, /^clearance must be a number of metres in \[0\.001, 1000\]/],
    [{ ...base, minPoints: 1 }, /^minPoints must be an integer in \[2, 4294967295\] \(got 1\)/],
    [{ ...base, minPoints: 30.5 }, /^minPoints must be an integer in \[2, 4294967295\]/],
    [{ ...base, origin: [0] }, /^origin must be \[x, y\], two finite numbers .* \(got an array of 1\)/],
    [{ ...base, origin: [0, NaN] }, /^origin must be \[x, y\], two finite numbers/],
    [{ ...base, origin: { x: 0, y: 0 } }, /^origin must be \[x, y\]/],
    [{ ...base, origin: [1e39, 0] }, /^origin must be \[x, y\].*far edge/],
    [{ ...base, cellsize: 0.1 }, /^unknown option "cellsize" \(known: cols, rows, cellSize, clearance, minPoints, origin\)/],
  ];
  for (const [options, pattern] of cases) {
    throwsError(() => new RoughnessGrid(options), pattern);
  }
});

test("a non-object options argument is refused with an example", () => {
  for (const bad of [undefined, null, 3, "cols=3", [4, 3]]) {
    throwsError(() => new RoughnessGrid(bad), /^RoughnessGrid options must be an object such as \{ cols: 25/);
  }
});

test("typed-array origin is accepted", () => {
  const g = new RoughnessGrid({ ...base, origin: Float64Array.of(1.5, -2) });
  assert.deepEqual(g.origin, [1.5, -2]);
  g.free();
});

test("setters, frames, ingest and read-outs refuse bad input with a reason", () => {
  const g = new RoughnessGrid(base);
  throwsError(() => g.setClearance(0), /^clearance must be a number of metres in \[0\.001, 1000\] .*\(got 0\)/);
  throwsError(() => g.setMinPoints(1), /^minPoints must be an integer in \[2, 4294967295\] \(got 1\)/);
  throwsError(() => g.setPose(NaN, 0, 0, 0, 0, 0), /^setPose: transform entries must all be finite/);
  throwsError(() => g.setExtrinsics(0, 0, 0, Infinity, 0, 0), /^setExtrinsics: transform entries must all be finite/);
  const scaled = Float32Array.of(2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);
  throwsError(() => g.setPoseMatrix(scaled), /^setPoseMatrix: the rotation part must be orthonormal/);
  throwsError(() => g.setExtrinsicsMatrix(new Float32Array(12)), /^setExtrinsicsMatrix needs 16 numbers .* got 12/);
  const projective = Float32Array.of(1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0.5, 1);
  throwsError(() => g.setPoseMatrix(projective), /bottom row .* must be \[0, 0, 0, 1\]/);
  throwsError(() => g.ingest(new Float32Array(4)), /^ingest: interleaved xyz buffer length 4 is not a multiple of 3/);
  throwsError(() => g.ingestPlanar(new Float32Array(2), new Float32Array(2), new Float32Array(3)), /^ingestPlanar: planar x, y, z lengths differ \(2, 2, 3\)/);
  throwsError(() => g.stepHeightM(0, 0, 1.5), /must be a number in \(0, 1\)/);
  throwsError(() => g.riUpperBound(0, 0, 0), /must be a number in \(0, 1\)/);
  // A refused setter changes nothing.
  assert.equal(g.minPoints, 30);
  assert.ok(Math.abs(g.clearance - 0.09) < 1e-7);
  g.free();
});
