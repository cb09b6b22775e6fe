"""make bench: the table. Reads ri.json (ri-core, the plain read, the SR4000 frame,
all cores, stack, bytes per cell), peers.json and wasm.json from DIR; measures the
firmware ELF files given with --elf (GNU size -A: .text + .rodata, what goes to
flash besides initialised data); prints Markdown.

    python report.py DIR LOAD_BEFORE [--elf LABEL=PATH ...]
"""

import json
import os
import platform
import shutil
import subprocess
import sys

import thumb_stack

# Entry points whose worst-case stack the report gives, per firmware image.
STACK_ENTRIES = {
    "footprint": ["_start"],
    "footprint_ffi": ["ri_grid_ingest", "ri_grid_copy_ri", "ri_grid_summary",
                      "ri_grid_advise_speed", "ri_grid_set_config",
                      "ri_tracked_grid_ingest_with_noise", "ri_tracked_grid_end_frame",
                      "ri_tracked_grid_copy_terrain_ri"],
}


def flash_bytes(path):
    """.text + .rodata of an ELF, from binutils' `size -A` (any ELF architecture)."""
    out = subprocess.run(["size", "-A", path], check=True, capture_output=True, text=True).stdout
    sections = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sections[parts[0]] = int(parts[1])
    return sections.get(".text", 0), sections.get(".rodata", 0), sections.get(".data", 0)


def load(dir_, name):
    path = os.path.join(dir_, name)
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def mps(points, s):
    return points / s / 1e6


