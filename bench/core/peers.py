"""make bench, Python side: numpy, scipy, DuckDB and Polars on the very points that
ri-core was timed on (written by ri-bench-core), each computing per-cell count and
sample standard deviation (n - 1) -> RI, best of N wall-clock runs. Each peer's RI grid
is checked cell by cell against ri-core's before its time counts.

    python peers.py DIR [--reps N]
"""

import json
import os
import sys
import time

import duckdb
import numpy as np
import polars as pl
import scipy
from scipy.stats import binned_statistic_dd

CLEARANCE_M = 0.09


def load(dir_, grid):
    xyz = np.fromfile(os.path.join(dir_, grid["xyz"]), dtype="<f4").reshape(-1, 3)
    # Contiguous columns, made once outside the timers (ri-core reads the
    # interleaved buffer as it is).
    x, y, z = (np.ascontiguousarray(xyz[:, i]) for i in range(3))
    ri = np.fromfile(os.path.join(dir_, grid["ri"]), dtype="<f4").astype(np.float64)
    return x, y, z, ri


def ri_from(n, std, min_points):
    """RI per cell, NaN below min_points."""
    n = np.asarray(n, dtype=np.float64)
    out = np.full(n.shape, np.nan)
    ok = n >= min_points
    out[ok] = std[ok] / CLEARANCE_M
    return out


def numpy_bincount(x, y, z, g):
    cols, rows = g["cols"], g["rows"]
    x0, y0 = np.float32(g["origin_m"][0]), np.float32(g["origin_m"][1])
    s = np.float32(g["cell_m"])
    # float32 arithmetic, as ri-core does, so the cells are the same.
    c = np.floor((x - x0) / s).astype(np.int64)
    r = np.floor((y - y0) / s).astype(np.int64)
    ok = (c >= 0) & (c < cols) & (r >= 0) & (r < rows)
    flat = r[ok] * cols + c[ok]
    zz = z[ok].astype(np.float64)
    size = cols * rows
    n = np.bincount(flat, minlength=size)
    s1 = np.bincount(flat, weights=zz, minlength=size)
    s2 = np.bincount(flat, weights=zz * zz, minlength=size)
    with np.errstate(invalid="ignore", divide="ignore"):
        var = (s2 - s1 * s1 / n) / (n - 1)
    return ri_from(n, np.sqrt(np.maximum(var, 0.0)), g["min_points"])


def scipy_binned(x, y, z, g):
    cols, rows, s = g["cols"], g["rows"], g["cell_m"]
    x0, y0 = g["origin_m"]
    rng = [[x0, x0 + cols * s], [y0, y0 + rows * s]]
    # binned_statistic_2d is this with two samples; _dd can reuse the bin numbers of
    # the first call for the counts, so scipy bins the points once.
    std = binned_statistic_dd([x, y], z, statistic="std", bins=[cols, rows], range=rng)
    cnt = binned_statistic_dd([x, y], z, statistic="count", binned_statistic_result=std)
    n = cnt.statistic.T.ravel()
    with np.errstate(invalid="ignore", divide="ignore"):
        # scipy's std divides by n; RI uses the sample std (n - 1).
        sd = std.statistic.T.ravel() * np.sqrt(n / (n - 1))
    return ri_from(n, sd, g["min_points"])


def duckdb_group_by(con, x, y, z, g):
    cols, rows = g["cols"], g["rows"]
    x0, y0 = g["origin_m"]
    s = g["cell_m"]
    pts = {"x": x, "y": y, "z": z}
    con.register("pts", pts)
    q = f"""
        SELECT r * {cols} + c AS cell, count(*) AS n, stddev_samp(z) AS sd
        FROM (SELECT floor((x - {x0}::FLOAT) / {s}::FLOAT)::BIGINT AS c,
                     floor((y - {y0}::FLOAT) / {s}::FLOAT)::BIGINT AS r, z FROM pts)
        WHERE c >= 0 AND c < {cols} AND r >= 0 AND r < {rows}
        GROUP BY ALL"""
    res = con.execute(q).fetchnumpy()
    n = np.zeros(cols * rows)
    sd = np.full(cols * rows, np.nan)
    n[res["cell"]] = res["n"]
    sd[res["cell"]] = np.ma.filled(res["sd"], np.nan)
    return ri_from(n, sd, g["min_points"])


