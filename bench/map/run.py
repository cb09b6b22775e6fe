"""`ri map` against laspy + numpy on the same survey: wall time, peak RSS, same answer.

    python run.py --ri target/release/ri --dir target/bench-map [--points N] [--big N]

Makes the survey once (gen_survey.py; cached in --dir by point count), then for LAS
and LAZ runs `ri map FILE --cell 1 --csv` and reference_numpy.py, best of --runs.
Every ri map is checked cell by cell against the reference (counts identical, std
within 1e-6 relative); any difference fails the run after the table is printed.
--big N adds ri alone on an N-point LAS (the numpy script would need ~60 B/point:
12 GB at 200 M).
"""

import argparse
import csv
import math
import os
import subprocess
import sys
import time

import laspy

HERE = os.path.dirname(os.path.abspath(__file__))
CELL_M = 1.0
STD_REL_TOL = 1e-6


def survey(directory, points, formats):
    """Paths of the cached survey files, generating the missing ones in one pass."""
    paths = {f: os.path.join(directory, f"survey-{points // 1_000_000}M.{f}") for f in formats}
    missing = {f: p for f, p in paths.items() if not os.path.exists(p)}
    if missing:
        print(f"generating {points:,} points -> {', '.join(missing.values())}")
        os.makedirs(directory, exist_ok=True)
        subprocess.run([sys.executable, os.path.join(HERE, "gen_survey.py"), str(points)]
                       + [a for f, p in missing.items() for a in (f"--{f}", p)], check=True)
    return paths


def measure(cmd, log_path):
    """Wall seconds and peak RSS (MB) of one run of cmd. GNU time reads the peak RSS:
    a child forked from this script would count the script's pages in its own peak."""
    rss_path = log_path + ".rss"
    with open(log_path, "w") as log:
        start = time.perf_counter()
        done = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", rss_path, *cmd],
                              stdout=log, stderr=subprocess.STDOUT)
        wall_s = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"failed (exit {done.returncode}): {' '.join(cmd)}; see {log_path}")
    with open(rss_path) as f:
        return wall_s, int(f.read().split()[-1]) / 1024  # GNU time reports KiB


def best_of(runs, cmd, log_path):
    """Fastest wall time and the largest peak RSS over the runs."""
    results = [measure(cmd, log_path) for _ in range(runs)]
    return min(w for w, _ in results), max(r for _, r in results)


def read_cells(path):
    """{(cell x, cell y): (count, std string, state)} for non-empty cells, by column name."""
    with open(path, newline="") as f:
        rows = csv.DictReader(f)
        missing = {"x_m", "y_m", "count", "std_m", "state"} - set(rows.fieldnames or ())
        if missing:
            sys.exit(f"{path}: no column {', '.join(sorted(missing))}")
        cells = {}
        for r in rows:
            if int(r["count"]) > 0:
                key = (math.floor(float(r["x_m"]) / CELL_M), math.floor(float(r["y_m"]) / CELL_M))
                cells[key] = (int(r["count"]), r["std_m"], r["state"])
    return cells


def parse_std(s):
    return float(s) if s not in ("", "nan") else math.nan


def std_agrees(ri_s, ref_s):
    """Within STD_REL_TOL of the reference, plus half a unit of the last digit ri printed
    (its CSV has a fixed number of decimals; the reference prints more)."""
    ri, ref = parse_std(ri_s), parse_std(ref_s)
    if math.isnan(ri) or math.isnan(ref):
        return math.isnan(ri) and math.isnan(ref)
    decimals = len(ri_s) - ri_s.index(".") - 1 if "." in ri_s else 0
    return abs(ri - ref) <= STD_REL_TOL * abs(ref) + 0.5 * 10.0 ** -decimals


