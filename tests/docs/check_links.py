#!/usr/bin/env python3
"""Every relative link in the user-facing documentation resolves.

Checked: README.md, ARCHITECTURE.md, docs/*.md (Markdown links and images, including
reference-style definitions) and include/*.h, include/*.hpp (any `path.md` or
`path.md#anchor` named in a comment, resolved from the repository root, where the
headers' readers look from). A link fails if its file does not exist or, for a link
into a Markdown file, if its `#anchor` is not a heading of that file (GitHub's slug
rules). External links (http:, https:, mailto:) are not fetched: the tests run offline.

Usage: check_links.py [REPO_ROOT]. Exit status 1 lists every broken link.
"""

import pathlib
import re
import sys
import urllib.parse

# [text](target "title") and ![alt](target); the target stops at whitespace or ')'.
INLINE_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
# [label]: target
REFERENCE_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$", re.MULTILINE)
# In C/C++ comments: a relative path to a Markdown file, optionally with an anchor.
HEADER_MD_PATH = re.compile(r"(?<![\w/.:-])((?:[\w.-]+/)*[\w.-]+\.md(?:#[\w-]+)?)")
EXTERNAL = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")  # http:, https:, mailto:, ...
FENCE = re.compile(r"^\s{0,3}(```|~~~)")
HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")


def strip_code(text):
    """Markdown without fenced code blocks and inline code spans (links there are text)."""
    out, in_fence, fence = [], False, ""
    for line in text.splitlines():
        m = FENCE.match(line)
        if m and (not in_fence or m.group(1) == fence):
            in_fence, fence = (not in_fence), m.group(1)
            out.append("")
            continue
        out.append("" if in_fence else re.sub(r"`[^`]*`", "", line))
    return "\n".join(out)


def github_slug(heading):
    """The anchor GitHub gives a heading: lower case, markup and punctuation dropped,
    spaces to hyphens."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links keep their text
    text = text.replace("`", "").replace("*", "")
    text = text.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)  # \w keeps letters, digits, _ (Unicode too)
    return text.replace(" ", "-")


def anchors_of(md_path, cache):
    if md_path not in cache:
        slugs, seen = set(), {}
        for line in strip_code(md_path.read_text(encoding="utf-8")).splitlines():
            m = HEADING.match(line)
            if not m:
                continue
            slug = github_slug(m.group(2))
            # GitHub numbers repeated headings: x, x-1, x-2, ...
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            slugs.add(slug if n == 0 else f"{slug}-{n}")
        # Explicit HTML anchors count too.
        for m in re.finditer(r"<a\s+(?:name|id)=\"([^\"]+)\"", md_path.read_text(encoding="utf-8")):
            slugs.add(m.group(1))
        cache[md_path] = slugs
    return cache[md_path]


def check(source, target, base_dir, root, cache):
    """None if `target` (as written in `source`) resolves, else the reason."""
    path_part, _, anchor = target.partition("#")
    path_part = urllib.parse.unquote(path_part)
    if path_part == "":
        dest = source
    elif path_part.startswith("/"):
        dest = root / path_part.lstrip("/")
    else:
        dest = (base_dir / path_part).resolve()
    if not dest.exists():
        return f"{path_part} does not exist"
    if root.resolve() not in dest.resolve().parents and dest.resolve() != root.resolve():
        return f"{path_part} points outside the repository"
    if anchor and dest.suffix == ".md":
        if anchor.lower() not in anchors_of(dest, cache):
            return f"{path_part or 'this file'} has no heading #{anchor}"
    return None


def self_test():
    """The checker must catch each kind of break, or its passing means nothing."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        (root / "docs").mkdir()
        (root / "include").mkdir()
        (root / "ARCHITECTURE.md").write_text("# Architecture\n\n## Who owns what\n")
        (root / "docs" / "a.md").write_text(
            "# Page A\n\n## C++ example\n\n## C++ example\n\n"
            "[ok](../ARCHITECTURE.md#who-owns-what) [ok2](#c-example-1) "
            "[bad anchor](../ARCHITECTURE.md#nope) [web](https://example.invalid/x.md)\n"
            "```\n[in code](missing-in-code.md)\n```\n")
        (root / "README.md").write_text(
            "[ok](docs/a.md) ![img](docs/img/missing.png) [ok3](docs/a.md#page-a)\n"
            "[ref]: docs/gone.md\n")
        (root / "include" / "x.h").write_text("/* see docs/ffi.md and docs/a.md#page-a */\n")
        broken, checked = run(root)
    expected = ["ARCHITECTURE.md#nope", "docs/img/missing.png", "docs/gone.md", "docs/ffi.md"]
    missed = [e for e in expected if not any(e in b for b in broken)]
    if missed or len(broken) != len(expected) or checked != 9:
        print(f"check_links self-test failed: missed {missed}, got {broken}, checked {checked}")
        return 1
    return 0


def main():
    if self_test():
        return 1
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    broken, checked = run(root)
    if broken:
        print(f"check_links: {len(broken)} broken relative link(s) of {checked}:")
        for b in broken:
            print("  " + b)
        return 1
    print(f"check_links: all {checked} relative links in README.md, ARCHITECTURE.md, docs/ "
          f"and include/ resolve (self-test: 4 planted breaks caught)")
    return 0


def run(root):
    markdown = [root / "README.md", root / "ARCHITECTURE.md"] + sorted((root / "docs").glob("*.md"))
    headers = sorted((root / "include").glob("*.h")) + sorted((root / "include").glob("*.hpp"))
    cache, broken, checked = {}, [], 0
    for md in markdown:
        if not md.exists():
            broken.append(f"{md.relative_to(root)}: the file itself is missing")
            continue
        text = strip_code(md.read_text(encoding="utf-8"))
        for lineno, line in enumerate(text.splitlines(), 1):
            targets = [m.group(1) for m in INLINE_LINK.finditer(line)]
            targets += [m.group(1) for m in REFERENCE_DEF.finditer(line)]
            for target in targets:
                if EXTERNAL.match(target):
                    continue
                checked += 1
                why = check(md, target, md.parent, root, cache)
                if why:
                    broken.append(f"{md.relative_to(root)}:{lineno}: ({target}) {why}")
    for header in headers:
        for lineno, line in enumerate(header.read_text(encoding="utf-8").splitlines(), 1):
            for m in HEADER_MD_PATH.finditer(line):
                checked += 1
                why = check(header, m.group(1), root, root, cache)
                if why:
                    broken.append(f"{header.relative_to(root)}:{lineno}: ({m.group(1)}) {why}")
    return broken, checked


if __name__ == "__main__":
    sys.exit(main())
