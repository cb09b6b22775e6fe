"""An independent reference for a survey map of a LAS/LAZ file: laspy (+ lazrs) reads
the points, each cell is decided by exact decimal arithmetic on the integer records
(x = X * scale + offset, cell = floor(x / s)), and each cell's mean and sample σ are
an f64 two-pass with math.fsum. Nothing here shares code with ri.

    python survey_reference.py FILE CELL_M MIN_POINTS  →  JSON on stdout:
    { "cornerM": [x, y], "cols": c, "rows": r, "points": n,
      "cells": { "col,row": [count, mean_m, std_m or null] } }
"""

import json
import math
import sys
from decimal import Decimal, ROUND_FLOOR

import laspy


def main():
    path, cell_arg, min_points_arg = sys.argv[1:4]
    cell = Decimal(cell_arg)
    las = laspy.read(path)
    h = las.header
    sx, sy = (Decimal(repr(float(v))) for v in h.scales[:2])
    ox, oy = (Decimal(repr(float(v))) for v in h.offsets[:2])
    xs, ys = las.X.tolist(), las.Y.tolist()
    zs = [float(v) for v in las.z]
    cells = {}
    for X, Y, z in zip(xs, ys, zs):
        if not (-10_000.0 <= z <= 10_000.0):
            continue
        kx = int(((X * sx + ox) / cell).to_integral_value(rounding=ROUND_FLOOR))
        ky = int(((Y * sy + oy) / cell).to_integral_value(rounding=ROUND_FLOOR))
        cells.setdefault((kx, ky), []).append(z)
    kx0 = min(k[0] for k in cells)
    ky0 = min(k[1] for k in cells)
    out = {}
    for (kx, ky), z in cells.items():
        n = len(z)
        mean = math.fsum(z) / n
        std = math.sqrt(math.fsum((v - mean) ** 2 for v in z) / (n - 1)) if n >= 2 else None
        out[f"{kx - kx0},{ky - ky0}"] = [n, mean, std]
    json.dump(
        {
            "cornerM": [float(kx0 * cell), float(ky0 * cell)],
            "cols": max(k[0] for k in cells) - kx0 + 1,
            "rows": max(k[1] for k in cells) - ky0 + 1,
            "points": sum(len(z) for z in cells.values()),
            "minPoints": int(min_points_arg),
            "cells": out,
        },
        sys.stdout,
    )


if __name__ == "__main__":
    main()
