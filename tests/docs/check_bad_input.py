#!/usr/bin/env python3
"""docs/bad-input.md: every row names a test that exists, and there are at least 30.

A test is `file::name`: in a .rs file a function preceded by #[test] (doc comments and
other attributes may sit between); in a .c/.cpp file a function that is defined and
called (registered) somewhere else in the file; in a .mjs file a `test("name", ...)`
title; in a .py file a `def test_...` function. Standard library only.
"""
import re
import sys
from pathlib import Path

MIN_ROWS = 30


def exists(root: Path, ref: str) -> str | None:
    """None if the named test exists, else why not."""
    if "::" not in ref:
        return "not of the form file::name"
    path, name = ref.split("::", 1)
    f = root / path
    if not f.is_file():
        return f"{path} does not exist"
    text = f.read_text(encoding="utf-8")
    if f.suffix == ".rs":
        pat = r"#\[test\]\s*(?:(?:#\[[^\]]*\]|///[^\n]*)\s*)*fn\s+" + re.escape(name) + r"\s*\("
        ok = re.search(pat, text) is not None
    elif f.suffix in (".c", ".cpp"):
        defined = re.search(r"\b(?:void|int)\s+" + re.escape(name) + r"\s*\(", text)
        uses = len(re.findall(r"\b" + re.escape(name) + r"\b", text))
        ok = defined is not None and uses >= 2
    elif f.suffix == ".mjs":
        ok = re.search(r"\btest\(\s*([\"'`])" + re.escape(name) + r"\1", text) is not None
    elif f.suffix == ".py":
        ok = name.startswith("test") and re.search(r"\bdef\s+" + re.escape(name) + r"\s*\(", text) is not None
    else:
        return f"unknown kind of test file {path}"
    return None if ok else f"no test {name!r} in {path}"


def main() -> int:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
    doc = root / "docs" / "bad-input.md"
    rows = [l for l in doc.read_text(encoding="utf-8").splitlines() if re.match(r"\|\s*\d+\s*\|", l)]
    problems = []
    for row in rows:
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        refs = re.findall(r"`([^`]+::[^`]+)`", cells[-1])
        if not refs:
            problems.append(f"row {cells[0]}: no test named")
        for ref in refs:
            why = exists(root, ref)
            if why:
                problems.append(f"row {cells[0]}: {why}")
    # Self-test: names that are not tests must be caught, or this check proves nothing.
    planted = [
        "core/tests/hostile.rs::no_such_test",
        "core/tests/hostile.rs::snapshot",  # a helper, not a #[test]
        "tests/c/test_ri.c::no_such_test",
        "wasm/tests/errors.test.mjs::no such title",
        "no/such/file.rs::x",
    ]
    missed = [p for p in planted if exists(root, p) is None]
    if missed:
        problems.append(f"self-test: planted names passed: {missed}")
    if len(rows) < MIN_ROWS:
        problems.append(f"only {len(rows)} rows (at least {MIN_ROWS})")
    for p in problems:
        print(f"docs/bad-input.md: {p}", file=sys.stderr)
    if problems:
        return 1
    print(f"docs/bad-input.md: {len(rows)} rows, every named test exists "
          f"(self-test: {len(planted)} planted names caught)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
