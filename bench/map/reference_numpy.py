"""The RI map as a Python user would write it: laspy to read, numpy to bin.

    python reference_numpy.py FILE.las|FILE.laz OUT.csv [--cell 1] [--clearance 0.09]

Per cell: count, mean and sample standard deviation (n - 1) of the elevations, RI =
std / clearance, valid from 30 points. Two passes with np.bincount in float64 (sum,
then the sum of squares about each cell's mean), which is the textbook-exact way.

Cells are half-open [edge, edge + cell) with edges on whole multiples of the cell size
in world coordinates. The cell index comes from the integer LAS records (world x =
X * scale + offset), so a point on an edge is binned exactly, not by float rounding.
"""

import argparse

import laspy
import numpy as np


def cell_index(raw, scale, offset, cell_m):
    """floor((raw * scale + offset) / cell_m), computed exactly in integers."""
    units_per_cell = round(cell_m / scale)
    offset_units = round(offset / scale)
    if abs(units_per_cell * scale - cell_m) > 1e-9 * cell_m or \
            abs(offset_units * scale - offset) > 1e-6 * scale:
        raise SystemExit("the cell and the offset must be whole multiples of the LAS scale")
    return np.floor_divide(raw.astype(np.int64) + offset_units, units_per_cell)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file")
    ap.add_argument("csv")
    ap.add_argument("--cell", type=float, default=1.0)
    ap.add_argument("--clearance", type=float, default=0.09)
    ap.add_argument("--min-points", type=int, default=30)
    args = ap.parse_args()

    las = laspy.read(args.file)  # LAZ through lazrs, which laspy picks itself
    h = las.header
    col = cell_index(las.X, h.scales[0], h.offsets[0], args.cell)
    row = cell_index(las.Y, h.scales[1], h.offsets[1], args.cell)
    c0, r0 = col.min(), row.min()
    cols = int(col.max() - c0 + 1)
    flat = (row - r0) * cols + (col - c0)
    del col, row
    z = np.asarray(las.z)
    del las

    count = np.bincount(flat)
    mean = np.bincount(flat, weights=z) / np.maximum(count, 1)
    m2 = np.bincount(flat, weights=(z - mean[flat]) ** 2, minlength=len(count))
    with np.errstate(divide="ignore", invalid="ignore"):
        std = np.sqrt(m2 / (count - 1))  # NaN or inf below 2 points: no std
    std[count < 2] = np.nan
    ri = std / args.clearance
    valid = count >= args.min_points

    cells = np.flatnonzero(count)
    x = (c0 + cells % cols + 0.5) * args.cell
    y = (r0 + cells // cols + 0.5) * args.cell
    state = np.where(valid[cells], "valid", "too_few")
    ri[~valid] = np.nan
    table = np.rec.fromarrays([x, y, count[cells], mean[cells], std[cells], ri[cells], state])
    np.savetxt(args.csv, table, fmt="%.3f,%.3f,%d,%.4f,%.9f,%.9f,%s",
               header="x_m,y_m,count,mean_m,std_m,ri,state", comments="")


if __name__ == "__main__":
    main()
