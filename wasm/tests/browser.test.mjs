// The demo page in Debian's headless Chromium, driven by playwright-core (no browser
// download): serve the built page on 127.0.0.1, drive a simulated terrain, open a PLY
// file made here, move sliders, and check the canvas, the legend, the hover read-out
// and the console. Screenshots go to target/ri-wasm/.
import { after, before, test } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { mkdtempSync, rmSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

import { chromium } from "playwright-core";

import { outDir } from "./pkg.mjs";
import { serve } from "./serve.mjs";

const chromiumPath = execFileSync("/bin/sh", ["-c", "command -v chromium"]).toString().trim();

let server;
let context;
let page;
let userDataDir;
const consoleErrors = [];
let baseUrl;

before(async () => {
  server = await serve(join(outDir, "www"), 0);
  baseUrl = `http://127.0.0.1:${server.address().port}/`;
  userDataDir = mkdtempSync(join(tmpdir(), "ri-chromium-"));
  context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: chromiumPath,
    headless: true,
    viewport: { width: 1440, height: 900 },
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
      "--no-first-run",
    ],
  });
  // Only the local server may be reached.
  await context.route("**/*", (route) => {
    const url = route.request().url();
    if (url.startsWith(baseUrl)) return route.continue();
    consoleErrors.push(`blocked request to ${url}`);
    return route.abort();
  });
  page = context.pages()[0] ?? (await context.newPage());
  page.on("console", (m) => {
    if (m.type() === "error") consoleErrors.push(`console.error: ${m.text()}`);
  });
  page.on("pageerror", (e) => consoleErrors.push(`page error: ${e.message}`));
  page.on("requestfailed", (r) => consoleErrors.push(`request failed: ${r.url()}`));
});

after(async () => {
  await context?.close();
  server?.close();
  if (userDataDir) rmSync(userDataDir, { recursive: true, force: true });
});

/** A cheap fingerprint of the heatmap's pixels. */
function canvasHash() {
  return page.evaluate(() => {
    const c = document.getElementById("map");
    const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
    let h = 2166136261;
    for (let i = 0; i < d.length; i += 4) {
      h = Math.imul(h ^ (d[i] | (d[i + 1] << 8) | (d[i + 2] << 16)), 16777619);
    }
    return h >>> 0;
  });
}

async function rendersNow() {
  return Number(await page.evaluate(() => document.body.dataset.renders ?? "0"));
}

/** Waits until the page has drawn more than `n` times and is idle. */
async function waitRender(n) {
  await page.waitForFunction(
    (k) => Number(document.body.dataset.renders ?? "0") > k && document.body.dataset.status === "ready",
    n,
    { timeout: 120_000 },
  );
}

const text = (sel) => page.locator(sel).innerText();

/** Moves the mouse to the centre of cell (col, row); returns the hover read-out. */
async function hover(col, row) {
  const p = await page.evaluate(([c, r]) => window.riDemo.cellCenterClient(c, r), [col, row]);
  await page.mouse.move(p.x, p.y);
  await page.waitForFunction(
    ([c, r]) => {
      const h = document.getElementById("hover");
      return h.dataset.col === String(c) && h.dataset.row === String(r);
    },
    [col, row],
  );
  return text("#hover");
}

function num(re, s) {
  const m = s.match(re);
  assert.ok(m, `${re} not found in ${JSON.stringify(s)}`);
  return Number(m[1]);
}

// A binary little-endian PLY: 6 × 4 cells of 0.2 m, 40 points per cell whose
// elevations alternate ±a around a base, a growing with col and row; cell (0, 0) has
// only 10 points (too few) and cell (3, 1) none.
const PLY_CELL = 0.2;
function plyCells() {
  const cells = [];
  for (let row = 0; row < 4; row++) {
    for (let col = 0; col < 6; col++) {
      const n = col === 0 && row === 0 ? 10 : col === 3 && row === 1 ? 0 : 40;
      const a = 0.004 * (1 + col + 2 * row);
      const z = Array.from({ length: n }, (_, k) => Math.fround(0.3 + 0.01 * col + (k % 2 ? a : -a)));
      cells.push({ col, row, n, z });
    }
  }
  return cells;
}

