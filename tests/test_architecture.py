"""The layer boundaries (docs/architecture.md), enforced:

* the C++ core (cpp/include/hullnav) never includes Python, never throws, and does not allocate on
  its own (no new/malloc, no std containers that allocate); a line that must (e.g. the threads of
  the multithreaded brute-force reference) carries the marker ``hullnav: allocation-ok``;
* the Python package's whole import graph (module-level, function-level/lazy, ``importlib``/
  ``__import__`` string imports and ``"module:function"`` trial strings) follows the layer order
  declared in :data:`LAYERS`: a module imports only its own package and packages of lower layers;
* no import cycles between modules (lazy and string imports included);
* matplotlib only in the report and CLI layers; every dynamic import site is declared.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "cpp" / "include" / "hullnav"
PKG = ROOT / "src" / "hullnav"

# --------------------------------------------------------------------------------------------
# The layer order of src/hullnav, lowest first: the one place it is declared.  A "package" is a
# top-level entry of hullnav/ (a sub-package, or a top-level module such as __main__); "hullnav"
# is the package's __init__ (the public API).  A module may import modules of its own package and
# of packages in LOWER layers; packages that share a layer are independent of each other.  A new
# package must be slotted in here (the test fails on an undeclared one).
LAYERS: list[tuple[str, ...]] = [
    ("_core",),  # the compiled extension (src/bindings, built by CMake)
    ("core",),  # the numeric API: model, hull, select, estimate, errors
    ("scene",),  # targets from meshes, ray-cast visibility and illumination, headless rendering (issue #23)
    ("image",),  # the image front-end: outliers, pipeline, rendering/vision
    ("hullnav",),  # hullnav/__init__.py: re-exports core and image (hullnav.__all__)
    ("campaign",),  # the campaign engine: config, store, runner, executors, results
    ("studies", "basilisk"),  # studies (paper, validation, approach, demo), the Basilisk simulator
    ("report",),  # markdown reports and figures (matplotlib)
    ("cli",),  # the command line
    ("__main__",),  # python -m hullnav
]

# Third-party packages allowed only in some layers.
RESTRICTED = {"matplotlib": ("report", "cli")}

# importlib.import_module / __import__ calls whose target is not a constant: allowed only here,
# each with the reason the target cannot be named statically.
DYNAMIC_IMPORTS = {
    "hullnav.basilisk": "lazy attributes that need Basilisk, named in the package's own _NEEDS_BSK table",
    "hullnav.campaign.trial": "the configuration's trial function ('module:function' data, named by the caller)",
}

COMPILED = {"hullnav._core"}  # modules without a .py file
TRIAL_STRING = re.compile(r"^(hullnav(?:\.\w+)*):([A-Za-z_][\w.]*)$")


# --------------------------------------------------------------------------------------------
# the import graph


def module_files() -> dict[str, Path]:
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _resolve(name: str | None, level: int, here: str, is_pkg: bool) -> str:
    if level == 0:
        return name or ""
    base = here.split(".") if is_pkg else here.split(".")[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _const_str(node) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def imports_of(mod: str, path: Path, known: set[str]) -> tuple[list[tuple[str, int, str]], list[int]]:
    """([(target, line, how)], lines of unresolvable dynamic imports) of one module.  A target is
    the hullnav module imported (``from M import name`` imports M.name when that is a module, else
    M), or the top-level name of an external package."""
    is_pkg = path.name == "__init__.py"
    tree = ast.parse(path.read_text(), str(path))
    out, dynamic = [], []

    def add(target: str, line: int, how: str):
        internal = target == "hullnav" or target.startswith("hullnav.")
        out.append((target if internal else target.split(".")[0], line, how))

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                add(a.name, node.lineno, "import")
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node.module, node.level, mod, is_pkg)
            for a in node.names:
                sub = f"{base}.{a.name}"
                add(sub if sub in known else base, node.lineno, "from-import")
        elif isinstance(node, ast.Call):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else None
            if fname in ("import_module", "__import__") and node.args:
                s = _const_str(node.args[0])
                pkg_arg = node.args[1] if len(node.args) > 1 else None
                if s is not None:
                    level = len(s) - len(s.lstrip("."))
                    add(_resolve(s.lstrip(".") or None, level, mod, is_pkg) if level else s, node.lineno, f"{fname}()")
                elif (
                    isinstance(node.args[0], ast.JoinedStr)
                    and _const_str(node.args[0].values[0]) == "."
                    and isinstance(pkg_arg, ast.Name)
                    and pkg_arg.id == "__name__"
                    and is_pkg
                ):
                    add(mod, node.lineno, f"{fname}(f'.{{...}}', __name__)")  # its own sub-modules
                else:
                    dynamic.append(node.lineno)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            m = TRIAL_STRING.match(node.value)
            if m:
                add(m.group(1), node.lineno, f"trial string {node.value!r}")
    return out, dynamic


def import_graph() -> tuple[dict[str, list[tuple[str, int, str]]], dict[str, list[int]]]:
    files = module_files()
    known = set(files) | COMPILED
    graph, dynamic = {}, {}
    for mod, path in files.items():
        graph[mod], d = imports_of(mod, path, known)
        if d:
            dynamic[mod] = d
    for mod in COMPILED:
        graph.setdefault(mod, [])
    return graph, dynamic


def package_of(mod: str) -> str:
    parts = mod.split(".")
    return "hullnav" if len(parts) == 1 else parts[1]


# --------------------------------------------------------------------------------------------
# the rules


def cycles(graph: dict[str, list]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan), each sorted."""
    index, low, on, stack, out = {}, {}, set(), [], []
    nodes = {m for m in graph if m.startswith("hullnav")}
    edges = {m: sorted({t for t, *_ in graph[m] if t in nodes and t != m}) for m in nodes}
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(nodes):
        if v not in index:
            visit(v)
    return sorted(out)


