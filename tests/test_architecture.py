"""The layer boundaries DEVELOPERS.md sets, enforced:

* the C++ core (cpp/include/hullnav) never includes Python, never throws, and does not allocate on
  its own (no new/malloc, no std containers that allocate); a line that must (e.g. the threads of
  the multithreaded brute-force reference) carries the marker ``hullnav: allocation-ok``;
* the Python numeric layer never imports the CLI, the plots or matplotlib.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "cpp" / "include" / "hullnav"
PKG = ROOT / "src" / "hullnav"

FORBIDDEN_CPP = {
    "includes Python": re.compile(r"#\s*include\s*[<\"](Python\.h|nanobind|pybind11)"),
    "throws": re.compile(r"\bthrow\b|\btry\s*\{|\bcatch\s*\("),
    "allocates": re.compile(r"\bnew\s+[A-Za-z_(]|\bmalloc\s*\(|\bcalloc\s*\(|\brealloc\s*\(|std::(vector|string|map|"
                            r"unordered_map|set|list|deque|function|shared_ptr|unique_ptr|make_unique|make_shared|"
                            r"stable_sort|thread(?!::hardware_concurrency)|async)\b|Eigen::(MatrixXd|VectorXd|Dynamic)\b"),
}


def strip_comments(src: str) -> list[tuple[int, str, str]]:
    """(line number, code without comments, original line)."""
    out, in_block = [], False
    for no, line in enumerate(src.splitlines(), 1):
        code, i = "", 0
        while i < len(line):
            if in_block:
                j = line.find("*/", i)
                if j < 0:
                    i = len(line)
                else:
                    in_block, i = False, j + 2
            elif line.startswith("/*", i):
                in_block, i = True, i + 2
            elif line.startswith("//", i):
                break
            else:
                code += line[i]
                i += 1
        code = re.sub(r'"(\\.|[^"\\])*"', '""', code)
        out.append((no, code, line))
    return out


def test_core_headers_stay_flyable():
    bad = []
    headers = sorted(CORE.glob("*.hpp"))
    assert headers, "no core headers found"
    for h in headers:
        for no, code, line in strip_comments(h.read_text()):
            if "hullnav: allocation-ok" in line:
                continue
            for what, rx in FORBIDDEN_CPP.items():
                if rx.search(code):
                    bad.append(f"{h.name}:{no}: {what}: {line.strip()}")
    assert not bad, "core headers break the on-board rules:\n" + "\n".join(bad)


NUMERIC = [p for p in PKG.glob("*.py") if p.name not in ("__main__.py",)]
UPPER = ("hullnav.cli", "hullnav.plots", "matplotlib", ".cli", ".plots")


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    mods = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            mods.add("." * node.level + (node.module or ""))
    return mods


def test_numeric_layer_knows_nothing_of_cli_or_plots():
    bad = []
    for p in NUMERIC:
        for m in imported_modules(p):
            if any(m == u or m.startswith(u + ".") for u in UPPER):
                bad.append(f"{p.name} imports {m}")
    assert not bad, "\n".join(bad)