function makePly(cells) {
  const pts = [];
  for (const c of cells) {
    c.z.forEach((z, k) => {
      // Spread over [0.04, 0.16) of the cell, and one anchor point at (0.02, 0.02) in
      // cell (0, 0): the page's grid starts at the cloud's minimum, so its cells are
      // ours shifted by 0.02 m and every point stays ≥ 0.02 m inside the same cell.
      const anchor = c.col === 0 && c.row === 0 && k === 0;
      const u = anchor ? 0.02 : 0.04 + (0.12 * ((k * 7) % c.n)) / c.n;
      const v = anchor ? 0.02 : 0.04 + (0.12 * ((k * 3) % c.n)) / c.n;
      pts.push([100 + c.col * PLY_CELL + u, 200 + c.row * PLY_CELL + v, z]);
    });
  }
  const header = `ply\nformat binary_little_endian 1.0\ncomment made by browser.test.mjs\nelement vertex ${pts.length}\nproperty float x\nproperty float y\nproperty float z\nend_header\n`;
  const body = Buffer.alloc(12 * pts.length);
  pts.forEach((p, i) => p.forEach((v, k) => body.writeFloatLE(v, 12 * i + 4 * k)));
  return { buffer: Buffer.concat([Buffer.from(header, "ascii"), body]), count: pts.length };
}

function reference(z) {
  const n = z.length;
  const mean = z.reduce((s, v) => s + v, 0) / n;
  const std = Math.sqrt(z.reduce((s, v) => s + (v - mean) ** 2, 0) / (n - 1));
  return { n, mean, std };
}

test("the page loads, drives the default simulated terrain and draws it", async () => {
  await page.goto(baseUrl);
  await waitRender(0);
  assert.match(await text("#source"), /simulated roots \(seed 1\): 6 frames, [\d,]+ points/);
  assert.match(await text("#timing"), /binned [\d,]+ of [\d,]+ points into \d+ × \d+ cells in [\d.]+ ms/);
  assert.match(await text("#summary"), /[\d,]+ valid/);
  const grid = await page.evaluate(() => ({ cols: window.riDemo.grid.cols, rows: window.riDemo.grid.rows, s: window.riDemo.grid.summary() }));
  assert.ok(grid.s.valid > 50, `valid cells ${grid.s.valid}`);
  // Roots at the paper's setting: some cells well above RI 0.5.
  assert.ok(grid.s.maxRi > 0.5, `max RI ${grid.s.maxRi}`);
  // The legend: fixed 0–1 scale by default, min points from the slider.
  assert.equal(await text("#legend-max"), "≥ 1.00");
  assert.equal(await text("#legend-mid"), "0.50");
  assert.equal(await text("#legend-min-points"), "30");
  await page.screenshot({ path: join(outDir, "page-terrain.png"), fullPage: true });
});

test("another terrain and a slider change redraw the map", async () => {
  const before0 = await canvasHash();
  await page.selectOption("#terrain", "step");
  await page.fill("#frames", "4");
  const n = await rendersNow();
  await page.click("#simulate");
  await waitRender(n);
  assert.match(await text("#source"), /simulated step \(seed 1\): 4 frames/);
  const afterTerrain = await canvasHash();
  assert.notEqual(afterTerrain, before0, "the canvas changed with the terrain");

  // Cell size 0.20 → 0.30 m with the keyboard, as a person would move the slider.
  const cols = await page.evaluate(() => window.riDemo.grid.cols);
  await page.focus("#cell-size");
  const m = await rendersNow();
  await page.keyboard.press("ArrowRight");
  await page.keyboard.press("ArrowRight");
  await waitRender(m + 1);
  assert.equal(await text("#cell-size-out"), "0.30 m");
  const g = await page.evaluate(() => ({ cols: window.riDemo.grid.cols, size: window.riDemo.grid.cellSize }));
  assert.ok(Math.abs(g.size - 0.3) < 1e-6, `cell size ${g.size}`);
  assert.ok(g.cols < cols, `fewer columns (${g.cols} < ${cols})`);
  assert.notEqual(await canvasHash(), afterTerrain, "the canvas changed with the cell size");
  assert.match(await text("#timing"), /binned .* in [\d.]+ ms/);
});