def main():
    dir_, load_before = sys.argv[1], sys.argv[2]
    ri, peers, wasm = load(dir_, "ri.json"), load(dir_, "peers.json"), load(dir_, "wasm.json")
    elves = [a.split("=", 1) for a in sys.argv[3:] if "=" in a]
    load_after = " ".join(open("/proc/loadavg").read().split()[:3])
    print()
    print(f"Machine: {cpu_model()}, {os.cpu_count()} cores; load average "
          f"{load_before} before, {load_after} after (1, 5, 15 min).")
    if peers:
        v = peers["versions"]
        print(f"Peers: numpy {v['numpy']}, scipy {v['scipy']}, DuckDB {v['duckdb']} "
              f"({peers['threads']['duckdb']} threads), Polars {v['polars']} "
              f"({peers['threads']['polars']} threads), Python {v['python']}"
              + (f"; wasm in Node {wasm['node']}" if wasm else "") + ".")
    print(f"Best of {ri['reps']} (the frame: best of {ri['reps'] * 200}); M points/s, wall clock; "
          "ri-core single-threaded, ingest (transform included) + RI read-out.")
    print()
    head = ["grid", "ri-core", "ri-core (CPU time)", "ri, run-time dispatch (1 thread)",
            "ri-core, all cores", "plain read (ceiling)",
            "cell update alone, cell given: sums / Welford (floors) / Welford cache-blocked"
            " / ri's own (dispatched)",
            "numpy bincount", "scipy binned_statistic_dd", "DuckDB GROUP BY", "Polars group_by",
            "wasm (Node)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    ratios = []
    for name, g in ri["grids"].items():
        n = g["points"]
        ours = mps(n, g["ri_core_s"])
        row = [f"{g['cols']} × {g['rows']} cells of {g['cell_m']:g} m, {n / 1e6:g} M points",
               f"**{ours:.1f}**", f"{mps(n, g['ri_core_cpu_s']):.1f}"]
        # The hosted crate's ingest (ri::ingest_xyz: AVX-512 or AVX2 code where the
        # CPU has it, the same cells bit for bit, checked by the bench before it is
        # timed); on an AVX-512 CPU the AVX2 code too, what AVX2-only CPUs run.
        disp = g.get("dispatch")
        wide = mps(n, disp["s"]) if disp else None
        avx2 = f"; Avx2 {mps(n, disp['avx2_s']):.1f}" if disp and disp.get("avx2_s") else ""
        row.append(f"**{wide:.1f}** ({disp['isa']}{avx2})" if disp else "–")
        par = g.get("parallel")
        row.append(f"{mps(n, par['s']):.1f} ({par['threads']} threads)" if par else "–")
        ceiling = mps(n, g["plain_read_s"])
        row.append(f"{ceiling:.0f}")
        r = [f"{name}: ri / ceiling {ours / ceiling:.2f}"
             + (f" ({disp['isa']} dispatch {wide / ceiling:.2f})" if disp else "")]
        floor = g.get("update_floor_s")
        if floor:
            sums, welford = mps(n, floor["sums"]), mps(n, floor["welford"])
            # What the memory system leaves for everything else: a binning that
            # updates a 16-byte cell per point in input order cannot pass the first
            # two. The third is one way of sorting the points by band of cells first
            # (a counting sort), a reference point for reordering, not a bound. A
            # grid of one band (2^16 cells, in cache anyway) gains nothing from
            # sorting: "–".
            # The fourth: ri's own block update (the dispatched code, which on
            # AVX-512 updates sixteen cells at once, so it may pass the scalar
            # floors), the cells given: the dispatched job against it says what the
            # transform, the binning and the read of the input cost.
            own = mps(n, floor["ri_dispatched"]) if "ri_dispatched" in floor else None
            own_cell = f" / {own:.0f}" if own else " / –"
            own_ratio = (f", dispatch / ri's own update alone {wide / own:.2f}"
                         if own and disp else "")
            if g["cols"] * g["rows"] > 1 << 16:
                blocked = mps(n, floor["welford_blocked"])
                row.append(f"{sums:.0f} / {welford:.0f} / {blocked:.0f}{own_cell}")
                r.append(f"ri / update floor {ours / sums:.2f} (sums), {ours / welford:.2f} "
                         f"(Welford), {ours / blocked:.2f} (Welford cache-blocked)" + own_ratio)
            else:
                row.append(f"{sums:.0f} / {welford:.0f} / –{own_cell}")
                r.append(f"ri / update floor {ours / sums:.2f} (sums), {ours / welford:.2f} "
                         "(Welford)" + own_ratio)
        else:
            row.append("–")
        for peer in ["numpy", "scipy", "duckdb", "polars"]:
            if peers and name in peers["grids"]:
                p = mps(n, peers["grids"][name][peer]["s"])
                row.append(f"{p:.1f}")
                r.append(f"ri / {peer} {ours / p:.1f}×"
                         + (f" (dispatch {wide / p:.1f}×)" if disp else ""))
            else:
                row.append("–")
        if wasm and name in wasm["grids"]:
            w = mps(n, wasm["grids"][name]["s"])
            row.append(f"{w:.1f}")
            r.append(f"wasm / native {w / ours:.2f}")
        else:
            row.append("–")
        if par:
            # ingest_xyz_parallel's threads run the dispatched code: compare with it.
            one = disp["s"] if disp else g["ri_core_s"]
            r.append(f"all cores / one {one / par['s']:.2f}×")
            if "independent_chunks_s" in par:
                # The machine's limit for this split: per-thread grids made beforehand,
                # no merge.
                r.append(f"independent chunks / one {one / par['independent_chunks_s']:.2f}×")
        print("| " + " | ".join(row) + " |")
        ratios.append(", ".join(r))
    print()
    for line in ratios:
        print("- " + line)
    f = ri["frame"]
    frame_ms = f["ri_core_s"] * 1e3
    line = (f"- one SR4000 frame ({f['points']} points in pixel order, {f['cols']} × {f['rows']} "
            f"cells of {f['cell_m']:g} m): {frame_ms:.3f} ms = {frame_ms / 20 * 100:.2f} % of the "
            f"20 ms frame period")
    if "dispatch" in f:
        d_ms = f["dispatch"]["s"] * 1e3
        line += (f"; {f['dispatch']['isa']} dispatch {d_ms:.3f} ms = {d_ms / 20 * 100:.2f} % of "
                 "the period")
        if f["dispatch"].get("avx2_s"):
            line += f" (Avx2 {f['dispatch']['avx2_s'] * 1e3:.3f} ms)"
    if wasm and "frame" in wasm["grids"]:
        w = wasm["grids"]["frame"]["s"] * 1e3
        line += f"; wasm {w:.3f} ms (wasm / native {frame_ms / w:.2f})"
    print(line)
    if elves:
        print()
        print('Firmware footprint (thumbv7em-none-eabihf, opt-level = "s", LTO; '
              "`size -A` from GNU binutils on the linked ELF):")
        for label, path in elves:
            text, rodata, data = flash_bytes(path)
            print(f"- {label}: .text {text} B + .rodata {rodata} B = {text + rodata} B "
                  f"({(text + rodata) / 1024:.1f} KiB); .data {data} B")
        if shutil.which("llvm-objdump"):
            parts, indirect = [], 0
            for label, path in elves:
                entries = STACK_ENTRIES.get(os.path.basename(path), [])
                funcs = thumb_stack.parse(path) if entries else {}
                for e in entries:
                    b, _, k = thumb_stack.depth(funcs, e)
                    indirect += k > 0
                    name = "minimal program (ingest + RI read-out)" if e == "_start" else e
                    parts.append(f"{name} {'unknown' if b is None else f'{b} B'}")
            print("- worst-case stack on the Cortex-M4F, bounded from the machine code "
                  "(bench/core/thumb_stack.py): " + ", ".join(parts)
                  + f"; {indirect} of these contain an indirect call, not followed: the "
                  "per-cell validity test that only a grid made by const new with a "
                  "tolerance holds (these programs' grids cannot)")
    print(f"- {ri['bytes_per_cell']} bytes per cell (count, shift, mean, M2)")
    st = ri.get("stack")
    if st:
        line = (f"- stack, painted (host x86_64 build): ingest {st['ingest_bytes']} B, "
                f"RI read-out {st['readout_bytes']} B")
        if "advice_bytes" in st:
            line += (f", speed advice {st['advice_bytes']} B; rolling map: ingest with the "
                     f"noise model {st['tracked_ingest_bytes']} B, frame end + noise-corrected "
                     f"RI {st['tracked_readout_bytes']} B")
        print(line)


if __name__ == "__main__":
    main()
