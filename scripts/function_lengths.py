#!/usr/bin/env python3
"""Lists every function of pcid's sources longer than a limit (default 60 lines).

A C++ function is a definition whose signature starts at namespace level (column 0) or inside a
class body (column 2) and whose body ends with a closing brace at the same column; its length is
counted from the signature's first line to the closing brace, inclusive. Variable definitions
with an initializer (`const T kTable = {`, `T x{...}`) are data, not functions, and are not
counted, nor is a function marked as a data table (the comment `// Data table.` on the line
above it). A Python function is a `def` and every following line indented deeper than it (blank
lines included, trailing blank lines not).

Usage: function_lengths.py [--limit N] ROOT [ROOT ...]
Prints `path:line: name (N lines)` for each function over the limit; exit 1 if there is one.
"""
import argparse
import os
import re
import sys

CPP_EXT = (".cc", ".h")
# A function that only builds a declared data table (a catalogue, a list of keys) carries this
# comment on the line above its signature and is not counted.
DATA_TABLE = "// Data table."
SKIP_DIRS = {".git", "build", "build-asan", ".venv-gym", "__pycache__", "fixtures"}
NOT_FUNCTION = re.compile(r"^\s*(namespace|class|struct|enum|union|extern|#|//|template\s*<[^>]*>\s*$)")


def cpp_functions(lines):
    """Yields (first line index, last line index, first line text) of each function."""
    i = 0
    while i < len(lines):
        line = lines[i]
        indent = len(line) - len(line.lstrip(" "))
        if (indent not in (0, 2) or not line.strip() or NOT_FUNCTION.match(line)
                or line.lstrip().startswith(("}", ")")) or line.rstrip().endswith("\\")):
            i += 1
            continue
        # The signature runs until a line ending in '{' (a body) or ';' (a declaration).
        j = i
        while j < len(lines) and not lines[j].rstrip().endswith(("{", ";", "}")):
            j += 1
            if j - i > 12:
                break
        if j >= len(lines) or not lines[j].rstrip().endswith("{"):
            i = j + 1 if j > i else i + 1
            continue
        signature = " ".join(l.strip() for l in lines[i : j + 1])
        if "(" not in signature or re.search(r"=\s*\{$|\)\s*=\s*", signature) or "= {" in signature:
            i = j + 1
            continue
        closing = " " * indent + "}"
        k = j + 1
        while k < len(lines) and not (lines[k].rstrip() in (closing, closing + ";")):
            k += 1
        if not (i > 0 and lines[i - 1].strip() == DATA_TABLE):
            yield i, k, line.strip()
        i = k + 1


def python_functions(lines):
    for i, line in enumerate(lines):
        m = re.match(r"^(\s*)def (\w+)", line)
        if not m:
            continue
        indent = len(m.group(1))
        last = i
        for k in range(i + 1, len(lines)):
            text = lines[k]
            if not text.strip():
                continue
            if len(text) - len(text.lstrip()) <= indent:
                break
            last = k
        yield i, last, line.strip()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=60)
    parser.add_argument("roots", nargs="+")
    args = parser.parse_args()
    long_ones = []
    for root in args.roots:
        for dirpath, dirnames, filenames in os.walk(root):
            dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and not d.startswith("."))
            for name in sorted(filenames):
                path = os.path.join(dirpath, name)
                if name.endswith(CPP_EXT):
                    finder = cpp_functions
                elif name.endswith(".py"):
                    finder = python_functions
                else:
                    continue
                with open(path, encoding="utf-8") as f:
                    lines = f.read().split("\n")
                for first, last, text in finder(lines):
                    n = last - first + 1
                    if n > args.limit:
                        long_ones.append((path, first + 1, text[:70], n))
    for path, line, text, n in long_ones:
        print(f"{path}:{line}: {text} ({n} lines)")
    return 1 if long_ones else 0


if __name__ == "__main__":
    sys.exit(main())
