#!/usr/bin/env python3
"""Writes the PCD file `make test-pcl` feeds to examples/pcl (binary, fields x y z).

A 8 m x 6 m patch of a world-fixed 0.2 m lattice: every cell gets 10-80 points (so some
have fewer than 30) with its own roughness (sigma 1-80 mm) on a gentle slope, each
point at least 5 mm inside its cell so that no float rounding can move it to a
neighbour. The points are stored in a sensor frame, and the file's VIEWPOINT (yaw 30°,
pitch 5°, translation (3, -2, 0.8) m) places them back in the map; a few NaN points are
added, which a reader must count and skip.

usage: make_cloud.py OUT.pcd
"""
import math
import random
import struct
import sys

CELL_M = 0.2
COLS, ROWS = 40, 30
MARGIN_M = 0.005
T_M = (3.0, -2.0, 0.8)
YAW_RAD, PITCH_RAD = math.radians(30.0), math.radians(5.0)


def quaternion_yaw_pitch(yaw, pitch):
    """q = q_z(yaw) * q_y(pitch) as (w, x, y, z)."""
    cz, sz = math.cos(yaw / 2), math.sin(yaw / 2)
    cy, sy = math.cos(pitch / 2), math.sin(pitch / 2)
    return (cz * cy, -sz * sy, cz * sy, sz * cy)


def rotation(q):
    w, x, y, z = q
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def main(out_path):
    rng = random.Random(15)
    q = quaternion_yaw_pitch(YAW_RAD, PITCH_RAD)
    r = rotation(q)
    points = []
    for row in range(ROWS):
        for col in range(COLS):
            n = rng.randint(10, 80)
            sigma_m = rng.uniform(0.001, 0.08)
            x0, y0 = (col - 10) * CELL_M, (row - 12) * CELL_M  # cells on both sides of 0
            for _ in range(n):
                x = x0 + rng.uniform(MARGIN_M, CELL_M - MARGIN_M)
                y = y0 + rng.uniform(MARGIN_M, CELL_M - MARGIN_M)
                z = 0.05 * x - 0.02 * y + rng.gauss(0.0, sigma_m)
                # map = R * sensor + t, so sensor = R^T * (map - t)
                d = (x - T_M[0], y - T_M[1], z - T_M[2])
                points.append(tuple(sum(r[i][j] * d[i] for i in range(3)) for j in range(3)))
    nan = float("nan")
    for k in (7, 1000, 20000):
        points.insert(k, (nan, 0.0, 0.0))
    rng.shuffle(points)
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\n"
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
        f"WIDTH {len(points)}\nHEIGHT 1\n"
        f"VIEWPOINT {T_M[0]!r} {T_M[1]!r} {T_M[2]!r} {q[0]!r} {q[1]!r} {q[2]!r} {q[3]!r}\n"
        f"POINTS {len(points)}\nDATA binary\n"
    )
    with open(out_path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(b"".join(struct.pack("<3f", *p) for p in points))
    print(f"{out_path}: {len(points)} points ({COLS} x {ROWS} cells of {CELL_M} m)")


if __name__ == "__main__":
    main(sys.argv[1])
