// The ri demo page: a simulated SR4000 drive or a point-cloud file → RI heatmap.
// All numbers come from the wasm module (ri-core, ri-sim, ri-io); this file only
// lays out the grid, draws it and reads the controls.
import init, { RoughnessGrid, SimDrive, readCloud, paperConfig } from "./pkg/ri_wasm.js";

const $ = (id) => document.getElementById(id);

/** Cells the page will draw at most (the library allows more). */
const MAX_PAGE_CELLS = 1_000_000;
/** The simulated camera sees ≤ 4.5 m (the driver's range filter); lay the grid 5 m ahead. */
const SIM_HALF_WIDTH_M = 2.5;
const SIM_FRAME_RATE_HZ = 5;

// Viridis (perceptually uniform, colour-blind safe), 11 stops.
const VIRIDIS = [
  "#440154", "#482475", "#414487", "#355f8d", "#2a788e", "#21918c",
  "#22a884", "#44bf70", "#7ad151", "#bddf26", "#fde725",
].map((h) => [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16)));
const EMPTY_RGB = [236, 238, 241];
const TOO_FEW_A = [169, 174, 182];
const TOO_FEW_B = [207, 211, 217];
const BACKGROUND = [255, 255, 255];

const state = {
  source: null, // { kind, label, region: {x0, y0, x1, y1}, frames?, extrinsics?, xyz? }
  grid: null,
  ri: null,
  states: null,
  scaleMax: 1,
  view: null, // { ox, oy, s, cols, rows }
  busy: false,
  renders: 0,
};

function colormap(t) {
  const x = Math.min(Math.max(t, 0), 1) * (VIRIDIS.length - 1);
  const i = Math.min(Math.floor(x), VIRIDIS.length - 2);
  const f = x - i;
  const a = VIRIDIS[i];
  const b = VIRIDIS[i + 1];
  return [0, 1, 2].map((k) => Math.round(a[k] + f * (b[k] - a[k])));
}

function settings() {
  return {
    cellSize: Number($("cell-size").value),
    clearance: Number($("clearance").value),
    minPoints: Number($("min-points").value),
  };
}

function fmtInt(n) {
  return n.toLocaleString("en-US");
}

/** A round number ≥ v for an automatic colour scale. */
function niceCeil(v) {
  if (!(v > 0)) return 1;
  const p = 10 ** Math.floor(Math.log10(v));
  for (const m of [1, 1.5, 2, 2.5, 3, 4, 5, 6, 8, 10]) {
    if (m * p >= v * (1 - 1e-9)) return m * p;
  }
  return 10 * p;
}

function showError(e) {
  const el = $("error");
  el.textContent = e instanceof Error ? e.message : String(e);
  el.hidden = false;
  document.body.dataset.status = "error";
  console.error(e);
}

function clearError() {
  $("error").hidden = true;
}

function updateOutputs() {
  const s = settings();
  $("cell-size-out").textContent = `${s.cellSize.toFixed(2)} m`;
  $("clearance-out").textContent = `${s.clearance.toFixed(2)} m`;
  $("min-points-out").textContent = String(s.minPoints);
  $("legend-min-points").textContent = String(s.minPoints);
}

/** Bins every point of the current source into a fresh grid (cell size changed). */
function rebin() {
  const src = state.source;
  if (!src) return;
  clearError();
  const { cellSize, clearance, minPoints } = settings();
  const { x0, y0, x1, y1 } = src.region;
  // floor + 1, so a point exactly on the far edge still has a cell.
  const cols = Math.max(1, Math.floor((x1 - x0) / cellSize) + 1);
  const rows = Math.max(1, Math.floor((y1 - y0) / cellSize) + 1);
  if (cols * rows > MAX_PAGE_CELLS) {
    showError(new Error(`${fmtInt(cols)} × ${fmtInt(rows)} cells is more than this page draws (${fmtInt(MAX_PAGE_CELLS)}): use a larger cell size`));
    return;
  }
  const t0 = performance.now();
  const grid = new RoughnessGrid({ cols, rows, cellSize, clearance, minPoints, origin: [x0, y0] });
  let pointsIn = 0;
  let accepted = 0;
  const add = (s) => {
    pointsIn += s.pointsIn;
    accepted += s.accepted;
  };
  if (src.kind === "sim") {
    grid.setExtrinsicsMatrix(src.extrinsics);
    for (const f of src.frames) {
      grid.setPoseMatrix(f.pose);
      add(grid.ingest(f.xyz));
    }
  } else {
    add(grid.ingest(src.xyz));
  }
  readOut(grid);
  const ms = performance.now() - t0;
  state.grid?.free();
  state.grid = grid;
  $("timing").textContent = `binned ${fmtInt(accepted)} of ${fmtInt(pointsIn)} points into ${cols} × ${rows} cells in ${ms.toFixed(1)} ms`;
  render();
}

