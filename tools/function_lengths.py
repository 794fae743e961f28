"""The longest functions of the package, Python and C: a measure of how readable the code is.

    python tools/function_lengths.py [--top 10] [--limit 60] [PATH ...]   # default: src/

Prints one line per function, longest first: lines, file:line, name. A Python function's length is
from its `def` (decorators excluded) to its last line; a C function's from the line of its
signature to its closing brace. Exits 1 if any function is longer than --limit.
"""
from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

C_FUNCTION = re.compile(r"^[A-Za-z_][\w \*]*\b(\w+)\s*\([^;]*\)\s*\{?\s*$")


def python_functions(path: Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.end_lineno - node.lineno + 1, node.lineno, node.name


def c_functions(path: Path):
    """Top-level function definitions: a signature line at column 0, then the body to its brace."""
    lines = path.read_text().splitlines()
    i = 0
    while i < len(lines):
        match = C_FUNCTION.match(lines[i])
        if match and not lines[i].startswith(("static const", "#")):
            depth, j, opened = 0, i, False
            while j < len(lines):
                depth += lines[j].count("{") - lines[j].count("}")
                opened = opened or "{" in lines[j]
                if opened and depth == 0:
                    break
                j += 1
            if opened:
                yield j - i + 1, i + 1, match.group(1)
                i = j
        i += 1


def functions(paths: list[Path]):
    for root in paths:
        for path in sorted(root.rglob("*") if root.is_dir() else [root]):
            reader = {".py": python_functions, ".c": c_functions, ".h": c_functions}.get(path.suffix)
            if reader is not None:
                for length, line, name in reader(path):
                    yield length, f"{path}:{line}", name


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("paths", nargs="*", type=Path, default=[Path("src")])
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--limit", type=int, default=60)
    args = ap.parse_args()
    found = sorted(functions(args.paths), reverse=True)
    for length, where, name in found[:args.top]:
        print(f"{length:4d}  {where}  {name}")
    over = [f for f in found if f[0] > args.limit]
    print(f"{len(found)} functions, {len(over)} over {args.limit} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
