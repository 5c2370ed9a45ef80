"""The documentation a user follows: every Python block of docs/*.md runs as written, and every
relative link of the docs and the README points at a file of the repository."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
#: Pages written on other branches at the same time (numerics, performance, fidelity, scale): a
#: link to one of them is accepted while it is absent, checked like any other once it exists.
PARALLEL_PAGES = {"numerics.md", "performance.md", "fidelity.md", "scale.md"}
PAGES = sorted(p.name for p in DOCS.glob("*.md"))
#: Pages whose Python blocks are executed: the guides (the parallel pages test their own code).
GUIDES = [p for p in PAGES if p not in PARALLEL_PAGES]
FENCE = re.compile(r"```python\n(.*?)```", re.S)
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def _blocks(page: str) -> list[str]:
    return FENCE.findall((DOCS / page).read_text())


@pytest.mark.parametrize("page", [p for p in GUIDES if _blocks(p)])
def test_every_python_block_of_the_page_runs(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # examples write under ./runs
    namespace: dict = {"__name__": f"docs_{page}"}
    for k, block in enumerate(_blocks(page)):
        code = compile(block, f"docs/{page}[block {k + 1}]", "exec")
        exec(code, namespace)  # a block may use what the page's earlier blocks defined


@pytest.mark.parametrize("source", ["README.md", *(f"docs/{p}" for p in PAGES)])
def test_every_relative_link_points_at_a_file(source):
    path = ROOT / source
    broken = []
    for target in LINK.findall(path.read_text()):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        if not (path.parent / target).exists() and Path(target).name not in PARALLEL_PAGES:
            broken.append(target)
    assert broken == []


def test_every_page_cited_by_the_code_exists():
    cited = set()
    for folder in ("hqp", "robots", "scenarios", "benchmarks"):
        for py in (ROOT / folder).rglob("*.py"):
            cited |= set(re.findall(r"docs/([\w-]+\.md)", py.read_text()))
    missing = sorted(p for p in cited if not (DOCS / p).is_file())
    assert missing == [], f"cited by the code but not written: {missing}"


def test_the_readme_links_the_documentation_index():
    assert "(docs/README.md)" in (ROOT / "README.md").read_text()


def test_the_readme_python_api_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    blocks = FENCE.findall((ROOT / "README.md").read_text())
    (block,) = [b for b in blocks if "scenarios.run(" in b]
    namespace: dict = {}
    exec(compile(block, "README.md[scenarios.run]", "exec"), namespace)
    assert (tmp_path / "runs" / "q3-icat" / "summary.json").is_file()
    assert namespace["result"].column("t").size == 600
