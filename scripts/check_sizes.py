#!/usr/bin/env python3
"""The size limits of the library code (docs/ARCHITECTURE.md): no function over 150 lines,
no source file over 700. Functions are found by a light lexer of C++ (strings and comments
blanked, blocks opened at namespace or class scope that are not a namespace, class, enum or
initializer); exit 1 naming every function and file over its limit.
   scripts/check_sizes.py [--functions N] [--files N] [FOLDER ...]   (default: the parts)"""
import argparse, pathlib, re, sys

PARTS = ["core", "io", "ensemble", "closure", "interop", "pipeline", "apps"]


def clean(line):
    line = re.sub(r'"(\\.|[^"\\])*"', '""', line)
    line = re.sub(r"'(\\.|[^'\\])'", "''", line)
    return line.split("//")[0]


def long_functions(path, limit):
    lines = [clean(l) for l in path.read_text(errors="replace").split("\n")]
    stack, start, out = [], None, []
    for i, l in enumerate(lines):
        for m in re.finditer(r"[{}]", l):
            if m.group() == "{":
                before = l[: m.start()].strip() or (lines[i - 1].strip() if i else "")
                scope = all(k in ("ns", "cls") for k in stack)
                if re.search(r"\bnamespace\b", before) or before.startswith('extern "C"'):
                    kind = "ns"
                elif re.search(r"\b(struct|class|union|enum)\b[^()]*$", before):
                    kind = "cls"
                elif scope and re.search(r"\)\s*(const|noexcept|override|final|mutable|->[^{]*|\s)*$", before) \
                        and not re.search(r"=\s*$|\b(if|for|while|switch)\b", before):
                    kind = "fn"
                    start = i
                else:
                    kind = "blk"
                stack.append(kind)
            elif stack:
                kind = stack.pop()
                if kind == "fn" and all(k in ("ns", "cls") for k in stack) and start is not None:
                    s = start  # back to the first line of the signature
                    while s > 0 and lines[s - 1].strip() and not lines[s - 1].rstrip().endswith((";", "}", "{")) \
                            and not lines[s - 1].lstrip().startswith("#"):
                        s -= 1
                    if i - s + 1 > limit:
                        out.append((s + 1, i - s + 1, lines[s].strip()[:70]))
                    start = None
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--functions", type=int, default=150)
    ap.add_argument("--files", type=int, default=700)
    ap.add_argument("folders", nargs="*")
    a = ap.parse_args()
    root = pathlib.Path(__file__).resolve().parent.parent
    folders = [pathlib.Path(f) for f in a.folders] or [root / p for p in PARTS]
    bad, n = [], 0
    for folder in folders:
        for f in sorted(folder.rglob("*.[ch]pp")):
            n += 1
            length = len(f.read_text(errors="replace").split("\n")) - 1
            if length > a.files:
                bad.append(f"{f}: {length} lines (files: at most {a.files})")
            for line, size, text in long_functions(f, a.functions):
                bad.append(f"{f}:{line}: a function of {size} lines (at most {a.functions}): {text}")
    for b in bad:
        print(b)
    print(f"{n} files read; {len(bad)} over the limits")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
