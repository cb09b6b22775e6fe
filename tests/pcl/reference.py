#!/usr/bin/env python3
"""Independent f64 check of examples/pcl's output (used by `make test-pcl`).

Reads the PCD file itself (binary or ascii, float x y z; not through PCL or ri), places
each point in the map by the file's VIEWPOINT in f64, bins it on the world lattice
floor(x / cell), and computes each cell's n, mean, two-pass sample std (n - 1) and
RI = std / h. Then checks the example's printed lines: every printed cell exists with
the same n, RI, mean, std and 95 % step height (2 * 1.959964 * std), the printed RIs
are the reference's largest ones in order, and the summary line's counts agree.

usage: reference.py CLOUD.pcd CELL_M CLEARANCE_M TOP < example-output
"""
import math
import re
import struct
import sys

MIN_POINTS = 30
REL_TOL = 2e-4  # float32 accumulation and transform against f64
ABS_TOL_M = 2e-5


def read_pcd(path):
    with open(path, "rb") as f:
        data = f.read()
    header, fields, pos = {}, None, 0
    while True:
        end = data.index(b"\n", pos)
        line = data[pos:end].decode("ascii").strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *rest = line.split()
        header[key] = rest
        if key == "DATA":
            break
    fields = header["FIELDS"]
    assert header["TYPE"] == ["F"] * len(fields) and header["SIZE"] == ["4"] * len(fields), header
    n = int(header["POINTS"][0])
    ix = [fields.index(a) for a in "xyz"]
    if header["DATA"] == ["binary"]:
        rec = struct.Struct("<%df" % len(fields))
        rows = [rec.unpack_from(data, pos + i * rec.size) for i in range(n)]
    else:
        assert header["DATA"] == ["ascii"], header["DATA"]
        rows = [tuple(map(float, l.split())) for l in data[pos:].decode("ascii").splitlines() if l.strip()]
    vp = [float(v) for v in header.get("VIEWPOINT", ["0", "0", "0", "1", "0", "0", "0"])]
    return [(r[ix[0]], r[ix[1]], r[ix[2]]) for r in rows], vp


def rotation(w, x, y, z):
    s = 1.0 / (w * w + x * x + y * y + z * z)  # PCL normalises too
    return [
        [1 - 2 * s * (y * y + z * z), 2 * s * (x * y - w * z), 2 * s * (x * z + w * y)],
        [2 * s * (x * y + w * z), 1 - 2 * s * (x * x + z * z), 2 * s * (y * z - w * x)],
        [2 * s * (x * z - w * y), 2 * s * (y * z + w * x), 1 - 2 * s * (x * x + y * y)],
    ]


def main(path, cell_m, clearance_m, top):
    points, vp = read_pcd(path)
    t, r = vp[:3], rotation(*vp[3:])
    cells, non_finite = {}, 0
    for p in points:
        if not all(math.isfinite(v) for v in p):
            non_finite += 1
            continue
        m = [sum(r[i][j] * p[j] for j in range(3)) + t[i] for i in range(3)]
        cells.setdefault((math.floor(m[0] / cell_m), math.floor(m[1] / cell_m)), []).append(m[2])
    ref = {}
    for key, z in cells.items():
        if len(z) < MIN_POINTS:
            continue
        mean = sum(z) / len(z)
        std = math.sqrt(sum((v - mean) ** 2 for v in z) / (len(z) - 1))
        ref[key] = (len(z), std / clearance_m, mean, std)
    ranked = sorted(ref.values(), key=lambda c: -c[1])

    out = sys.stdin.read()
    print(out, end="")
    failures, failed_items = [], set()
    m = re.search(r"(\d+) points, (\d+) accepted, (\d+) non-finite;.* (\d+) valid", out)
    want = (len(points), len(points) - non_finite, non_finite, len(ref))
    got = tuple(int(g) for g in m.groups()) if m else None
    if got != want:
        failed_items.add("summary")
        failures.append(f"summary (points, accepted, non-finite, valid) = {got}, reference {want}")
    lines = [l.split() for l in out.splitlines() if l and not l.startswith("#")]
    if len(lines) != min(top, len(ref)):
        failed_items.add("lines")
        failures.append(f"{len(lines)} cells printed, want {min(top, len(ref))}")
    close = lambda a, b: abs(a - b) <= REL_TOL * abs(b) + 1e-9
    checks = 2 + len(lines)  # the summary line, the number of lines, each printed cell
    for rank, l in enumerate(lines):
        before = len(failures)
        x_m, y_m, n, ri, mean_m, std_m, step_m = float(l[1]), float(l[2]), int(l[3]), *map(float, l[4:8])
        key = (math.floor(x_m / cell_m), math.floor(y_m / cell_m))
        if abs((key[0] + 0.5) * cell_m - x_m) > 1e-3 or abs((key[1] + 0.5) * cell_m - y_m) > 1e-3:
            failures.append(f"rank {rank + 1}: ({x_m}, {y_m}) is not a cell centre")
        if key not in ref:
            failures.append(f"rank {rank + 1}: cell at ({x_m}, {y_m}) is not valid in the reference")
            failed_items.add(rank)
            continue
        rn, rri, rmean, rstd = ref[key]
        if n != rn or not close(ri, rri) or abs(mean_m - rmean) > ABS_TOL_M or not close(std_m, rstd):
            failures.append(f"rank {rank + 1} ({x_m}, {y_m}): n {n} ri {ri} mean {mean_m} std {std_m}; "
                            f"reference n {rn} ri {rri:.6f} mean {rmean:.6f} std {rstd:.6f}")
        if not abs(step_m - 2 * 1.959964 * rstd) <= 1e-3 * step_m:
            failures.append(f"rank {rank + 1}: step {step_m}, reference {2 * 1.959964 * rstd:.6f}")
        # In order: the rank-th largest reference RI (near-equal RIs may swap places).
        if not close(rri, ranked[rank][1]):
            failures.append(f"rank {rank + 1}: RI {rri:.6f} but the reference's rank {rank + 1} is {ranked[rank][1]:.6f}")
        if len(failures) > before:
            failed_items.add(rank)
    for f in failures:
        print("FAIL", f)
    print(f"pcl-example: {checks - len(failed_items)} passed, {len(failed_items)} failed "
          f"({len(lines)} roughest of {len(ref)} valid cells, {len(points)} points)")
    return 1 if failures or not lines else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4])))
