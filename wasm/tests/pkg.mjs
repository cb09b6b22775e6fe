// Where the built packages are, and a loader for the nodejs one.
//
// `make wasm-build` writes them under target/ri-wasm/; RI_WASM_OUT overrides that
// (e.g. when CARGO_TARGET_DIR moves the target dir).
import { createRequire } from "node:module";
import { existsSync, readFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
export const repoRoot = resolve(here, "..", "..");
export const outDir = process.env.RI_WASM_OUT
  ? resolve(process.env.RI_WASM_OUT)
  : join(repoRoot, "target", "ri-wasm");

const require = createRequire(import.meta.url);

/** The nodejs package: "node" (the library alone) or "node-page" (with ri-sim and ri-io). */
export function loadNodePackage(name = "node") {
  const entry = join(outDir, name, "ri_wasm.js");
  if (!existsSync(entry)) {
    throw new Error(`${entry} is missing: run \`make wasm-build\` first`);
  }
  return require(entry);
}

/** The shared golden vectors (tests/golden/vectors.json), with NaN/inf decoded. */
export function loadGolden() {
  const doc = JSON.parse(readFileSync(join(repoRoot, "tests", "golden", "vectors.json"), "utf8"));
  for (const c of doc.cases) {
    c.xyz = Float32Array.from(c.points_xyz_m, (v) =>
      v === null ? NaN : v === "inf" ? Infinity : v === "-inf" ? -Infinity : v,
    );
  }
  return doc;
}
