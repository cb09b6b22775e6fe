"""A synthetic airborne survey of 1 km x 1 km, written as LAS and/or LAZ with laspy.

    python gen_survey.py POINTS --las OUT.las [--laz OUT.laz]

UTM-sized coordinates (x from 500 000 m, y from 5 270 000 m), hilly terrain between
about 200 and 300 m with rough patches, point format 1, scales 0.01 / 0.01 / 0.001 m.
Points come as ten overlapping flight strips along y, in time order, so half the area
is seen twice (density ~13 and ~27 points/m2 at 20 M points), as in a real survey.
X and Y are drawn as whole LAS units, so about 1 % of them lie exactly on a 1 m edge.

Points are made and written one chunk at a time, so memory stays bounded at any size.
Each output is written under a temporary name and renamed when complete, so an
interrupted run never leaves a file that looks finished.
"""

import argparse
import os

import laspy
import numpy as np

SIDE_M = 1000.0
ORIGIN_M = (500_000.0, 5_270_000.0, 0.0)
SCALES_M = (0.01, 0.01, 0.001)
STRIPS = 10
STRIP_WIDTH_M = 150.0  # strips every 100 m, 150 m wide: every x is seen once or twice
CHUNK_POINTS = 1 << 20


def terrain_m(x, y):
    """Ground elevation and per-point roughness (sigma) at local x, y in metres."""
    tau = 2 * np.pi
    # Hills of up to ~0.3 m/m: the range of a real 1 km2, slopes a vehicle could climb.
    z = (250 + 40 * np.sin(tau * x / 2000 + 1) * np.cos(tau * y / 1700)
         + 8 * np.sin(tau * (x + 2 * y) / 520) + 1 * np.cos(tau * (x - y) / 90))
    # Rough patches (rubble, scrub) where a slow pattern peaks; elsewhere smooth ground.
    patch = np.sin(tau * x / 170) * np.sin(tau * y / 130)
    sigma = np.where(patch > 0.6, 0.12, 0.015)
    return z, sigma


def chunks(n_points):
    """(strip, first fraction along the strip, points) per chunk, in flight order."""
    for strip in range(STRIPS):
        n_strip = n_points // STRIPS + (strip < n_points % STRIPS)
        for start in range(0, n_strip, CHUNK_POINTS):
            yield strip, start / n_strip, min(CHUNK_POINTS, n_strip - start), n_strip


def make_chunk(header, strip, along, n, n_strip, seed):
    rng = np.random.default_rng([seed, strip, int(along * n_strip)])
    units_x, units_y = (round(SIDE_M / s) for s in SCALES_M[:2])
    # Across the strip uniformly (wrapping at the map's edge); along it in time order.
    left = round((strip * 100 + 50 - STRIP_WIDTH_M / 2) / SCALES_M[0])
    X = (left + rng.integers(0, round(STRIP_WIDTH_M / SCALES_M[0]), n)) % units_x
    y0, y1 = along * units_y, (along + n / n_strip) * units_y
    Y = np.sort(rng.integers(int(y0), max(int(y1), int(y0) + 1), n))
    z, sigma = terrain_m(X * SCALES_M[0], Y * SCALES_M[1])
    z += rng.normal(0, 1, n) * sigma

    pts = laspy.ScaleAwarePointRecord.zeros(n, header=header)
    pts.X, pts.Y = X.astype(np.int32), Y.astype(np.int32)
    pts.Z = np.round(z / SCALES_M[2]).astype(np.int32)
    pts.intensity = rng.integers(200, 4000, n).astype(np.uint16)
    ones = np.ones(n, np.uint8)
    pts.return_number, pts.number_of_returns = ones, ones
    pts.classification = 2 * ones  # ground
    pts.point_source_id = np.full(n, strip + 1, np.uint16)
    pts.gps_time = 1e5 + strip * 600 + 600 * (along + np.arange(n) / n_strip)
    return pts


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("points", type=int)
    ap.add_argument("--las")
    ap.add_argument("--laz")
    ap.add_argument("--seed", type=int, default=2024)
    args = ap.parse_args()
    outs = [p for p in (args.las, args.laz) if p]
    if not outs or args.points < 1:
        ap.error("give a positive point count and --las and/or --laz")

    header = laspy.LasHeader(point_format=1, version="1.2")
    header.offsets, header.scales = np.array(ORIGIN_M), np.array(SCALES_M)
    writers = [laspy.open(p + ".part", mode="w", header=header, do_compress=p.endswith(".laz"))
               for p in outs]
    done = 0
    for strip, along, n, n_strip in chunks(args.points):
        pts = make_chunk(header, strip, along, n, n_strip, args.seed)
        for w in writers:
            w.write_points(pts)
        done += n
        if along + n / n_strip >= 1:
            print(f"  {done / 1e6:.0f} / {args.points / 1e6:.0f} M points", flush=True)
    for w, p in zip(writers, outs):
        w.close()
        os.replace(p + ".part", p)


if __name__ == "__main__":
    main()