def polars_group_by(df, g):
    cols, rows = g["cols"], g["rows"]
    x0, y0 = g["origin_m"]
    s = g["cell_m"]
    c = ((pl.col("x") - pl.lit(x0, pl.Float32)) / pl.lit(s, pl.Float32)).floor().cast(pl.Int64)
    r = ((pl.col("y") - pl.lit(y0, pl.Float32)) / pl.lit(s, pl.Float32)).floor().cast(pl.Int64)
    res = (
        df.lazy()
        .with_columns(c.alias("c"), r.alias("r"))
        .filter((pl.col("c") >= 0) & (pl.col("c") < cols) & (pl.col("r") >= 0) & (pl.col("r") < rows))
        .group_by((pl.col("r") * cols + pl.col("c")).alias("cell"))
        .agg(pl.len().alias("n"), pl.col("z").std().alias("sd"))
        .collect()
    )
    n = np.zeros(cols * rows)
    sd = np.full(cols * rows, np.nan)
    cell = res["cell"].to_numpy()
    n[cell] = res["n"].to_numpy()
    sd[cell] = res["sd"].to_numpy()
    return ri_from(n, sd, g["min_points"])


def best_of(reps, f):
    best, out = float("inf"), None
    for _ in range(reps):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def agree(name, ri_peer, ri_ours):
    """Fails the run unless the peer's RI grid is ri-core's, cell by cell: the same
    cells valid (a point exactly on an edge may land differently in a peer that bins
    in f64, so a few cells may differ) and RI within 1e-3 relative."""
    both = np.isfinite(ri_peer) & np.isfinite(ri_ours)
    valid_differ = int(np.sum(np.isfinite(ri_peer) != np.isfinite(ri_ours)))
    rel = np.abs(ri_peer[both] - ri_ours[both]) / np.maximum(ri_ours[both], 1e-9)
    worst = float(rel.max()) if rel.size else 0.0
    # Within a cell's count, a single point moved by f64 binning changes σ by up to
    # ~1/n; such cells are allowed, up to 0.1 % of the cells.
    off = int(np.sum(rel > 1e-3))
    if both.sum() == 0 or valid_differ + off > max(3, ri_ours.size // 1000):
        sys.exit(f"{name}: RI differs from ri-core: {valid_differ} cells differ in validity, "
                 f"{off} by > 1e-3 (worst {worst:.2e}) of {int(both.sum())}")
    return {"cells_compared": int(both.sum()), "worst_rel_diff": worst,
            "cells_differing": valid_differ + off}


def main():
    dir_ = sys.argv[1]
    reps = int(sys.argv[sys.argv.index("--reps") + 1]) if "--reps" in sys.argv else 5
    with open(os.path.join(dir_, "ri.json")) as f:
        ri = json.load(f)
    threads = os.cpu_count()
    con = duckdb.connect()
    con.execute(f"SET threads = {threads}")
    out = {"versions": {"numpy": np.__version__, "scipy": scipy.__version__,
                        "duckdb": duckdb.__version__, "polars": pl.__version__,
                        "python": sys.version.split()[0]},
           "threads": {"numpy": 1, "scipy": 1, "duckdb": threads,
                       "polars": pl.thread_pool_size()},
           "grids": {}}
    for name, g in ri["grids"].items():
        x, y, z, ri_ours = load(dir_, g)
        df = pl.DataFrame({"x": x, "y": y, "z": z})
        peers = {
            "numpy": lambda: numpy_bincount(x, y, z, g),
            "scipy": lambda: scipy_binned(x, y, z, g),
            "duckdb": lambda: duckdb_group_by(con, x, y, z, g),
            "polars": lambda: polars_group_by(df, g),
        }
        res = {}
        for peer, f in peers.items():
            t, ri_peer = best_of(reps, f)
            res[peer] = {"s": t, **agree(f"{name}/{peer}", ri_peer, ri_ours)}
            print(f"{name:>5} {peer:>7}: {g['points'] / t / 1e6:7.1f} M points/s "
                  f"(RI vs ri-core: {res[peer]['cells_compared']} cells, "
                  f"{res[peer]['cells_differing']} differ, worst {res[peer]['worst_rel_diff']:.1e})",
                  flush=True)
        out["grids"][name] = res
    with open(os.path.join(dir_, "peers.json"), "w") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
