"""Issue 13, class 10: what the main job imports is what `pip install .` installs.

yourdfpy (and the trimesh[easy] stack it pulls: embreex, manifold3d, shapely, networkx, ...) is
the ``urdf`` extra; loading an arm, solving, drawing and replaying must not import it, or a
plain install would break. Each check runs in a fresh interpreter, so that nothing imported by
other tests hides an import.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

MAIN_JOB = """
import sys, pinflex
from pinflex.viz.plots import save_figures
from pinflex.viz.visualisation import export_html
arm = pinflex.load_paper_arm()
problem = pinflex.paper_case(4)
direct = pinflex.solve_direct(problem, 10, max_iterations=5)
print(sorted(name for name in ("yourdfpy", "trimesh", "embreex", "manifold3d", "shapely")
             if name in sys.modules))
"""


def test_the_main_job_imports_no_optional_package():
    run = subprocess.run([sys.executable, "-c", MAIN_JOB], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip().splitlines()[-1] == "[]"


def test_writing_a_urdf_without_the_extra_is_a_clear_error(monkeypatch, tmp_path):
    """Where yourdfpy is missing, write_urdf names the extra (a PinflexError), not an
    ImportError from deep inside."""
    import pinflex
    from pinflex.model.description import ArmParameters, write_urdf

    monkeypatch.setitem(sys.modules, "yourdfpy", None)     # import yourdfpy -> ImportError
    with pytest.raises(pinflex.PinflexError, match=r"pinflex\[urdf\]"):
        write_urdf(ArmParameters.from_toml(pinflex.MODELS_DIR / "paper_arm.toml"), tmp_path / "arm.urdf")
