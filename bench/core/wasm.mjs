// make bench, wasm side: the ri-wasm library (nodejs package) on the very points and
// grids that ri-core was timed on, ingest + RI read-out, best of N, checked cell by
// cell against ri-core's RI (the same code, so the same bits are expected).
//
//   node wasm.mjs DIR PKG_DIR [--reps N]
import { createRequire } from "node:module";
import { readFileSync, writeFileSync } from "node:fs";
import { join, resolve } from "node:path";
import { performance } from "node:perf_hooks";

const [dir, pkgDir] = process.argv.slice(2);
const repsAt = process.argv.indexOf("--reps");
const reps = repsAt > 0 ? Number(process.argv[repsAt + 1]) : 5;
const require = createRequire(import.meta.url);
const { RoughnessGrid } = require(join(resolve(pkgDir), "ri_wasm.js"));
const ri = JSON.parse(readFileSync(join(dir, "ri.json"), "utf8"));

function f32(file) {
  const b = readFileSync(join(dir, file));
  return new Float32Array(b.buffer, b.byteOffset, b.byteLength / 4);
}

function run(g, xyz, reps) {
  let best = Infinity;
  let out;
  for (let i = 0; i < reps; i++) {
    const t = performance.now();
    const grid = new RoughnessGrid({
      cols: g.cols, rows: g.rows, cellSize: g.cell_m, minPoints: g.min_points, origin: g.origin_m,
    });
    if (g.extrinsics_row_major) {
      grid.setExtrinsicsMatrix(new Float32Array(g.extrinsics_row_major));
      grid.setPoseMatrix(new Float32Array(g.pose_row_major));
    }
    grid.ingest(xyz);
    out = grid.ri();
    best = Math.min(best, (performance.now() - t) / 1e3);
    grid.free();
  }
  return { best, out };
}

function check(name, got, want) {
  let differ = 0;
  for (let i = 0; i < want.length; i++) {
    const same = Number.isNaN(want[i]) ? Number.isNaN(got[i]) : got[i] === want[i];
    if (!same) differ++;
  }
  if (differ > 0) {
    console.error(`wasm ${name}: ${differ} cells differ from ri-core`);
    process.exit(1);
  }
}

const results = { node: process.version, grids: {} };
const cases = [...Object.entries(ri.grids), ["frame", ri.frame]];
for (const [name, g] of cases) {
  const xyz = f32(g.xyz);
  const { best, out } = run(g, xyz, name === "frame" ? reps * 200 : reps);
  check(name, out, f32(g.ri));
  results.grids[name] = { s: best };
  console.log(`${name.padStart(5)}    wasm: ${(g.points / best / 1e6).toFixed(1)} M points/s (${(best * 1e3).toFixed(3)} ms)`);
}
writeFileSync(join(dir, "wasm.json"), JSON.stringify(results, null, 1));
