"""List the functions of ``src/airdrop`` (outside ``core``) longer than a limit, longest first.

Usage: ``python tools/long_functions.py [LIMIT]`` (default 80 lines, counted from the ``def``
line to the last line of the body, docstring included).  Exits 1 when any is found.
"""

import ast
import sys
from pathlib import Path

LIMIT = int(sys.argv[1]) if len(sys.argv) > 1 else 80
ROOT = Path(__file__).resolve().parents[1] / "src" / "airdrop"

found = []
for path in sorted(ROOT.rglob("*.py")):
    if "core" in path.relative_to(ROOT).parts[:1]:
        continue
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lines = node.end_lineno - node.lineno + 1
            if lines >= LIMIT:
                found.append((lines, f"{path.relative_to(ROOT.parent)}:{node.lineno} {node.name}"))
for lines, where in sorted(found, reverse=True):
    print(f"{lines:4d}  {where}")
sys.exit(1 if found else 0)
