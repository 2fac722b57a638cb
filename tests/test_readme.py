"""The documentation's Python blocks run as written: each fenced ```python block of README.md
and docs/*.md, verbatim and alone, in a fresh namespace and an empty working folder.

The blocks that solve problems (a few seconds each on two cores, more on a busy machine) are in
the ``slow`` group; the others run with the fast tests.
"""

from __future__ import annotations

import re
import time
import warnings
from pathlib import Path

import pytest

import pinflex

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_BLOCK = re.compile(r"^```python\n(.*?)^```", re.DOTALL | re.MULTILINE)
#: The blocks that call a solver (pinflex.solve, solve_direct, sweep): seconds each, so slow.
_SOLVES = re.compile(r"pinflex\.(solve|solve_direct|sweep)\(")


def python_blocks(path: Path) -> list[tuple[str, str]]:
    """(id, source) of every fenced python block of ``path``: the id is the file and the
    block's first line number."""
    text = path.read_text()
    blocks = []
    for match in _BLOCK.finditer(text):
        line = text.count("\n", 0, match.start(1)) + 1
        blocks.append((f"{path.name}:{line}", match.group(1)))
    return blocks


BLOCKS = [block for document in DOCUMENTS for block in python_blocks(document)]


def _params() -> list:
    return [pytest.param(source, id=name, marks=[pytest.mark.slow] if _SOLVES.search(source) else [])
            for name, source in BLOCKS]


def test_the_readme_has_python_blocks() -> None:
    assert len(python_blocks(ROOT / "README.md")) >= 6


@pytest.mark.parametrize("source", _params())
def test_block_runs_alone(source: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)       # the blocks write files (solutions, pages, figures)
    namespace = {"__name__": "__readme__"}
    begin = time.perf_counter()
    with warnings.catch_warnings():
        # a block may show a solve that warns (ConvergenceWarning) on a loaded machine; the test
        # is that the code runs as written, the solvers' own tests check convergence
        warnings.simplefilter("ignore", pinflex.ConvergenceWarning)
        exec(compile(source, "<readme block>", "exec"), namespace)
    assert time.perf_counter() - begin < 120.0