/** Clearance and min points are read-out settings: the points already binned stay. */
function reread(what) {
  const grid = state.grid;
  if (!grid) return;
  clearError();
  const { clearance, minPoints } = settings();
  const t0 = performance.now();
  if (what === "clearance") grid.setClearance(clearance);
  else grid.setMinPoints(minPoints);
  readOut(grid);
  const ms = performance.now() - t0;
  $("timing").textContent = `re-read ${grid.cols} × ${grid.rows} cells with the new ${what === "clearance" ? "clearance" : "min points"} in ${ms.toFixed(1)} ms (points kept)`;
  render();
}

function readOut(grid) {
  state.ri = grid.ri();
  state.states = grid.states();
  const s = grid.summary();
  const scale = $("scale").value;
  state.scaleMax = scale === "auto" ? niceCeil(s.maxRi) : Number(scale);
  const fmt = (v) => (v === null ? "—" : v.toFixed(3));
  $("summary").textContent = `${fmtInt(s.valid)} valid, ${fmtInt(s.tooFew)} too few, ${fmtInt(s.empty)} empty cells · RI max ${fmt(s.maxRi)}, mean ${fmt(s.meanRi)}`;
}

function render() {
  const grid = state.grid;
  const canvas = $("map");
  const ctx = canvas.getContext("2d");
  const W = canvas.width;
  const H = canvas.height;
  const cols = grid.cols;
  const rows = grid.rows;
  const s = Math.min(W / cols, H / rows);
  const ox = (W - cols * s) / 2;
  const oy = (H - rows * s) / 2;
  state.view = { ox, oy, s, cols, rows };
  const img = ctx.createImageData(W, H);
  const px = img.data;
  const lines = s >= 8;
  const lut = Array.from({ length: 256 }, (_, i) => colormap(i / 255));
  for (let y = 0; y < H; y++) {
    const fy = (y - oy) / s;
    // Map y points up the screen: row 0 at the bottom.
    const row = rows - 1 - Math.floor(fy);
    for (let x = 0; x < W; x++) {
      const fx = (x - ox) / s;
      const col = Math.floor(fx);
      let rgb = BACKGROUND;
      if (col >= 0 && col < cols && fy >= 0 && row >= 0 && row < rows) {
        const i = row * cols + col;
        const st = state.states[i];
        if (st === 2) {
          rgb = lut[Math.round((Math.min(state.ri[i] / state.scaleMax, 1)) * 255)];
        } else if (st === 1) {
          rgb = (x + y) % 8 < 4 ? TOO_FEW_A : TOO_FEW_B;
        } else {
          rgb = EMPTY_RGB;
        }
        // A 1 px line on the first pixel column/row of each cell.
        if (lines && (Math.floor((x - 1 - ox) / s) !== col || Math.floor((y - 1 - oy) / s) !== Math.floor(fy))) {
          rgb = rgb.map((c) => c * 0.82);
        }
      }
      const k = 4 * (y * W + x);
      px[k] = rgb[0];
      px[k + 1] = rgb[1];
      px[k + 2] = rgb[2];
      px[k + 3] = 255;
    }
  }
  ctx.putImageData(img, 0, 0);
  drawLegend();
  const [gx, gy] = worldOrigin(grid);
  const size = grid.cellSize;
  $("axes").textContent = `x ${gx.toFixed(2)} → ${(gx + cols * size).toFixed(2)} m (right) · y ${gy.toFixed(2)} → ${(gy + rows * size).toFixed(2)} m (up) · cell ${size.toFixed(2)} m`;
  state.renders += 1;
  document.body.dataset.renders = String(state.renders);
  document.body.dataset.status = "ready";
  if (state.hover) showHover(state.hover.col, state.hover.row);
}

/** The grid's corner in the source's own coordinates (a file's world frame). */
function worldOrigin(grid) {
  const [x, y] = grid.origin;
  const [dx, dy] = state.source?.worldOffset ?? [0, 0];
  return [x + dx, y + dy];
}

