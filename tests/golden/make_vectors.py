#!/usr/bin/env python3
"""Writes vectors.json: golden test vectors shared by the Rust, C, C++ and JS tests.

An independent reference: plain Python, f64 two-pass statistics, its own rotation
code (R = Rz(yaw) Ry(pitch) Rx(roll)), nothing from the Rust crates. Points are kept at
least 2 % of a cell away from cell edges so that f32 and f64 binning agree. Map
elevations stay within ~25 m of the map origin: f32 resolves 25 m to 2 µm, which keeps
the rounding of each elevation's last bit far below the 1e-4 tolerance on σ for the
millimetre spreads used here (at 100 m and σ = 2 mm it would not be). The file is
committed; rerun this script only to change the cases (it is deterministic).
"""
import json
import math
import random


def rot(roll, pitch, yaw):
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = [[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]
    ry = [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]]
    rx = [[1, 0, 0], [0, cr, -sr], [0, sr, cr]]

    def mul(a, b):
        return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]

    return mul(mul(rz, ry), rx)


def apply(t, p):
    r = rot(t["roll_rad"], t["pitch_rad"], t["yaw_rad"])
    return [sum(r[i][k] * p[k] for k in range(3)) + t["translation_m"][i] for i in range(3)]


def inverse_apply(t, q):
    r = rot(t["roll_rad"], t["pitch_rad"], t["yaw_rad"])
    d = [q[i] - t["translation_m"][i] for i in range(3)]
    return [sum(r[k][i] * d[k] for k in range(3)) for i in range(3)]


def f32(v):
    import struct
    return struct.unpack("f", struct.pack("f", v))[0]


def make_case(name, rng, cols, rows, cell, clearance, min_points, origin, extr, pose, per_cell, rough, offset_m):
    """Points are generated in the map frame per cell, then mapped back to the sensor
    frame; the expected values come from the f64 map-frame points of the f32-rounded
    sensor points, re-transformed forward in f64."""
    sensor_pts = []
    for row in range(rows):
        for col in range(cols):
            n = per_cell(col, row)
            sigma = rough(col, row)
            for _ in range(n):
                x = origin[0] + (col + rng.uniform(0.02, 0.98)) * cell
                y = origin[1] + (row + rng.uniform(0.02, 0.98)) * cell
                z = offset_m + 0.05 * col - 0.02 * row + rng.gauss(0.0, sigma)
                v = inverse_apply(extr, inverse_apply(pose, [x, y, z]))
                sensor_pts.append([f32(c) for c in v])
    rng.shuffle(sensor_pts)
    # A few hostile points: they must be counted, never stored.
    hostile = [[math.nan, 0.0, 0.0], [0.0, math.inf, 0.0], [1e30, 1e30, 1e30], [origin[0] - 50.0, 0.0, 0.0]]
    cells = [[[] for _ in range(cols)] for _ in range(rows)]
    for p in sensor_pts:
        m = apply(pose, apply(extr, p))
        col = math.floor((m[0] - origin[0]) / cell)
        row = math.floor((m[1] - origin[1]) / cell)
        assert 0 <= col < cols and 0 <= row < rows
        cells[row][col].append(m[2])
    expected = []
    for row in range(rows):
        for col in range(cols):
            e = cells[row][col]
            n = len(e)
            entry = {"col": col, "row": row, "count": n}
            if n == 0:
                entry["state"] = "empty"
            elif n < min_points:
                entry["state"] = "too_few"
            else:
                mean = sum(e) / n
                std = math.sqrt(sum((v - mean) ** 2 for v in e) / (n - 1))
                entry.update(state="valid", mean_m=mean, std_m=std, ri=std / clearance)
            expected.append(entry)
    flat = []
    for p in sensor_pts + hostile:
        flat.extend(p)
    return {
        "name": name,
        "config": {"cell_size_m": cell, "clearance_m": clearance, "min_points": min_points},
        "cols": cols,
        "rows": rows,
        "origin_m": origin,
        "extrinsics": extr,
        "pose": pose,
        "points_xyz_m": [None if math.isnan(v) else ("inf" if v == math.inf else v) for v in flat],
        "stats": {
            "points_in": len(sensor_pts) + len(hostile),
            "non_finite": 2,
            "out_of_grid": 2,
            "accepted": len(sensor_pts),
        },
        "cells": expected,
    }


def main():
    rng = random.Random(20261214)
    ident = {"translation_m": [0.0, 0.0, 0.0], "roll_rad": 0.0, "pitch_rad": 0.0, "yaw_rad": 0.0}
    # An SR4000-like mount: 0.6 m up, pitched 20 degrees down.
    mount = {"translation_m": [0.1, 0.0, 0.6], "roll_rad": 0.0, "pitch_rad": math.radians(20.0), "yaw_rad": 0.0}
    pose = {"translation_m": [12.5, -3.25, 20.0], "roll_rad": 0.02, "pitch_rad": -0.01, "yaw_rad": 0.7}
    cases = [
        make_case("flat_identity", rng, 4, 3, 0.2, 0.09, 30, [0.0, -0.3], ident, ident,
                  lambda c, r: [0, 5, 29, 30, 31, 45][(c + 2 * r) % 6], lambda c, r: 0.004 + 0.01 * c, 0.0),
        make_case("mounted_posed_offset", rng, 5, 4, 0.25, 0.1, 30, [12.0, -4.0], mount, pose,
                  lambda c, r: 40 + 7 * ((c * 3 + r) % 5), lambda c, r: 0.005 + 0.02 * r, 20.0),
        make_case("min_points_5", rng, 3, 2, 0.5, 0.05, 5, [-1.0, -1.0], ident, ident,
                  lambda c, r: [0, 1, 4, 5, 6, 100][c + 3 * r], lambda c, r: 0.03, -2.0),
    ]
    doc = {
        "about": "Golden vectors for ri (tests/golden/make_vectors.py; f64 two-pass reference). "
                 "points_xyz_m are sensor-frame f32 values, interleaved; null = NaN, \"inf\" = +inf. "
                 "cells are row-major (index = row * cols + col). Transforms: R = Rz(yaw) Ry(pitch) Rx(roll).",
        "tolerance": {"ri_rel": 1e-4, "std_rel": 1e-4, "mean_abs_m": 1e-4},
        "cases": cases,
    }
    with open("vectors.json", "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