test("the camera mount: the paper preset drives, a folding mount is refused with the reason", async () => {
  await page.selectOption("#terrain", "trees");
  await page.selectOption("#mount", "paper");
  await page.fill("#frames", "4");
  const n = await rendersNow();
  await page.click("#simulate");
  await waitRender(n);
  assert.match(await text("#source"), /simulated trees \(seed 1\): 4 frames/);
  // The preset reached the simulator: the camera sits 0.3 m up (row-major z = [11]).
  const z = await page.evaluate(() => window.riDemo.source.extrinsics[11]);
  assert.ok(Math.abs(z - 0.3) < 1e-6, `camera height ${z}`);
  // 15° down from 0.3 m: the top row meets the ground beyond the 5 m range. Refused,
  // with the reason on the page, and the last map stays.
  await page.fill("#pitch-deg", "15");
  await page.click("#simulate");
  await page.waitForFunction(() => document.body.dataset.status === "error", null, { timeout: 30_000 });
  const err = await text("#error");
  assert.match(err, /fold back/);
  assert.match(err, /at least 20\.7° down/);
  assert.match(await text("#source"), /simulated trees/);
  // That error was expected: take it off the console log the last test checks.
  for (let i = consoleErrors.length - 1; i >= 0; i--) {
    if (/fold back/.test(consoleErrors[i])) consoleErrors.splice(i, 1);
  }
  await page.fill("#pitch-deg", "");
  await page.selectOption("#mount", "default");
});

