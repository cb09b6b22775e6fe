// Cell sizes the page offers, and the one it suggests for a file. Pure functions, so
// node tests import this module directly.

/**
 * 0.02 m (a bench-top scan) to 100 m (a regional survey), ~10 steps per decade on the
 * 1–1.2–1.5–2–2.5–3–4–5–6–8 series. Each is the double nearest its short decimal
 * (Number("0.12"), not 1.2 * 0.1), so the page's map equals `ri map --cell 0.12`.
 */
export const CELL_SIZES = (() => {
  const out = [];
  for (let e = -2; e <= 1; e++) {
    for (const m of [1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8]) {
      const v = Number((m * 10 ** e).toPrecision(3));
      if (v >= 0.02) out.push(v);
    }
  }
  out.push(100);
  return out;
})();

/** Index of the offered size nearest to `v` on a log scale. */
export function cellIndexOf(v) {
  let best = 0;
  for (let i = 1; i < CELL_SIZES.length; i++) {
    if (Math.abs(Math.log(CELL_SIZES[i] / v)) < Math.abs(Math.log(CELL_SIZES[best] / v))) best = i;
  }
  return best;
}

/** "0.025", "0.30", "12": enough digits for every offered size. */
export function fmtCell(v) {
  if (v < 0.1) return v.toFixed(3);
  if (v < 10) return v.toFixed(2);
  return v.toFixed(v % 1 ? 1 : 0);
}

/** Points a cell should hold on average at the suggested size, in units of min points. */
export const SUGGEST_POINTS_FACTOR = 2;

/**
 * The cell size for a file: the one whose area holds `SUGGEST_POINTS_FACTOR ×
 * minPoints` points at the file's mean density (points / bounding-box area), snapped
 * to an offered size and grown until the map has at most `maxCells` cells. Twice the
 * minimum, so that most cells of an evenly sampled survey are valid rather than half
 * (a Poisson count with mean 60 is ≥ 30 with probability > 0.9999). The bounding box
 * overstates a ragged footprint's area, which errs towards larger, valid cells.
 */
export function suggestCellSize(extent, minPoints, maxCells) {
  const w = Math.max(extent.maxM[0] - extent.minM[0], 0);
  const h = Math.max(extent.maxM[1] - extent.minM[1], 0);
  // A line or a single spot has no area: treat the longer side (or 1 m) as square.
  const side = Math.max(w, h, 1e-3);
  const area = w > 0 && h > 0 ? w * h : side * side;
  const density = extent.points / area;
  const ideal = Math.sqrt((SUGGEST_POINTS_FACTOR * minPoints) / density);
  let i = cellIndexOf(ideal);
  const cells = (s) => (Math.floor(w / s) + 2) * (Math.floor(h / s) + 2);
  while (i < CELL_SIZES.length - 1 && cells(CELL_SIZES[i]) > maxCells) i++;
  return { cellSize: CELL_SIZES[i], density, ideal };
}

/** `ri map`'s hint when no cell is valid: cell · √(min points / median points per occupied cell). */
export function noValidHint(cellSize, minPoints, medianPoints) {
  const suggest = Math.max(cellSize * Math.sqrt(minPoints / Math.max(medianPoints, 1)), cellSize * 1.5);
  // The first offered size at or above it ("try X or larger" must not round down).
  return CELL_SIZES.find((v) => v >= suggest * (1 - 1e-9)) ?? CELL_SIZES[CELL_SIZES.length - 1];
}
