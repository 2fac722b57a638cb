"""Locating example-robot-data's URDFs (the extra pinflex[robots]) and the error without it."""

from __future__ import annotations

from importlib import metadata

import pinocchio as pin
import pytest

from pinflex import ModelError
from pinflex.model import robot_data


def test_the_ur5_and_the_panda_are_found_where_the_package_installs_them(robots):
    robots_dir = robot_data.robots_directory()
    assert robots_dir == robot_data.package_share() / "example-robot-data" / "robots"
    for urdf in ("ur_description/urdf/ur5_robot.urdf", "panda_description/urdf/panda.urdf"):
        assert (robots_dir / urdf).is_file()


def test_the_share_folder_resolves_the_meshes_for_pinocchio(robots):
    urdf = robot_data.robots_directory() / "ur_description/urdf/ur5_robot.urdf"
    model = pin.buildModelFromUrdf(str(urdf))
    geometry = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.VISUAL,
                                     package_dirs=[str(robot_data.package_share())])
    assert model.nq == 6
    assert geometry.ngeoms > 0


def _missing(name):
    raise metadata.PackageNotFoundError(name)


@pytest.mark.parametrize("locate", [robot_data.package_share, robot_data.robots_directory])
def test_a_missing_package_is_a_model_error_naming_it(monkeypatch, locate):
    monkeypatch.setattr(robot_data.metadata, "distribution", _missing)
    with pytest.raises(ModelError) as error:
        locate()
    assert robot_data.PACKAGE in str(error.value)


def test_an_installed_package_without_the_robots_folder_is_a_model_error(monkeypatch, tmp_path):
    class OldDistribution:
        version = "5.0.0"

        def locate_file(self, relative):
            return tmp_path / relative

    monkeypatch.setattr(robot_data.metadata, "distribution", lambda name: OldDistribution())
    with pytest.raises(ModelError) as error:
        robot_data.robots_directory()
    assert robot_data.PACKAGE in str(error.value)