def cross_check(ri_csv, ref_csv):
    """Problem lines (empty when ri's map is the reference's)."""
    ri, ref = read_cells(ri_csv), read_cells(ref_csv)
    bad = {"cells only in ri": [k for k in ri if k not in ref],
           "cells only in the reference": [k for k in ref if k not in ri],
           "count differs": [], "std differs": [], "state differs": []}
    for k in ri.keys() & ref.keys():
        (n, s, st), (n_ref, s_ref, st_ref) = ri[k], ref[k]
        if n != n_ref:
            bad["count differs"].append((k, n, n_ref))
            continue
        if n >= 2 and not std_agrees(s, s_ref):
            bad["std differs"].append((k, s, s_ref))
        if st != st_ref:
            bad["state differs"].append((k, st, st_ref))
    rel = lambda d: abs(parse_std(d[1]) / parse_std(d[2]) - 1)
    bad["std differs"].sort(key=rel, reverse=True)  # the worst first, as examples
    lines = [f"{len(v):,} {what} (of {len(ref):,}), e.g. {v[:3]}" for what, v in bad.items() if v]
    if bad["std differs"]:
        lines.append(f"largest relative std difference {rel(bad['std differs'][0]):.1e}")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ri", required=True)
    ap.add_argument("--dir", required=True)
    ap.add_argument("--points", type=int, default=20_000_000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--big", type=int, default=0, help="also ri alone on this many points")
    args = ap.parse_args()
    out = lambda name: os.path.join(args.dir, name)

    rows, failures = [], []
    for fmt, path in survey(args.dir, args.points, ["las", "laz"]).items():
        n = laspy.open(path).header.point_count
        ri_csv, ref_csv = out(f"ri-{fmt}.csv"), out(f"numpy-{fmt}.csv")
        print(f"{fmt}: ri map ...", flush=True)
        ri = best_of(args.runs, [args.ri, "map", path, "--cell", str(CELL_M), "--csv", ri_csv,
                                 "--quiet"], out(f"ri-{fmt}.log"))
        print(f"{fmt}: laspy + numpy ...", flush=True)
        ref = best_of(args.runs, [sys.executable, os.path.join(HERE, "reference_numpy.py"),
                                  path, ref_csv, "--cell", str(CELL_M)], out(f"numpy-{fmt}.log"))
        rows += [(fmt, "ri map", n, *ri), (fmt, "laspy+numpy", n, *ref)]
        failures += [f"{fmt}: {p}" for p in cross_check(ri_csv, ref_csv)]

    if args.big:
        path = survey(args.dir, args.big, ["las"])["las"]
        n = laspy.open(path).header.point_count
        big_csv = out("ri-big.csv")
        print(f"big las: ri map on {n:,} points ...", flush=True)
        rows.append(("las big", "ri map", n, *best_of(args.runs, [
            args.ri, "map", path, "--cell", str(CELL_M), "--csv", big_csv, "--quiet"],
            out("ri-big.log"))))
        mapped = sum(c for c, _, _ in read_cells(big_csv).values())
        if mapped != n:
            failures.append(f"big las: the map counts {mapped:,} points, the file has {n:,}")

    load = os.getloadavg()[0]
    print(f"\n{os.cpu_count()} CPUs (load {load:.1f}), best of {args.runs} runs (peak RSS: the largest)")
    print(f"{'format':<8} {'tool':<12} {'points':>12} {'wall s':>8} {'peak RSS MB':>12} {'Mpoints/s':>10}")
    for fmt, tool, n, wall_s, rss_mb in rows:
        print(f"{fmt:<8} {tool:<12} {n:>12,} {wall_s:>8.2f} {rss_mb:>12.0f} {n / wall_s / 1e6:>10.1f}")
    for (fmt, _, _, t_ri, m_ri), (_, _, _, t_np, m_np) in zip(rows[0:4:2], rows[1:4:2]):
        print(f"{fmt}: laspy+numpy / ri  time x{t_np / t_ri:.1f}, peak RSS x{m_np / m_ri:.1f}")
    if args.big:
        rss_mb = rows[-1][4]
        print(f"big las: ri peak RSS {rss_mb:.0f} MB, target <= 300 MB: "
              f"{'met' if rss_mb <= 300 else 'NOT met'}")
    if failures:
        print("\nCHECK FAILED:", *failures, sep="\n  ")
        sys.exit(1)
    print("cross-check: ri map = the numpy reference on every cell (count, std, state)")


if __name__ == "__main__":
    main()
