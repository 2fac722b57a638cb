"""Where the optional package ``example-robot-data`` keeps the real robots' URDFs and meshes.

``example-robot-data`` (the extra ``pinflex[robots]``) holds data only, no Python module: its
wheel installs the robots under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``
(``ur_description/urdf/ur5_robot.urdf``, ``panda_description/urdf/panda.urdf``, ...). Their
meshes are named ``package://example-robot-data/...``, so Pinocchio finds them with
``package_dirs=[package_share()]``. pinflex reads these files where they are and copies none.
"""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

from ..errors import ModelError

__all__ = ["PACKAGE", "package_share", "robots_directory"]

#: The distribution's name, as pip knows it.
PACKAGE = "example-robot-data"
_SHARE = "cmeel.prefix/share"
_ROBOTS = "example-robot-data/robots"


def package_share() -> Path:
    """The ``cmeel.prefix/share`` folder of the installed ``example-robot-data`` (Pinocchio's
    ``package_dirs`` for its ``package://example-robot-data/`` meshes).

    Raises :class:`~pinflex.errors.ModelError` naming the package and how to install it when it is
    missing, or when the installed version lacks the robots folder (versions before 6.0 kept it
    elsewhere).
    """
    try:
        distribution = metadata.distribution(PACKAGE)
    except metadata.PackageNotFoundError:
        raise ModelError(f"the real robots' URDFs come from the package {PACKAGE}, which is not "
                         f'installed: pip install "pinflex[robots]" (or pip install '
                         f'"{PACKAGE}>=6.0")') from None
    share = Path(distribution.locate_file(_SHARE))
    if not (share / _ROBOTS).is_dir():
        raise ModelError(f"{PACKAGE} {distribution.version} is installed but has no folder "
                         f"{share / _ROBOTS}: pinflex needs {PACKAGE} >= 6.0 "
                         f'(pip install "pinflex[robots]")')
    return share


def robots_directory() -> Path:
    """The folder of the robots' descriptions, ``cmeel.prefix/share/example-robot-data/robots``
    (one ``<name>_description`` folder per robot); a :class:`~pinflex.errors.ModelError` as
    :func:`package_share` says when the package is missing."""
    return package_share() / _ROBOTS
