#!/usr/bin/env python3
"""Turns tests/golden/vectors.json into a C header (C99 and C++17), so the C and C++
tests check exactly the numbers the Rust tests read, with nothing copied by hand.

usage: golden_to_c.py vectors.json out.h
"""
import json
import math
import sys

STATES = {"empty": 0, "too_few": 1, "valid": 2}


def flt(v):
    if v is None:
        return "NAN"
    if v == "inf":
        return "INFINITY"
    if v == "-inf":
        return "-INFINITY"
    v = float(v)
    assert math.isfinite(v)
    # repr() round-trips the double; the points are f32 values, so the float literal
    # converts exactly.
    return repr(v) + "f"


def dbl(v):
    return repr(float(v)) if v is not None else "NAN"


def transform(t):
    x, y, z = t["translation_m"]
    return "{%s, %s, %s, %s, %s, %s}" % (
        dbl(x), dbl(y), dbl(z), dbl(t["roll_rad"]), dbl(t["pitch_rad"]), dbl(t["yaw_rad"]))


def main():
    src, dst = sys.argv[1], sys.argv[2]
    with open(src) as f:
        doc = json.load(f)
    out = []
    w = out.append
    w("/* Generated from %s by tests/c/golden_to_c.py; do not edit. */" % src)
    w("#ifndef RI_GOLDEN_H\n#define RI_GOLDEN_H\n#include <math.h>\n#include <stddef.h>\n")
    w("typedef struct golden_cell { unsigned col, row, count; int state; double mean_m, std_m, ri; } golden_cell;")
    w("/* translation x, y, z (m), roll, pitch, yaw (rad) */")
    w("typedef struct golden_transform { double t[6]; } golden_transform;")
    w("typedef struct golden_case {\n  const char *name;\n  float cell_size_m, clearance_m;\n"
      "  unsigned min_points, cols, rows;\n  float origin_m[2];\n  golden_transform extrinsics, pose;\n"
      "  const float *xyz; size_t n_points;\n"
      "  unsigned long long points_in, non_finite, out_of_grid, accepted;\n"
      "  const golden_cell *cells; size_t n_cells;\n} golden_case;\n")
    tol = doc["tolerance"]
    w("static const double GOLDEN_RI_REL = %s;" % dbl(tol["ri_rel"]))
    w("static const double GOLDEN_STD_REL = %s;" % dbl(tol["std_rel"]))
    w("static const double GOLDEN_MEAN_ABS_M = %s;\n" % dbl(tol["mean_abs_m"]))
    for i, c in enumerate(doc["cases"]):
        pts = c["points_xyz_m"]
        assert len(pts) % 3 == 0
        w("static const float golden_xyz_%d[%d] = {" % (i, len(pts)))
        for k in range(0, len(pts), 6):
            w("  " + ", ".join(flt(v) for v in pts[k:k + 6]) + ",")
        w("};")
        w("static const golden_cell golden_cells_%d[%d] = {" % (i, len(c["cells"])))
        for e in c["cells"]:
            w("  {%d, %d, %d, %d, %s, %s, %s}," % (
                e["col"], e["row"], e["count"], STATES[e["state"]],
                dbl(e.get("mean_m")), dbl(e.get("std_m")), dbl(e.get("ri"))))
        w("};")
    w("static const golden_case golden_cases[%d] = {" % len(doc["cases"]))
    for i, c in enumerate(doc["cases"]):
        cfg, st = c["config"], c["stats"]
        w("  {\"%s\", %sf, %sf, %d, %d, %d, {%s, %s}, {%s}, {%s}, golden_xyz_%d, %d, %dULL, %dULL, %dULL, %dULL, golden_cells_%d, %d}," % (
            c["name"], repr(float(cfg["cell_size_m"])), repr(float(cfg["clearance_m"])), cfg["min_points"],
            c["cols"], c["rows"], flt(c["origin_m"][0]), flt(c["origin_m"][1]),
            transform(c["extrinsics"]), transform(c["pose"]), i, len(c["points_xyz_m"]) // 3,
            st["points_in"], st["non_finite"], st["out_of_grid"], st["accepted"], i, len(c["cells"])))
    w("};")
    w("static const size_t golden_case_count = %d;\n" % len(doc["cases"]))
    w("#endif /* RI_GOLDEN_H */")
    with open(dst, "w") as f:
        f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