def cycle_path(graph, comp: list[str], start: str | None = None) -> list[str]:
    """One closed import path through a strongly connected component, from ``start`` (default:
    its first module)."""
    inside, start = set(comp), start or comp[0]
    prev, todo = {start: None}, [start]
    while todo:
        v = todo.pop(0)
        for w in sorted({t for t, *_ in graph[v] if t in inside}):
            if w == start:
                path = [v]
                while prev[path[-1]] is not None:
                    path.append(prev[path[-1]])
                return [start, *reversed(path[:-1]), start] if len(path) > 1 else [start, v, start]
            if w not in prev:
                prev[w] = v
                todo.append(w)
    return comp  # pragma: no cover - a component always closes


def violations(graph, layers=LAYERS, restricted=RESTRICTED, dynamic=None, dynamic_ok=DYNAMIC_IMPORTS) -> list[str]:
    level = {p: i for i, layer in enumerate(layers) for p in layer}
    modules = set(graph)
    bad = []
    for mod in sorted(graph):
        src = package_of(mod)
        if src not in level:
            bad.append(f"{mod}: package {src!r} has no layer: declare it in LAYERS (rule: every package has a layer)")
            continue
        for target, line, how in graph[mod]:
            if not target.startswith("hullnav"):
                top = target.split(".")[0]
                if top in restricted and src not in restricted[top]:
                    bad.append(f"{mod}:{line}: imports {top} ({how}); rule: {top} only in {', '.join(restricted[top])}")
                continue
            if target not in modules:
                bad.append(
                    f"{mod}:{line}: {how} names {target}, which is no module of src/hullnav "
                    f"(rule: every import resolves)"
                )
                continue
            dst = package_of(target)
            if dst == src:
                continue
            if dst not in level:
                continue  # reported for the target's own module
            if level[dst] > level[src]:
                bad.append(
                    f"{mod}:{line}: {src} imports {target} ({how}), a higher layer ({dst}); "
                    f"rule: a package imports only its own package and lower layers of LAYERS"
                )
            elif level[dst] == level[src]:
                bad.append(
                    f"{mod}:{line}: {src} imports {target} ({how}) of the same layer ({dst}); "
                    f"rule: packages that share a layer are independent"
                )
    for comp in cycles(graph):
        bad.append(
            f"import cycle: {' -> '.join(cycle_path(graph, comp, comp[0]))} (modules in the cycle: "
            f"{', '.join(comp)}); rule: no import cycles between modules (lazy and string imports included)"
        )
    for mod, lines in sorted((dynamic or {}).items()):
        if mod not in dynamic_ok:
            bad.append(
                f"{mod}:{','.join(map(str, lines))}: import by a computed name; rule: name the target "
                f"as a constant, or declare the site in DYNAMIC_IMPORTS with its reason"
            )
    return bad


# --------------------------------------------------------------------------------------------
# tests


def test_import_graph_follows_the_layers():
    graph, dynamic = import_graph()
    assert "hullnav.core.model" in graph and "hullnav.cli" in graph, "the package was not found"
    bad = violations(graph, dynamic=dynamic)
    assert not bad, "the import graph breaks the layer rules (tests/test_architecture.py LAYERS):\n" + "\n".join(bad)


