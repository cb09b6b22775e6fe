// The npm package (target/ri-wasm/npm, assembled by wasm/npm/build-package.mjs) as a
// user gets it: `npm pack`, install the tarball into a fresh project (offline: it has
// no dependencies), then use it from Node as an ES module, as CommonJS, through the
// "./web" build, and from TypeScript under `tsc --strict` (typescript from
// wasm/node_modules, `npm ci`). The numbers are checked against a hand computation:
// 40 points with elevations alternating ±0.01 m have a sample σ of 0.01·√(40/39) m.
import { test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { join } from "node:path";

import { outDir, repoRoot } from "./pkg.mjs";

const pkgDir = join(outDir, "npm");
const work = join(outDir, "npm-test");
const project = join(work, "project");
const tsc = join(repoRoot, "wasm", "node_modules", "typescript", "bin", "tsc");

const SIGMA_M = 0.01 * Math.sqrt(40 / 39);
const WANT_RI = SIGMA_M / 0.09;

function run(cmd, args, cwd) {
  try {
    return execFileSync(cmd, args, { cwd, encoding: "utf8", stdio: ["ignore", "pipe", "pipe"] });
  } catch (e) {
    throw new Error(`${cmd} ${args.join(" ")} failed:\n${e.stdout}\n${e.stderr}`);
  }
}

// The same use of the package in every form: one valid cell, read back.
const USE = `
const grid = new RoughnessGrid({ cols: 4, rows: 3, cellSize: 0.2, clearance: 0.09, minPoints: 30, origin: [0, -0.3] });
const xyz = new Float32Array(3 * 40);
for (let i = 0; i < 40; i++) xyz.set([0.25, 0, i % 2 ? 0.01 : -0.01], 3 * i);
const stats = grid.ingest(xyz);
const cell = grid.cell(1, 1);
const result = { version: version(), accepted: stats.accepted, n: cell?.n, state: cell?.state, ri: cell?.ri };
grid.free();
`;

let tarball;

test("npm pack: a tarball with package.json, both builds, types and the ES module face", () => {
  rmSync(work, { recursive: true, force: true });
  mkdirSync(project, { recursive: true });
  const [packed] = JSON.parse(run("npm", ["pack", "--json", "--pack-destination", work], pkgDir));
  tarball = join(work, packed.filename);
  const manifest = JSON.parse(readFileSync(join(pkgDir, "package.json"), "utf8"));
  const cargo = readFileSync(join(repoRoot, "Cargo.toml"), "utf8");
  const workspaceVersion = cargo.match(/\[workspace\.package\][^[]*?\nversion = "([^"]+)"/)[1];
  assert.equal(manifest.name, "ri-wasm");
  assert.equal(manifest.version, workspaceVersion);
  assert.equal(packed.version, workspaceVersion);
  const files = packed.files.map((f) => f.path).sort();
  for (const f of [
    "package.json",
    "README.md",
    "node/ri_wasm.js",
    "node/ri_wasm.mjs",
    "node/ri_wasm.d.ts",
    "node/ri_wasm.d.mts",
    "node/ri_wasm_bg.wasm",
    "web/package.json",
    "web/ri_wasm.js",
    "web/ri_wasm.d.ts",
    "web/ri_wasm_bg.wasm",
  ]) {
    assert.ok(files.includes(f), `${f} is not in the tarball: ${files.join(", ")}`);
  }
  // Every file an "exports" entry names is shipped.
  const targets = [];
  const walk = (v) => (typeof v === "string" ? targets.push(v.slice(2)) : Object.values(v).forEach(walk));
  walk(manifest.exports);
  for (const t of targets) assert.ok(files.includes(t), `exports names ${t}, not in the tarball`);
});

test("installed from the tarball: ES module, CommonJS and the web build agree with the hand value", () => {
  assert.ok(tarball, "npm pack ran");
  writeFileSync(
    join(project, "package.json"),
    JSON.stringify({ name: "ri-wasm-consumer", private: true, type: "module" }, null, 2),
  );
  run("npm", ["install", "--offline", "--no-audit", "--no-fund", "--no-save", tarball], project);

  writeFileSync(
    join(project, "esm.mjs"),
    `import { RoughnessGrid, version } from "ri-wasm";
import { createRequire } from "node:module";
${USE}
// One instance: require() from an ES module gets the very same class.
result.sameInstance = createRequire(import.meta.url)("ri-wasm").RoughnessGrid === RoughnessGrid;
console.log(JSON.stringify(result));\n`,
  );
  writeFileSync(
    join(project, "cjs.cjs"),
    `const { RoughnessGrid, version } = require("ri-wasm");
${USE}
result.packageVersion = require("ri-wasm/package.json").version;
console.log(JSON.stringify(result));\n`,
  );
  writeFileSync(
    join(project, "web.mjs"),
    `import init, { RoughnessGrid, version } from "ri-wasm/web";
import { readFileSync } from "node:fs";
import { fileURLToPath } from "node:url";
// No fetch of a file URL in Node: hand init() the bytes the package exports.
await init({ module_or_path: readFileSync(fileURLToPath(import.meta.resolve("ri-wasm/web/ri_wasm_bg.wasm"))) });
${USE}
console.log(JSON.stringify(result));\n`,
  );
  const version = JSON.parse(readFileSync(join(pkgDir, "package.json"), "utf8")).version;
  for (const script of ["esm.mjs", "cjs.cjs", "web.mjs"]) {
    const r = JSON.parse(run(process.execPath, [script], project));
    assert.equal(r.version, version, script);
    assert.equal(r.accepted, 40, script);
    assert.equal(r.n, 40, script);
    assert.equal(r.state, "valid", script);
    assert.ok(Math.abs(r.ri - WANT_RI) <= 1e-5 * WANT_RI, `${script}: RI ${r.ri}, hand value ${WANT_RI}`);
    if (script === "esm.mjs") assert.equal(r.sameInstance, true, "import and require share one instance");
    if (script === "cjs.cjs") assert.equal(r.packageVersion, version);
  }
});

test("tsc --strict type-checks a program against the package's .d.ts, and it runs", () => {
  assert.ok(tarball, "npm pack ran");
  writeFileSync(
    join(project, "tsconfig.json"),
    JSON.stringify(
      {
        compilerOptions: {
          strict: true,
          target: "es2022",
          module: "nodenext",
          moduleResolution: "nodenext",
          lib: ["es2022", "dom"],
          outDir: "out",
          types: [],
        },
        files: ["check.ts", "web-types.ts"],
      },
      null,
      2,
    ),
  );
  writeFileSync(
    join(project, "check.ts"),
    `import { RoughnessGrid, paperConfig, version, type CellInfo, type IngestStats, type RoughnessGridOptions } from "ri-wasm";

const options: RoughnessGridOptions = { cols: 4, rows: 3, ...paperConfig(), origin: [0, -0.3] };
const grid: RoughnessGrid = new RoughnessGrid(options);
const xyz = new Float32Array(3 * 40);
for (let i = 0; i < 40; i++) xyz.set([0.25, 0, i % 2 ? 0.01 : -0.01], 3 * i);
const stats: IngestStats = grid.ingest(xyz);
const cell: CellInfo | undefined = grid.cell(1, 1);
// strict: ri is optional (valid cells only), so it must be narrowed before arithmetic.
const ri: number = cell?.ri ?? Number.NaN;
const values: Float32Array = grid.ri();
// Never called: each line must be a type error, or tsc fails on the unused directive.
export function typeErrors(g: RoughnessGrid, c: CellInfo): void {
  // @ts-expect-error ingest takes a Float32Array, not a string
  g.ingest("0 0 0");
  // @ts-expect-error cols is required
  new RoughnessGrid({ rows: 3 });
  // @ts-expect-error a cell has no "roughness" field
  void c.roughness;
  // @ts-expect-error ri is number | undefined under --strict
  const r: number = c.ri;
  void r;
}
console.log(JSON.stringify({ version: version(), accepted: stats.accepted, ri, cells: values.length }));
grid.free();
`,
  );
  writeFileSync(
    join(project, "web-types.ts"),
    `import init, { RoughnessGrid, type InitOutput } from "ri-wasm/web";
export async function start(url: URL): Promise<number> {
  const out: InitOutput = await init({ module_or_path: url });
  void out;
  return new RoughnessGrid({ cols: 2, rows: 2 }).cols;
}
`,
  );
  run(process.execPath, [tsc, "-p", "tsconfig.json"], project);
  // A program with a type error must fail: the check really reads the .d.ts.
  writeFileSync(join(project, "bad.ts"), `import { RoughnessGrid } from "ri-wasm";\nnew RoughnessGrid({ cols: "4", rows: 3 });\n`);
  assert.throws(
    () => run(process.execPath, [tsc, "--strict", "--noEmit", "--module", "nodenext", "--target", "es2022", "bad.ts"], project),
    /TS2322/,
  );
  const r = JSON.parse(run(process.execPath, [join("out", "check.js")], project));
  assert.equal(r.accepted, 40);
  assert.equal(r.cells, 12);
  assert.ok(Math.abs(r.ri - WANT_RI) <= 1e-5 * WANT_RI, `RI ${r.ri}, hand value ${WANT_RI}`);
});
