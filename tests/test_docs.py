"""The documentation holds: the README fits on a page and says what the code does, every link and
repository path in README.md and docs/ resolves, docs/index.md sorts every page, and the API
reference (docs/api/, Sphinx + numpydoc) documents ``hullnav.__all__`` and builds with no warning."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest

import hullnav

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
API = DOCS / "api"
PAGES = [README, *sorted(DOCS.glob("*.md")), *sorted(DOCS.glob("*/*.md"))]

README_MAX_BYTES = 10 * 1024
# The repository folders a page may name as a path (`cpp/include/hullnav/engine.hpp`, ...).
PATH_MENTION = re.compile(r"(?<![\w/.-])((?:cpp|src|tests|benchmarks|examples|tools|docs|\.ci)/[\w./*+-]*[\w*])")
LINK = re.compile(r"\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.S | re.M)


def _section(text: str, heading: str) -> str:
    i = text.index(heading)
    j = text.find("\n## ", i + len(heading))
    return text[i:] if j < 0 else text[i:j]


def _anchors(page: Path) -> set[str]:
    """GitHub's heading anchors: lower case, punctuation dropped, spaces to hyphens."""
    out = set()
    for line in FENCE.sub("", page.read_text()).splitlines():
        m = re.match(r"#+\s+(.*)", line)
        if m:
            out.add(re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-"))
    return out


def test_readme_fits_on_a_page():
    size = len(README.read_bytes())
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes (at most {README_MAX_BYTES}): move detail to docs/"


def test_readme_commands_come_first_and_ci_runs_the_second():
    text = README.read_text()
    first_block = re.search(r"```bash\n(.*?)```", text, re.S)
    assert first_block and text.index(first_block.group(0)) < text.index("\n## "), "the commands come first"
    lines = [line.split("#")[0].strip() for line in first_block.group(1).splitlines() if line.strip()]
    assert len(lines) == 2, lines
    install_run, install_test = lines
    assert install_run.startswith("python3 -m pip install") and install_run.endswith("hullnav reproduce --quick")
    assert '".[plot]"' in install_run, "hullnav reproduce draws figures: the first command installs [plot]"
    assert install_test == 'python3 -m pip install ".[test]" && python3 -m pytest -q'
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert install_test in ci, ".ci/run must call exactly the README's test command"


def test_readme_worked_example_is_the_quickstart_script():
    text = _section(README.read_text(), "## Worked example")
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    script = (ROOT / "examples" / "quickstart.py").read_text()
    body = script.split('"""', 2)[2].lstrip("\n") if script.startswith('"""') else script
    assert code == body, "README 'Worked example' must show examples/quickstart.py as it is (without its docstring)"


def test_readme_cpp_call_has_one_cpp_block():
    text = README.read_text()
    assert text.count("```cpp\n") == 1, "the README's C++ call is one ```cpp block (a test compiles it)"
    assert "```cpp\n" in _section(text, "## C++ call")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_links_resolve(page):
    bad = []
    for url in LINK.findall(FENCE.sub("", page.read_text())):
        if re.match(r"[a-z][a-z+.-]*:", url):  # http:, https:, mailto:
            continue
        target, _, fragment = url.partition("#")
        dest = (page.parent / target).resolve() if target else page
        if not dest.exists():
            bad.append(f"{url}: no such file")
        elif fragment and dest.suffix == ".md" and fragment not in _anchors(dest):
            bad.append(f"{url}: no heading #{fragment} in {dest.relative_to(ROOT)}")
    assert not bad, f"{page.relative_to(ROOT)}: " + "; ".join(bad)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_repository_paths_named_exist(page):
    missing = []
    for n, line in enumerate(page.read_text().splitlines(), 1):
        for path in PATH_MENTION.findall(line):
            found = list(ROOT.glob(path)) if "*" in path else [ROOT / path, page.parent / path]
            if not any(p.exists() for p in found):
                missing.append(f"line {n}: {path}")
    assert not missing, f"{page.relative_to(ROOT)} names paths that do not exist: " + "; ".join(missing)


def test_index_sorts_every_page():
    index = (DOCS / "index.md").read_text()
    sections = {h: _section(index, f"## {h}") for h in ("Guide", "Reference", "Results")}
    listed = {name for body in sections.values() for name in LINK.findall(body)}
    pages = {p.relative_to(DOCS).as_posix() for p in DOCS.glob("*.md") if p.name != "index.md"}
    pages |= {"reproduction/report.md", "api/"}
    assert not pages - listed, f"docs/index.md does not sort: {sorted(pages - listed)}"
    for name in pages:  # each page once, in one of the three sections
        assert sum(f"]({name})" in body for body in sections.values()) == 1, name


def test_api_reference_documents_all_public_names():
    """Under ``.. currentmodule:: hullnav`` the reference documents exactly ``hullnav.__all__``;
    under another module's heading (hullnav.scene, hullnav.image.detect) only names that module
    exports."""
    import importlib

    rst = (API / "index.rst").read_text()
    by_module: dict[str, list[str]] = {}
    module = "hullnav"
    for line in rst.splitlines():
        m = re.match(r"^\.\. currentmodule:: ([\w.]+)$", line)
        if m:
            module = m.group(1)
            continue
        m = re.match(r"^\.\. auto(?:class|function|exception|data):: (\w+)$", line)
        if m:
            by_module.setdefault(module, []).append(m.group(1))
    documented = by_module.pop("hullnav")
    assert len(documented) == len(set(documented)), "a name documented twice"
    assert set(documented) == set(hullnav.__all__), (
        f"docs/api/index.rst and hullnav.__all__ differ: missing {sorted(set(hullnav.__all__) - set(documented))}, "
        f"not public {sorted(set(documented) - set(hullnav.__all__))}"
    )
    for module, names in by_module.items():
        mod = importlib.import_module(module)
        public = set(getattr(mod, "__all__", [n for n in dir(mod) if not n.startswith("_")]))
        assert len(names) == len(set(names)), f"{module}: a name documented twice"
        assert set(names) <= public, f"{module}: not public {sorted(set(names) - public)}"


DOC_TOOLS = ("sphinx", "numpydoc", "pydata_sphinx_theme")


@pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in DOC_TOOLS),
    reason="the API reference needs sphinx, numpydoc and pydata-sphinx-theme (pip install '.[test]')",
)
def test_api_reference_builds_without_warnings(tmp_path):
    t0 = time.perf_counter()
    res = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-n",
            "-q",
            "-b",
            "html",
            str(API),
            str(tmp_path / "html"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    took = time.perf_counter() - t0
    assert res.returncode == 0 and "WARNING" not in res.stderr, res.stderr[-4000:]
    html = (tmp_path / "html" / "index.html").read_text()
    for name in hullnav.__all__:
        assert f'id="hullnav.{name}"' in html, f"hullnav.{name} is not in the built reference"
    print(f"API reference built in {took:.1f} s")