def test_the_checker_catches_violations_and_cycles():
    fake = {
        "hullnav": [("hullnav.core.a", 1, "import")],
        "hullnav.core.a": [("hullnav.cli.x", 3, "from-import"), ("numpy", 1, "import")],  # core -> cli
        "hullnav.cli.x": [("hullnav.core.a", 2, "import"), ("matplotlib", 4, "import")],
        "hullnav.studies.s": [("hullnav.studies.t", 5, "import"), ("hullnav.basilisk.b", 6, "import")],
        "hullnav.studies.t": [
            ("hullnav.studies.s", 7, "trial string 'hullnav.studies.s:f'"),
            ("hullnav.gone", 8, "import_module()"),
        ],
        "hullnav.basilisk.b": [("matplotlib", 9, "import")],
        "hullnav.newpkg.m": [],
    }
    bad = "\n".join(violations(fake, dynamic={"hullnav.core.a": [12]}))
    assert "hullnav.core.a:3: core imports hullnav.cli.x" in bad and "a higher layer (cli)" in bad
    assert "import cycle: hullnav.cli.x -> hullnav.core.a -> hullnav.cli.x" in bad
    assert (
        "import cycle: hullnav.studies.s -> hullnav.studies.t -> hullnav.studies.s" in bad
    )  # same package, still a cycle
    assert "of the same layer (basilisk)" in bad
    assert "hullnav.basilisk.b:9: imports matplotlib" in bad
    assert "names hullnav.gone, which is no module" in bad
    assert "package 'newpkg' has no layer" in bad
    assert "hullnav.core.a:12: import by a computed name" in bad
    assert "rule:" in bad
    assert "hullnav.cli.x:4" not in bad  # matplotlib in cli is fine
    assert not violations({"hullnav.core.a": [("hullnav._core", 1, "import")], "hullnav._core": []})


def test_the_parser_sees_lazy_string_and_trial_imports(tmp_path):
    src = tmp_path / "m.py"
    src.write_text(
        "import importlib\n"
        "def f():\n"
        "    from ..core import model\n"
        "    importlib.import_module('hullnav.report.paper')\n"
        "    importlib.import_module(name)\n"
        "TRIAL = 'hullnav.studies.validate:validation_trial'\n"
    )
    known = {
        "hullnav.core",
        "hullnav.core.model",
        "hullnav.report.paper",
        "hullnav.studies.validate",
        "hullnav.campaign.m",
    }
    out, dynamic = imports_of("hullnav.campaign.m", src, known)
    targets = {t for t, *_ in out}
    assert {"hullnav.core.model", "hullnav.report.paper", "hullnav.studies.validate"} <= targets
    assert dynamic == [5]


def test_trial_strings_name_real_functions():
    """Every "module:function" string in the package names a function that exists."""
    import importlib

    bad = []
    for mod, path in module_files().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                m = TRIAL_STRING.match(node.value)
                if m:
                    obj = importlib.import_module(m.group(1))
                    for part in m.group(2).split("."):
                        obj = getattr(obj, part, None)
                    if not callable(obj):
                        bad.append(f"{mod}:{node.lineno}: {node.value!r} names no function")
    assert not bad, "\n".join(bad)


def test_examples_and_benchmarks_import_what_exists():
    """The scripts outside the package (examples/, benchmarks/) import names that exist."""
    import importlib

    bad = []
    for path in sorted([*(ROOT / "examples").glob("*.py"), *(ROOT / "benchmarks").glob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "hullnav":
                mod = importlib.import_module(node.module)
                for a in node.names:
                    if not hasattr(mod, a.name):
                        try:
                            importlib.import_module(f"{node.module}.{a.name}")
                        except ImportError:
                            bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: from {node.module} import {a.name}")
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.split(".")[0] == "hullnav":
                        try:
                            importlib.import_module(a.name)
                        except ImportError:
                            bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: import {a.name}")
    assert not bad, (
        "scripts import names that do not exist (rule: moved modules are imported from their new place):\n"
        + "\n".join(bad)
    )


# --------------------------------------------------------------------------------------------
# the C++ core stays flyable

FORBIDDEN_CPP = {
    "includes Python": re.compile(r"#\s*include\s*[<\"](Python\.h|nanobind|pybind11)"),
    "throws": re.compile(r"\bthrow\b|\btry\s*\{|\bcatch\s*\("),
    "allocates": re.compile(
        r"\bnew\s+[A-Za-z_(]|\bmalloc\s*\(|\bcalloc\s*\(|\brealloc\s*\(|std::(vector|string|map|"
        r"unordered_map|set|list|deque|function|shared_ptr|unique_ptr|make_unique|make_shared|"
        r"stable_sort|thread(?!::hardware_concurrency)|async)\b|Eigen::(MatrixXd|VectorXd|Dynamic)\b"
    ),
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
    assert not bad, (
        "core headers break the on-board rules (rule: no Python, no exceptions, no allocation):\n" + "\n".join(bad)
    )
