"""Shared helpers: an independent numpy float64 two-pass reference, `ri map` runs,
and the test data location (../shared/data beside the repository)."""

import csv
import os
import pathlib
import subprocess

import numpy as np
import pytest


def reference_cells(col, row, z, cols, rows):
    """Counts, mean and sample σ (n − 1) per cell, float64 two-pass (mean first,
    then the squared deviations from it): the textbook formula, not a streaming one.
    `col`, `row` are integer cell indices (already decided), `z` float64."""
    flat = np.asarray(row, np.int64) * cols + np.asarray(col, np.int64)
    n = np.bincount(flat, minlength=cols * rows).astype(np.int64)
    s = np.bincount(flat, weights=z, minlength=cols * rows)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s / n
        dev2 = np.bincount(flat, weights=(z - mean[flat]) ** 2, minlength=cols * rows)
        std = np.sqrt(dev2 / (n - 1))
    std[n < 2] = np.nan
    mean[n < 1] = np.nan
    shape = (rows, cols)
    return n.reshape(shape), mean.reshape(shape), std.reshape(shape)


def data_dir() -> pathlib.Path:
    """The shared test data: $RI_TEST_DATA (set by make test-python), else
    ../shared/data beside the repository."""
    env = os.environ.get("RI_TEST_DATA")
    if env:
        return pathlib.Path(env)
    return pathlib.Path(__file__).resolve().parents[3] / "shared" / "data"


def ri_bin() -> str:
    """The `ri` CLI (make test-python builds it and sets $RI_BIN). A missing binary
    fails the test that needs it."""
    path = os.environ.get("RI_BIN") or str(
        pathlib.Path(__file__).resolve().parents[2] / "target" / "debug" / "ri"
    )
    assert os.access(path, os.X_OK), f"the ri CLI is not built at {path} (run make test-python)"
    return path


def ri_map_csv(path, tmp_path, *args):
    """Runs `ri map FILE --csv` and returns its cells as a dict (col, row) -> record."""
    out = tmp_path / (pathlib.Path(path).name + ".ri-map.csv")
    subprocess.run(
        [ri_bin(), "map", str(path), "--quiet", "--csv", str(out), *map(str, args)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    cells = {}
    with open(out, newline="") as f:
        for r in csv.DictReader(f):
            cells[(int(r["col"]), int(r["row"]))] = r
    return cells


def assert_map_equals_cli(m, cli_cells, std_tol=1e-9):
    """A ri.Map against `ri map --csv` output: same cells, counts exact, σ and mean
    to `std_tol`, same states."""
    assert m.cols * m.rows == len(cli_cells)
    count, std, mean, state = m.count(), m.std(), m.mean(), m.state()
    names = {0: "empty", 1: "too_few", 2: "valid"}
    worst = 0.0
    for (col, row), r in cli_cells.items():
        assert count[row, col] == int(r["count"]), (col, row)
        assert names[int(state[row, col])] == r["state"], (col, row)
        if r["std_m"]:
            d = abs(std[row, col] - float(r["std_m"]))
            worst = max(worst, d)
            assert d <= std_tol, (col, row, std[row, col], r["std_m"])
            assert abs(mean[row, col] - float(r["mean_m"])) <= 1e-9
        else:
            assert np.isnan(std[row, col])
    return worst


@pytest.fixture(scope="session")
def topography_laz() -> pathlib.Path:
    path = data_dir() / "Topography.laz"
    # Missing data is a failure, never a skip.
    assert path.is_file(), f"test data missing: {path}"
    return path
