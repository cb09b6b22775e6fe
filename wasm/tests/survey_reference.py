"""An independent reference for a survey map of a LAS/LAZ file: laspy (+ lazrs) reads
the points, each cell is decided by exact decimal arithmetic on the integer records
(x = X * scale + offset, cell = floor(x / s)), and each cell's mean and sample σ are
an f64 two-pass with math.fsum. Nothing here shares code with ri.

With DETREND, σ is that of the residuals from each cell's least-squares plane
z = a + b·x + c·y (n − 3 dof), from centred sums.

    python survey_reference.py FILE CELL_M MIN_POINTS [detrend]  →  JSON on stdout:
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
    detrend = sys.argv[4:5] == ["detrend"]
    cell = Decimal(cell_arg)
    las = laspy.read(path)
    h = las.header
    sx, sy = (Decimal(repr(float(v))) for v in h.scales[:2])
    ox, oy = (Decimal(repr(float(v))) for v in h.offsets[:2])
    xs, ys = las.X.tolist(), las.Y.tolist()
    zs = [float(v) for v in las.z]
    cells = {}
    planes = {}
    for X, Y, z in zip(xs, ys, zs):
        if not (-10_000.0 <= z <= 10_000.0):
            continue
        x, y = X * sx + ox, Y * sy + oy
        kx = int((x / cell).to_integral_value(rounding=ROUND_FLOOR))
        ky = int((y / cell).to_integral_value(rounding=ROUND_FLOOR))
        cells.setdefault((kx, ky), []).append(z)
        if detrend:
            # Exact decimals relative to the cell's corner, then f64: no UTM-sized values.
            planes.setdefault((kx, ky), []).append((float(x - kx * cell), float(y - ky * cell)))
    kx0 = min(k[0] for k in cells)
    ky0 = min(k[1] for k in cells)
    out = {}
    for (kx, ky), z in cells.items():
        n = len(z)
        mean = math.fsum(z) / n
        std = math.sqrt(math.fsum((v - mean) ** 2 for v in z) / (n - 1)) if n >= 2 else None
        if detrend:
            std = plane_residual_std(planes[(kx, ky)], z)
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


def plane_residual_std(xy, z):
    """σ of the residuals from the least-squares plane, n − 3 dof; None if undefined."""
    n = len(z)
    if n < 4:
        return None
    mx = math.fsum(p[0] for p in xy) / n
    my = math.fsum(p[1] for p in xy) / n
    mz = math.fsum(z) / n
    dx = [p[0] - mx for p in xy]
    dy = [p[1] - my for p in xy]
    dz = [v - mz for v in z]
    sxx = math.fsum(a * a for a in dx)
    sxy = math.fsum(a * b for a, b in zip(dx, dy))
    syy = math.fsum(b * b for b in dy)
    sxz = math.fsum(a * c for a, c in zip(dx, dz))
    syz = math.fsum(b * c for b, c in zip(dy, dz))
    szz = math.fsum(c * c for c in dz)
    det = sxx * syy - sxy * sxy
    if det <= 1e-12 * sxx * syy:
        return None
    b = (sxz * syy - syz * sxy) / det
    c = (syz * sxx - sxz * sxy) / det
    ssr = max(szz - b * sxz - c * syz, 0.0)
    return math.sqrt(ssr / (n - 3))


if __name__ == "__main__":
    main()