function drawLegend() {
  const bar = $("colorbar");
  const ctx = bar.getContext("2d");
  for (let y = 0; y < bar.height; y++) {
    const [r, g, b] = colormap(1 - y / (bar.height - 1));
    ctx.fillStyle = `rgb(${r},${g},${b})`;
    ctx.fillRect(0, y, bar.width, 1);
  }
  const m = state.scaleMax;
  const digits = m >= 10 ? 0 : m >= 1 ? 2 : 3;
  // Valid RIs above the top of the scale are drawn in its top colour.
  $("legend-max").textContent = `≥ ${m.toFixed(digits)}`;
  $("legend-mid").textContent = (m / 2).toFixed(digits);
  $("legend-min").textContent = (0).toFixed(digits);
}

function cellAt(clientX, clientY) {
  const v = state.view;
  if (!v) return null;
  const canvas = $("map");
  const r = canvas.getBoundingClientRect();
  const x = ((clientX - r.left) * canvas.width) / r.width;
  const y = ((clientY - r.top) * canvas.height) / r.height;
  const col = Math.floor((x - v.ox) / v.s);
  const fy = (y - v.oy) / v.s;
  const row = v.rows - 1 - Math.floor(fy);
  if (col < 0 || col >= v.cols || fy < 0 || row < 0 || row >= v.rows) return null;
  return { col, row };
}

/** Client coordinates of the centre of a cell (the browser test hovers there). */
function cellCenterClient(col, row) {
  const v = state.view;
  const canvas = $("map");
  const r = canvas.getBoundingClientRect();
  const x = v.ox + (col + 0.5) * v.s;
  const y = v.oy + (v.rows - row - 0.5) * v.s;
  return { x: r.left + (x * r.width) / canvas.width, y: r.top + (y * r.height) / canvas.height };
}

function showHover(col, row) {
  const grid = state.grid;
  const c = grid?.cell(col, row);
  if (!c) return;
  state.hover = { col, row };
  const [gx, gy] = worldOrigin(grid);
  const size = grid.cellSize;
  const span = (o, i) => `${(o + i * size).toFixed(2)} … ${(o + (i + 1) * size).toFixed(2)}`;
  const where = `cell (${col}, ${row}) · x ${span(gx, col)} m, y ${span(gy, row)} m`;
  let what;
  if (c.state === "valid") {
    what = `RI ${c.ri.toFixed(3)} · n ${c.n} · step height ${(c.stepHeightM * 100).toFixed(1)} cm (95 %) · σ ${(c.stdM * 1000).toFixed(1)} mm · RI ≤ ${c.riUpper95.toFixed(3)} (95 % conf.)`;
  } else if (c.state === "tooFew") {
    what = `no RI: n ${c.n} < ${grid.minPoints} points`;
  } else {
    what = "no RI: n 0 (no points)";
  }
  $("hover").textContent = `${where} · ${what}`;
  $("hover").dataset.col = String(col);
  $("hover").dataset.row = String(row);
  const v = state.view;
  const canvas = $("map");
  const k = canvas.getBoundingClientRect().width / canvas.width;
  const cur = $("cursor");
  cur.style.left = `${(v.ox + col * v.s) * k}px`;
  cur.style.top = `${(v.oy + (v.rows - 1 - row) * v.s) * k}px`;
  cur.style.width = cur.style.height = `${Math.max(v.s * k, 3)}px`;
  cur.hidden = false;
}

async function simulate() {
  if (state.busy) return;
  state.busy = true;
  $("simulate").disabled = true;
  document.body.dataset.status = "busy";
  clearError();
  try {
    const terrain = $("terrain").value;
    const n = Math.min(Math.max(Math.round(Number($("frames").value)) || 1, 1), 60);
    const seed = Math.max(0, Math.round(Number($("seed").value)) || 0);
    // The mount as ri-sim settings (key=value, as RI_SIM_CONFIG): the preset, then
    // whichever values were typed in. ri-sim checks them (and the folding rule).
    const settings = [`preset=${$("mount").value}`];
    for (const [id, key] of [["mount-height", "height"], ["pitch-deg", "pitch_deg"], ["max-range", "max_range"]]) {
      const v = $(id).value.trim();
      if (v !== "") settings.push(`${key}=${Number(v)}`);
    }
    const sim = new SimDrive(terrain, seed, SIM_FRAME_RATE_HZ, settings.join(" "));
    const aheadM = sim.maxRangeM;
    const frames = [];
    const t0 = performance.now();
    for (let i = 0; i < n; i++) {
      $("source").textContent = `simulating ${terrain}: frame ${i + 1} of ${n}…`;
      // Yield so the page repaints between frames (each is a full ray-march).
      await new Promise((r) => setTimeout(r, 0));
      const f = sim.nextCloud();
      frames.push({ xyz: f.xyz, pose: f.pose });
    }
    const simMs = performance.now() - t0;
    const extrinsics = sim.extrinsicsMatrix();
    sim.free();
    // Pose matrices are row-major: the vehicle's x is entry 3.
    const xs = frames.map((f) => f.pose[3]);
    const points = frames.reduce((a, f) => a + f.xyz.length / 3, 0);
    state.source = {
      kind: "sim",
      label: `simulated ${terrain} (seed ${seed}): ${n} frames, ${fmtInt(points)} points, simulated in ${(simMs / 1000).toFixed(1)} s`,
      frames,
      extrinsics,
      region: {
        x0: Math.floor(Math.min(...xs)),
        y0: -SIM_HALF_WIDTH_M,
        x1: Math.max(...xs) + aheadM,
        y1: SIM_HALF_WIDTH_M,
      },
    };
    $("source").textContent = state.source.label;
    state.hover = null;
    rebin();
  } catch (e) {
    showError(e);
  } finally {
    state.busy = false;
    $("simulate").disabled = false;
  }
}

