"""Fixtures of the fault suite."""

from __future__ import annotations

from pathlib import Path

import pytest

#: The paper's case 4 on the one-mode arm, as a problem file: cheap to solve, long enough to
#: interrupt.
CASE_4_ONE_MODE = """\
duration = 3.0
start = {tip = [1.4, 0.0]}
goal = {tip = [1.27, 0.1]}
[arm]
model = "paper_arm"
n_modes = 1
[weights]
w_phi = 50.0
w_tau = 1.0
w_v = 50.0
"""


@pytest.fixture
def problem_file(tmp_path: Path) -> Path:
    """``tmp_path / "p.toml"``: case 4 on the one-mode arm."""
    path = tmp_path / "p.toml"
    path.write_text(CASE_4_ONE_MODE)
    return path
