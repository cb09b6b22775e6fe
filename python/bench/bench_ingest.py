"""ri.Grid.ingest beside numpy bincount and scipy binned_statistic_2d, on the same
arrays in one process (make bench-python). Prints points per second and the ratios,
and cross-checks the three results so a fast wrong answer cannot pass."""

import os
import sys
import time

import numpy as np

import ri

N = int(os.environ.get("RI_BENCH_POINTS", 4_000_000))
COLS, ROWS, CELL = 100, 100, 0.05
REPEATS = 5


def best(f):
    times = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def numpy_bincount(pts):
    # What a numpy user writes: cell index, then count, Σz and Σz² per cell (f64).
    c = np.floor(pts[:, 0] / CELL).astype(np.int64)
    r = np.floor(pts[:, 1] / CELL).astype(np.int64)
    ok = (c >= 0) & (c < COLS) & (r >= 0) & (r < ROWS)
    flat = r[ok] * COLS + c[ok]
    z = pts[ok, 2].astype(np.float64)
    n = np.bincount(flat, minlength=COLS * ROWS)
    s = np.bincount(flat, weights=z, minlength=COLS * ROWS)
    s2 = np.bincount(flat, weights=z * z, minlength=COLS * ROWS)
    with np.errstate(invalid="ignore", divide="ignore"):
        var = (s2 - s * s / n) / (n - 1)
    return n.reshape(ROWS, COLS), np.sqrt(np.maximum(var, 0)).reshape(ROWS, COLS)


def scipy_binned(pts):
    from scipy.stats import binned_statistic_2d

    edges_x = np.arange(COLS + 1) * CELL
    edges_y = np.arange(ROWS + 1) * CELL
    # binned_statistic_2d's first axis is x; transpose to (rows, cols).
    std = binned_statistic_2d(pts[:, 0], pts[:, 1], pts[:, 2], "std", bins=[edges_x, edges_y])
    return std.statistic.T


def main():
    rng = np.random.default_rng(1)
    pts = np.empty((N, 3), np.float32)
    pts[:, 0] = rng.uniform(0, COLS * CELL, N)
    pts[:, 1] = rng.uniform(0, ROWS * CELL, N)
    pts[:, 2] = 0.2 * pts[:, 0] + rng.normal(0, 0.02, N)

    def ri_ingest():
        g = ri.Grid(COLS, ROWS, cell_size=CELL, origin=(0.0, 0.0), min_points=2)
        g.ingest(pts)
        return g

    t_ri, g = best(ri_ingest)
    t_np, (n_np, std_np) = best(lambda: numpy_bincount(pts))
    # The same points in scan order (rows of the sensor or of a LAS file: neighbours
    # fall in the same cell), which is how real clouds arrive.
    scan = np.ascontiguousarray(pts[np.lexsort((pts[:, 0], np.floor(pts[:, 1] / CELL)))])

    def ri_scan():
        g = ri.Grid(COLS, ROWS, cell_size=CELL, origin=(0.0, 0.0), min_points=2)
        g.ingest(scan)
        return g

    t_ri_scan, g_scan = best(ri_scan)
    t_np_scan, (n_scan, _) = best(lambda: numpy_bincount(scan))
    assert np.array_equal(g_scan.count(), n_scan) and np.array_equal(n_scan, n_np)
    try:
        import scipy  # noqa: F401

        t_sp, std_sp = best(lambda: scipy_binned(pts))
    except ImportError:
        t_sp, std_sp = None, None

    # Cross-checks: counts exact; σ agree (scipy's is ddof 0, rescaled).
    assert np.array_equal(g.count(), n_np), "ri and numpy disagree on counts"
    worst = float(np.nanmax(np.abs(g.std() - std_np)))
    assert worst < 1e-5, f"ri and numpy σ differ by {worst}"
    if std_sp is not None:
        # scipy puts a float32 point that rounds onto a float64 edge in the other cell;
        # compare the cells whose counts agree (outside the timing).
        from scipy.stats import binned_statistic_2d

        edges = [np.arange(COLS + 1) * CELL, np.arange(ROWS + 1) * CELL]
        n_sp = binned_statistic_2d(pts[:, 0], pts[:, 1], None, "count", bins=edges).statistic.T
        same = n_sp == n_np
        assert same.mean() > 0.99, "ri and scipy disagree on most counts"
        n = n_np.astype(np.float64)
        sp = std_sp * np.sqrt(n / (n - 1))
        assert float(np.nanmax(np.abs(g.std() - sp)[same])) < 1e-5, "ri and scipy σ differ"

    try:
        from threadpoolctl import threadpool_info

        blas = ", ".join(sorted({i.get("internal_api", "?") for i in threadpool_info()}))
    except ImportError:
        blas = "n/a"
    print(f"{N} points, {COLS} x {ROWS} cells of {CELL} m, best of {REPEATS}; "
          f"numpy {np.__version__}, load {os.getloadavg()[0]:.1f}, blas {blas}")
    print(f"{'random order':34} {'time (ms)':>10} {'Mpoints/s':>10} {'ri is':>8}")
    rows = [("ri.Grid.ingest (float32, C order)", t_ri),
            ("numpy bincount (count, Σz, Σz²)", t_np)]
    if t_sp is not None:
        rows.append(("scipy binned_statistic_2d std", t_sp))
    for name, t in rows:
        print(f"{name:34} {t * 1e3:10.1f} {N / t / 1e6:10.1f} {t / t_ri:7.1f}x")
    print("scan order")
    for name, t in [("ri.Grid.ingest (float32, C order)", t_ri_scan),
                    ("numpy bincount (count, Σz, Σz²)", t_np_scan)]:
        print(f"{name:34} {t * 1e3:10.1f} {N / t / 1e6:10.1f} {t / t_ri_scan:7.1f}x")
    print(f"worst |σ_ri − σ_numpy| = {worst:.2e} m")


if __name__ == "__main__":
    sys.exit(main())