async function openFile(file) {
  clearError();
  document.body.dataset.status = "busy";
  try {
    const bytes = new Uint8Array(await file.arrayBuffer());
    const t0 = performance.now();
    const cloud = readCloud(bytes, file.name, $("up-axis").value);
    const ms = performance.now() - t0;
    // Grid in the cloud's local frame (coordinates relative to its f64 origin).
    const lo = cloud.minM.map((v, k) => v - cloud.originM[k]);
    const hi = cloud.maxM.map((v, k) => v - cloud.originM[k]);
    state.source = {
      kind: "file",
      label: `${file.name}: ${cloud.format}, ${fmtInt(cloud.count)} points${cloud.nonFinite ? ` (${fmtInt(cloud.nonFinite)} non-finite dropped)` : ""}, read in ${ms.toFixed(1)} ms; origin (${cloud.originM.map((v) => v.toFixed(2)).join(", ")}) m`,
      xyz: cloud.xyz,
      worldOffset: cloud.originM,
      region: { x0: lo[0], y0: lo[1], x1: hi[0], y1: hi[1] },
    };
    $("source").textContent = state.source.label;
    state.hover = null;
    rebin();
  } catch (e) {
    showError(e);
  }
}

function wire() {
  for (const t of SimDrive.terrains()) {
    const o = document.createElement("option");
    o.value = o.textContent = t;
    $("terrain").append(o);
  }
  $("terrain").value = "roots";
  $("simulate").addEventListener("click", simulate);
  $("file").addEventListener("change", (e) => {
    const f = e.target.files?.[0];
    if (f) openFile(f);
  });
  const wrap = $("map-wrap");
  wrap.addEventListener("dragover", (e) => {
    e.preventDefault();
    $("drop-hint").hidden = false;
  });
  wrap.addEventListener("dragleave", () => {
    $("drop-hint").hidden = true;
  });
  wrap.addEventListener("drop", (e) => {
    e.preventDefault();
    $("drop-hint").hidden = true;
    const f = e.dataTransfer?.files?.[0];
    if (f) openFile(f);
  });
  const guarded = (fn) => () => {
    updateOutputs();
    try {
      fn();
    } catch (e) {
      showError(e);
    }
  };
  $("cell-size").addEventListener("input", guarded(rebin));
  $("clearance").addEventListener("input", guarded(() => reread("clearance")));
  $("min-points").addEventListener("input", guarded(() => reread("minPoints")));
  $("scale").addEventListener("change", guarded(() => state.grid && (readOut(state.grid), render())));
  $("paper").addEventListener("click", guarded(() => {
    const p = paperConfig();
    $("cell-size").value = String(p.cellSize);
    $("clearance").value = String(p.clearance);
    $("min-points").value = String(p.minPoints);
    updateOutputs();
    rebin();
  }));
  $("map").addEventListener("mousemove", (e) => {
    const c = cellAt(e.clientX, e.clientY);
    if (c) showHover(c.col, c.row);
  });
  updateOutputs();
}

// Hooks for the browser test (and for poking at the page from the console).
window.riDemo = {
  get grid() {
    return state.grid;
  },
  get source() {
    return state.source;
  },
  get scaleMax() {
    return state.scaleMax;
  },
  cellCenterClient,
  simulate,
};

try {
  await init();
  wire();
  await simulate();
} catch (e) {
  showError(e);
}