test("a PLY file: heatmap, hover values and legend match an independent reference", async () => {
  // Back to the paper setting first.
  let n = await rendersNow();
  await page.click("#paper");
  await waitRender(n);
  const cells = plyCells();
  const ply = makePly(cells);
  n = await rendersNow();
  await page.setInputFiles("#file", { name: "cells.ply", mimeType: "application/octet-stream", buffer: ply.buffer });
  await waitRender(n);
  assert.match(await text("#source"), new RegExp(`cells\\.ply: PLY, ${ply.count.toLocaleString("en-US")} points`));
  const g = await page.evaluate(() => ({ cols: window.riDemo.grid.cols, rows: window.riDemo.grid.rows }));
  assert.deepEqual(g, { cols: 6, rows: 4 });
  const h = 0.09;

  for (const c of [cells[2 + 6 * 1], cells[5 + 6 * 3], cells[1]]) {
    const ref = reference(c.z);
    const s = await hover(c.col, c.row);
    assert.match(s, new RegExp(`^cell \\(${c.col}, ${c.row}\\)`));
    assert.ok(Math.abs(num(/RI ([\d.]+) ·/, s) - ref.std / h) <= 0.0006, `${s} vs RI ${ref.std / h}`);
    assert.equal(num(/ n (\d+) /, s), 40);
    // Step height: the central 95 % band, 2 · 1.959964 · σ, shown in cm.
    assert.ok(Math.abs(num(/step height ([\d.]+) cm/, s) - 2 * 1.959964 * ref.std * 100) <= 0.06, s);
  }
  assert.match(await hover(0, 0), /no RI: n 10 < 30 points/);
  assert.match(await hover(3, 1), /no RI: n 0 \(no points\)/);

  // Clearance 0.09 → 0.18 m: the same points re-read, every RI halves.
  const target = cells[2 + 6 * 1];
  const ref = reference(target.z);
  await hover(target.col, target.row);
  const hashBefore = await canvasHash();
  await page.focus("#clearance");
  const m = await rendersNow();
  for (let i = 0; i < 9; i++) await page.keyboard.press("ArrowRight");
  await waitRender(m + 8);
  assert.equal(await text("#clearance-out"), "0.18 m");
  const s = await text("#hover");
  assert.ok(Math.abs(num(/RI ([\d.]+) ·/, s) - ref.std / 0.18) <= 0.0006, `${s} vs ${ref.std / 0.18}`);
  assert.notEqual(await canvasHash(), hashBefore, "the canvas changed with the clearance");
  assert.match(await text("#timing"), /re-read 6 × 4 cells with the new clearance in [\d.]+ ms \(points kept\)/);

  // Min points 30 → 45: every 40-point cell becomes invalid, and the legend says so.
  await page.focus("#min-points");
  const k = await rendersNow();
  for (let i = 0; i < 15; i++) await page.keyboard.press("ArrowRight");
  await waitRender(k + 14);
  assert.equal(await text("#legend-min-points"), "45");
  assert.match(await text("#hover"), /no RI: n 40 < 45 points/);
  const sum = await page.evaluate(() => window.riDemo.grid.summary());
  assert.equal(sum.valid, 0);
  for (let i = 0; i < 15; i++) await page.keyboard.press("ArrowLeft");
  await waitRender(k + 28);

  // The automatic scale tops out at a round number above the largest RI.
  const top = Math.max(...cells.filter((c) => c.n >= 30).map((c) => reference(c.z).std / 0.18));
  const j = await rendersNow();
  await page.selectOption("#scale", "auto");
  await waitRender(j);
  const legendMax = num(/≥ ([\d.]+)/, await text("#legend-max"));
  assert.ok(legendMax >= top && legendMax < 2 * top, `legend max ${legendMax} for RI max ${top}`);
  assert.equal(Number(await text("#legend-mid")), Number((legendMax / 2).toFixed(3)));

  await hover(target.col, target.row);
  await page.screenshot({ path: join(outDir, "page.png"), fullPage: true });
});

test("dropping an XYZ file on the map reads it with the same readers", async () => {
  const n = await rendersNow();
  await page.evaluate(() => {
    // 3 × 1 cells of 0.2 m, 35 points each, elevations ±1 cm: RI = 0.01·sqrt(35/34)/h.
    // An anchor point at x = 0.02 starts the grid there; the others stay 0.02 m clear
    // of every cell edge.
    const lines = ["x y z", "0.020 0.050 0"];
    for (let c = 0; c < 3; c++) {
      for (let k = 0; k < 35; k++) {
        lines.push(`${(0.04 + 0.2 * c + 0.004 * k).toFixed(3)} ${(0.05 + 0.001 * k).toFixed(3)} ${k % 2 ? 0.01 : -0.01}`);
      }
    }
    const dt = new DataTransfer();
    dt.items.add(new File([lines.join("\n")], "dropped.xyz", { type: "text/plain" }));
    const wrap = document.getElementById("map-wrap");
    wrap.dispatchEvent(new DragEvent("dragover", { dataTransfer: dt, bubbles: true, cancelable: true }));
    wrap.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true, cancelable: true }));
  });
  await waitRender(n);
  assert.match(await text("#source"), /^dropped\.xyz: XYZ, 106 points/);
  const s = await hover(1, 0);
  const h = await page.evaluate(() => window.riDemo.grid.clearance);
  const want = (0.01 * Math.sqrt(35 / 34)) / h;
  assert.ok(Math.abs(num(/RI ([\d.]+) ·/, s) - want) <= 0.0006, `${s} vs ${want}`);
  assert.equal(num(/ n (\d+) /, s), 35);
});

test("the console stayed clean", () => {
  assert.deepEqual(consoleErrors, []);
});
