"""export_html: the page is self-contained, holds the arm, and its beam is the arm's deformed beam.

The page is read back the way meshcat's viewer reads it: each base64 command is unpacked with
msgpack (umsgpack, meshcat's own packer), and the scene is rebuilt from the lowered commands:
geometry sizes from set_object, poses from the set_animation keyframes.
"""

from __future__ import annotations

import base64
import itertools
import json
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from scipy.spatial.transform import Rotation

import pinflex
from pinflex import InputError

ONE_SECOND_SAMPLES = 31       # samples at k / 30 s: every frame at 30 fps falls on a sample


def simulated(arm: pinflex.FlexibleArm, duration: float = 1.0,
              samples: int = ONE_SECOND_SAMPLES) -> pinflex.Simulation:
    """A motion from a bent, turned pose, so that the beam is deformed at every frame: joint 1
    driven by 0.04 sin(2 pi t) N m, the others by constant torques of +-0.01 N m."""
    q0 = np.concatenate([np.linspace(0.3, -0.4, arm.n_joints),
                         3e-3 * (-0.2) ** np.arange(arm.n_modes)])
    steady = 0.01 * (-1.0) ** np.arange(arm.n_joints)

    def torque(t: float, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return np.concatenate([[0.04 * np.sin(2.0 * np.pi * t)], steady[1:]])

    return pinflex.simulate(arm, q0, np.zeros(arm.nq), duration, torque=torque,
                            n_samples=samples, rtol=1e-9, atol=1e-11)


def read_page(path: Path) -> tuple[str, dict, list[dict]]:
    """(text, manifest, commands) of an exported page; commands unpacked as the viewer does."""
    text = path.read_text(encoding="utf-8")

    def block(name: str) -> str:
        match = re.search(rf'<script type="application/json" id="{name}">(.*?)</script>', text,
                          re.S)
        assert match, f"no {name} block in {path}"
        return match.group(1)

    commands = [umsgpack.unpackb(base64.b64decode(c)) for c in json.loads(block("pinflex-commands"))]
    return text, json.loads(block("pinflex-scene")), commands


def objects_of(commands: list[dict]) -> dict[str, dict]:
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def animation_of(commands: list[dict]) -> dict[str, dict]:
    """path -> {track name: (frames (k,), values (k, d))} of the one set_animation command."""
    [command] = [c for c in commands if c["type"] == "set_animation"]
    clips = {}
    for entry in command["animations"]:
        clip = entry["clip"]
        clips[entry["path"]] = {
            "fps": clip["fps"],
            **{track["name"].lstrip("."): (np.array([k["time"] for k in track["keys"]]),
                                            np.array([k["value"] for k in track["keys"]]))
               for track in clip["tracks"]}}
    return clips


def segment_ends(objects: dict, clips: dict, path: str, frame: int) -> tuple[np.ndarray, ...]:
    """Both ends (3,) of a beam box at a keyframe, from its size, pose and scale as drawn."""
    [geometry] = objects[path]["geometries"]
    clip = clips[path]
    centre = clip["position"][1][frame]
    rotation = Rotation.from_quat(clip["quaternion"][1][frame]).as_matrix()
    half = rotation @ np.array([0.5 * clip["scale"][1][frame][0] * geometry["width"], 0.0, 0.0])
    return centre - half, centre + half


def line_points(objects: dict, path: str) -> np.ndarray:
    """Vertices (k, 3) of a line object (float32 in the page)."""
    [geometry] = objects[path]["geometries"]
    packed = geometry["data"]["attributes"]["position"]["array"]
    return np.frombuffer(packed.data, dtype=np.float32).reshape(-1, 3).astype(float)


def beam_paths(manifest: dict) -> list[str]:
    return manifest["beam_segments"]


@pytest.fixture(scope="module")
def paper_motion(paper_arm) -> pinflex.Simulation:
    return simulated(paper_arm)


@pytest.fixture(scope="module")
def paper_page(paper_motion, tmp_path_factory) -> tuple[Path, str, dict, list[dict]]:
    path = pinflex.export_html(paper_motion, tmp_path_factory.mktemp("html") / "paper.html")
    return (path, *read_page(path))


# ---------------------------------------------------------------------------------------------
# The file
# ---------------------------------------------------------------------------------------------


def test_the_page_is_one_self_contained_file(paper_page):
    path, text, _, commands = paper_page
    assert path.is_file() and path.suffix == ".html"
    assert path.stat().st_size < 5e6
    # nothing to fetch: no remote or protocol-relative src/href, no stylesheet or frame links
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", text, re.I)
    assert not re.search(r"<(?:link|iframe|img)\b", text, re.I)
    assert "viewer.connect(" not in text                   # no websocket to a meshcat server
    # meshcat's viewer is inlined, byte for byte as the package ships it
    import meshcat
    bundle = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    assert bundle.read_text(encoding="utf-8") in text
    assert {c["type"] for c in commands} == {"set_object", "set_transform", "set_property",
                                              "set_animation"}
    assert commands[-1]["type"] == "set_animation"         # after every object it animates
    assert not list(path.parent.glob("*.part"))


def test_the_scene_holds_the_arms_objects(paper_page, paper_arm):
    _, _, manifest, commands = paper_page
    objects = objects_of(commands)
    root = "/meshcat/paper_arm"
    expected = ({f"{root}/links/link1", f"{root}/links/link2", f"{root}/payload",
                 f"{root}/elastic_tip_trace"}
                | {f"{root}/hubs/{name}" for name in paper_arm.joint_names}
                | {f"{root}/links/link3/segment_{s:03d}" for s in range(24)})
    assert expected <= set(objects)
    assert set(manifest["objects"]) == set(objects)
    assert f"{root}/desired_path" not in objects           # none asked for, none in the problem
    # the rigid links are as long as the Pinocchio model's joint offsets (0.3 m each)
    for link in ("link1", "link2"):
        [box] = objects[f"{root}/links/{link}"]["geometries"]
        assert box["type"] == "BoxGeometry" and box["width"] == pytest.approx(0.3, abs=1e-12)
    assert objects[f"{root}/payload"]["geometries"][0]["type"] == "SphereGeometry"
    assert objects[f"{root}/hubs/joint1"]["geometries"][0]["type"] == "CylinderGeometry"
    # 24 boxes span the 0.8 m beam
    widths = [objects[p]["geometries"][0]["width"] for p in beam_paths(manifest)]
    assert sum(widths) == pytest.approx(paper_arm.beam.length, abs=1e-12)


def test_title_label_and_names_state_the_magnification(paper_motion, tmp_path):
    text, manifest, commands = read_page(
        pinflex.export_html(paper_motion, tmp_path / "x25.html", magnification=25.0))
    title = re.search(r"<title>(.*?)</title>", text).group(1)
    assert "x25" in title and "paper_arm" in title
    assert "deflection x25" in re.search(r'<div id="pinflex-label">(.*?)</div>', text, re.S).group(1)
    assert manifest["magnification"] == 25.0
    # the drawn tip's path is its own, named line beside the true elastic tip's
    assert {"/meshcat/paper_arm/magnified_tip_trace", "/meshcat/paper_arm/elastic_tip_trace"} \
        <= set(objects_of(commands))
    _, _, commands = read_page(pinflex.export_html(paper_motion, tmp_path / "x1.html"))
    assert "/meshcat/paper_arm/magnified_tip_trace" not in objects_of(commands)


# ---------------------------------------------------------------------------------------------
# Time
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(("fps", "frames"), [(30.0, 31), (24.0, 25), (10.0, 11), (7.5, 9)])
def test_one_keyframe_per_frame_and_the_clip_lasts_the_motion(paper_motion, tmp_path, fps, frames):
    _, manifest, commands = read_page(pinflex.export_html(paper_motion, tmp_path / "a.html", fps=fps))
    clips = animation_of(commands)
    assert manifest["frames"] == frames and set(clips) == set(manifest["animated"])
    duration = paper_motion.t[-1] - paper_motion.t[0]
    expected = np.arange(frames, dtype=float)
    if duration * fps % 1.0:                                # 7.5 frames: one more key at the end
        expected[-1] = duration * fps
    for clip in clips.values():
        assert clip["fps"] == fps
        for times, values in (clip[name] for name in ("position", "quaternion", "scale")
                              if name in clip):
            np.testing.assert_array_equal(times, expected)
            assert len(values) == frames
        assert clip["position"][0][-1] / fps == pytest.approx(duration, abs=1e-12)   # real time


def test_a_three_second_paper_arm_motion_stays_small(paper_arm, tmp_path):
    motion = simulated(paper_arm, duration=3.0, samples=91)
    path = pinflex.export_html(motion, tmp_path / "three.html", magnification=10.0)
    _, manifest, _ = read_page(path)
    assert manifest["frames"] == 91
    assert path.stat().st_size < 5e6


# ---------------------------------------------------------------------------------------------
# The drawn beam is the arm's beam
# ---------------------------------------------------------------------------------------------


def check_beam(arm: pinflex.FlexibleArm, motion: object, q: np.ndarray, page: Path,
               frames: list[int], magnification: float = 1.0) -> None:
    """At each keyframe k, drawn at sample q[k]: each flexible link's boxes join end to end from
    its joint along (x, m w(x)) in its frame, where the joints ride the drawn (magnified)
    deformation of the links before them, and the last ends at the drawn elastic tip, to 1e-9 m."""
    _, manifest, commands = read_page(page)
    objects, clips = objects_of(commands), animation_of(commands)
    root = f"/meshcat/{manifest['arm']}/links"
    data = arm.model.createData()
    nj = arm.n_joints
    for k in frames:
        drawn = q[k].copy()
        drawn[nj:] *= magnification
        pin.forwardKinematics(arm.model, data, arm.coordinate_map @ drawn)
        for link in arm.flexible_links:
            paths = [p for p in beam_paths(manifest) if p.startswith(f"{root}/{link.name}/")]
            x = np.linspace(0.0, link.beam.length, len(paths) + 1)
            ends = [segment_ends(objects, clips, p, k) for p in paths]
            frame = pin.updateFramePlacement(arm.model, data, link.frame)
            np.testing.assert_allclose(ends[0][0], data.oMi[link.pin_joint].translation, rtol=0,
                                       atol=1e-9)
            for (_, end), (start, _) in itertools.pairwise(ends):
                np.testing.assert_allclose(end, start, rtol=0, atol=1e-9)
            points = np.array([ends[0][0]] + [end for _, end in ends])
            local = (points - frame.translation) @ frame.rotation      # into the link's axes
            np.testing.assert_allclose(local[:, 0], x, rtol=0, atol=1e-9)
            np.testing.assert_allclose(
                local[:, 1], magnification * link.beam.deflection(x, q[k, nj:][link.modes]),
                rtol=0, atol=1e-9)
            np.testing.assert_allclose(local[:, 2], 0.0, rtol=0, atol=1e-9)
        if arm.flexible_links[-1].joint != nj - 1:
            continue                      # a rigid last link: the beam ends at its joint
        np.testing.assert_allclose(points[-1, :2], arm.elastic_tip(drawn), rtol=0, atol=1e-9)
        if magnification != 1.0 and len(arm.flexible_links) == 1:
            tip, rigid = arm.elastic_tip(q[k]), arm.rigid_tip(q[k, :nj])
            np.testing.assert_allclose(points[-1, :2], rigid + magnification * (tip - rigid),
                                       rtol=0, atol=1e-9)
        payload = clips.get(f"/meshcat/{manifest['arm']}/payload")
        if payload is not None:
            np.testing.assert_allclose(payload["position"][1][k], points[-1], rtol=0, atol=1e-9)


def test_the_beam_ends_at_the_arms_elastic_tip(paper_page, paper_arm, paper_motion):
    path, *_ = paper_page
    assert np.max(np.abs(paper_motion.delta)) > 1e-3        # the beam is visibly deformed
    check_beam(paper_arm, paper_motion, paper_motion.q, path, frames=[0, 7, 19, 30])


def test_the_beam_drawn_magnified_is_the_deflection_times_the_factor(paper_arm, paper_motion,
                                                                     tmp_path):
    path = pinflex.export_html(paper_motion, tmp_path / "m.html", magnification=10.0, segments=40)
    check_beam(paper_arm, paper_motion, paper_motion.q, path, frames=[0, 11, 30],
               magnification=10.0)


def test_between_samples_the_pose_follows_the_motion(paper_arm, tmp_path):
    # samples every 25 ms, frames every 1/120 s: the frames between samples are interpolated,
    # cubic Hermite from positions and velocities (a Simulation has both), linear from the
    # positions alone; the far end of the beam is compared with the elastic tip of the same
    # motion sampled at every frame
    coarse, fine = simulated(paper_arm, samples=41), simulated(paper_arm, samples=121)
    positions_only = SimpleNamespace(arm=paper_arm, t=coarse.t, q=coarse.q)
    for motion, tolerance in ((coarse, 1e-4), (positions_only, 1e-3)):
        _, manifest, commands = read_page(pinflex.export_html(motion, tmp_path / "c.html", fps=120))
        objects, clips = objects_of(commands), animation_of(commands)
        last = manifest["beam_segments"][-1]
        ends = np.array([segment_ends(objects, clips, last, k)[1][:2] for k in range(121)])
        assert np.max(np.linalg.norm(ends - fine.elastic_tip, axis=1)) < tolerance
        np.testing.assert_allclose(ends[::3], coarse.elastic_tip, rtol=0, atol=1e-9)  # samples


def test_the_trace_is_the_elastic_tip_at_every_sample(paper_page, paper_motion):
    _, _, _, commands = paper_page
    points = line_points(objects_of(commands), "/meshcat/paper_arm/elastic_tip_trace")
    np.testing.assert_allclose(points[:, :2], paper_motion.elastic_tip, rtol=0, atol=1e-6)


@pytest.mark.parametrize("name", ["two_link_vertical", "four_link", "deluca_two_link",
                                  "three_link_two_flexible"])
def test_other_bundled_arms(name, tmp_path):
    arm = pinflex.FlexibleArm.from_urdf(pinflex.bundled_model(name))
    motion = simulated(arm, duration=0.5, samples=16)
    path = pinflex.export_html(motion, tmp_path / f"{name}.html", segments=20)
    _, manifest, commands = read_page(path)
    objects = objects_of(commands)
    root = f"/meshcat/{name}"
    flexible = [link.name for link in arm.flexible_links]
    rigid = [f"link{i}" for i in range(1, arm.n_joints) if f"link{i}" not in flexible]
    assert {f"{root}/links/{link}" for link in rigid} <= set(objects)
    assert {f"{root}/hubs/{joint}" for joint in arm.joint_names} <= set(objects)
    assert len(beam_paths(manifest)) == 20 * len(flexible)
    for name in flexible:
        assert sum(p.startswith(f"{root}/links/{name}/") for p in beam_paths(manifest)) == 20
    assert manifest["frames"] == 16
    check_beam(arm, motion, motion.q, path, frames=[0, 8, 15])
    check_beam(arm, motion, motion.q, pinflex.export_html(
        motion, tmp_path / f"{name}_x20.html", segments=20, magnification=20.0), frames=[8],
        magnification=20.0)


# ---------------------------------------------------------------------------------------------
# Solutions and desired paths
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def one_mode_problem() -> pinflex.PointToPoint:
    arm = pinflex.load_paper_arm(n_modes=1)
    return pinflex.PointToPoint(arm, pinflex.Tip(1.4, 0.0), pinflex.Tip(1.27, 0.1), 3.0,
                                pinflex.Weights(50.0, 1.0, 50.0))


def test_a_solution_built_from_a_trajectory(one_mode_problem, tmp_path):
    arm = one_mode_problem.arm
    motion = simulated(arm, duration=3.0, samples=91)
    solution = pinflex.Solution(one_mode_problem, motion.t, motion.x, np.zeros_like(motion.x),
                                np.zeros(one_mode_problem.n_parameters), converged=False)
    path = pinflex.export_html(solution, tmp_path / "solution.html")
    _, manifest, _ = read_page(path)
    assert manifest["frames"] == 91 and manifest["arm"] == "paper_arm"
    check_beam(arm, solution, solution.x[:, : arm.nq], path, frames=[0, 45, 90])


def test_a_solved_point_to_point_motion(one_mode_problem, tmp_path):
    solution = pinflex.solve(one_mode_problem, tol=1e-3, branches=False)
    assert solution.converged
    _, manifest, commands = read_page(pinflex.export_html(solution, tmp_path / "solved.html"))
    assert manifest["frames"] == 91
    # the solver's mesh is not the frames' grid: the drawn tip ends where the solution does
    objects, clips = objects_of(commands), animation_of(commands)
    last = manifest["beam_segments"][-1]
    for k, sample in ((0, 0), (90, -1)):
        end = segment_ends(objects, clips, last, k)[1]
        np.testing.assert_allclose(end[:2], solution.elastic_tip[sample], rtol=0, atol=1e-9)
    trace = line_points(objects, "/meshcat/paper_arm/elastic_tip_trace")
    np.testing.assert_allclose(trace[:, :2], solution.elastic_tip, rtol=0, atol=1e-6)


def circle(t: np.ndarray) -> np.ndarray:
    """A desired tip path (m) in time (s): MODEL.md's circle about (1.3, 0)."""
    angle = np.pi * np.asarray(t) / 3.0
    return np.column_stack([1.3 + 0.1 * np.cos(angle), 0.1 * np.sin(angle)])


def test_a_problem_with_a_desired_tip_gets_its_path_and_a_marker(paper_arm, paper_motion, tmp_path):
    motion = SimpleNamespace(t=paper_motion.t, x=paper_motion.x,
                             problem=SimpleNamespace(arm=paper_arm, desired_tip=circle))
    _, manifest, commands = read_page(pinflex.export_html(motion, tmp_path / "path.html"))
    objects, clips = objects_of(commands), animation_of(commands)
    line = line_points(objects, "/meshcat/paper_arm/desired_path")
    np.testing.assert_allclose(line[:, :2], circle(np.linspace(0.0, 1.0, len(line))), atol=1e-6)
    marker = clips["/meshcat/paper_arm/desired_tip"]["position"][1]
    np.testing.assert_allclose(marker[:, :2], circle(np.arange(31) / 30.0), atol=1e-12)
    assert manifest["desired_path"] is True


def test_a_given_desired_path_is_drawn(paper_motion, tmp_path):
    given = np.array([[1.4, 0.0], [1.35, 0.05], [1.27, 0.1]])
    _, _, commands = read_page(pinflex.export_html(paper_motion, tmp_path / "given.html",
                                                   desired_path=given))
    line = line_points(objects_of(commands), "/meshcat/paper_arm/desired_path")
    np.testing.assert_allclose(line[:, :2], given, atol=1e-6)


# ---------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------


def motion_like(motion: pinflex.Simulation, **changes: object) -> SimpleNamespace:
    fields = {"arm": motion.arm, "t": motion.t, "q": motion.q, "dq": motion.dq}
    fields.update(changes)
    return SimpleNamespace(**{k: v for k, v in fields.items() if v is not None})


def reversed_t(m):
    return motion_like(m, t=m.t[::-1])


def nan_q(m):
    q = m.q.copy()
    q[3, 1] = np.nan
    return motion_like(m, q=q)


@pytest.mark.parametrize(("make", "match"), [
    (lambda m: 42, "motion must be a pinflex.Solution or pinflex.Simulation"),
    (lambda m: SimpleNamespace(t=m.t, q=m.q), "pinflex.Solution or pinflex.Simulation"),
    (lambda m: SimpleNamespace(t=m.t, q=m.q, arm="paper_arm"), "FlexibleArm"),
    (lambda m: motion_like(m, t=np.array([])), "at least 2 sample times"),
    (lambda m: motion_like(m, t=m.t[:1], q=m.q[:1], dq=m.dq[:1]), "at least 2 sample times"),
    (reversed_t, "strictly increasing"),
    (lambda m: motion_like(m, t=np.where(m.t > 0.5, np.nan, m.t)), "motion.t contains non-finite"),
    (lambda m: motion_like(m, t=["a"] * len(m.t)), "motion.t must be an array of real numbers"),
    (nan_q, r"motion.q contains non-finite values \(first at index \(3, 1\)\)"),
    (lambda m: motion_like(m, q=m.q[:, :3]), r"motion.q must have shape \(n_t, n\)"),
    (lambda m: motion_like(m, dq=m.dq[:-1]), "motion.dq must have the shape"),
    (lambda m: SimpleNamespace(arm=m.arm, t=m.t, x=m.x[:, :-1]), r"motion.x must have shape"),
])
def test_bad_motions_are_refused(paper_motion, tmp_path, make, match):
    with pytest.raises(InputError, match=match):
        pinflex.export_html(make(paper_motion), tmp_path / "bad.html")
    assert not (tmp_path / "bad.html").exists()


@pytest.mark.parametrize(("options", "match"), [
    ({"magnification": 0.0}, "magnification must be a finite number > 0"),
    ({"magnification": -2.0}, "magnification must be a finite number > 0"),
    ({"magnification": float("nan")}, "magnification"),
    ({"magnification": "10"}, "magnification"),
    ({"fps": 0}, "fps must be a finite number > 0"),
    ({"fps": float("inf")}, "fps"),
    ({"fps": 1e6}, "more than 100000"),
    ({"segments": 19}, "segments must be an integer from 20"),
    ({"segments": 24.0}, "segments must be an integer"),
    ({"segments": True}, "segments"),
    ({"segments": 1001}, "to 1000"),
    ({"desired_path": np.zeros(3)}, r"desired_path must have shape \(k, 2\)"),
    ({"desired_path": np.zeros((1, 2))}, r"desired_path must have shape \(k, 2\)"),
    ({"desired_path": np.array([[0.0, 1.0], [np.inf, 0.0]])}, "desired_path contains non-finite"),
])
def test_bad_options_are_refused(paper_motion, tmp_path, options, match):
    with pytest.raises(InputError, match=match):
        pinflex.export_html(paper_motion, tmp_path / "bad.html", **options)
    assert not (tmp_path / "bad.html").exists()


def test_bad_desired_tips_are_refused(paper_arm, paper_motion, tmp_path):
    for desired, match in ((lambda t: np.zeros(len(t)), r"desired_tip\(t\) must return shape"),
                           (lambda t: 1 / 0, "desired_tip.* failed: division by zero")):
        motion = SimpleNamespace(t=paper_motion.t, q=paper_motion.q,
                                 problem=SimpleNamespace(arm=paper_arm, desired_tip=desired))
        with pytest.raises(InputError, match=match):
            pinflex.export_html(motion, tmp_path / "bad.html")


def test_bad_paths_are_refused(paper_motion, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    with pytest.raises(InputError, match=r"cannot create the folder .*a_file"):
        pinflex.export_html(paper_motion, blocker / "sub" / "out.html")
    with pytest.raises(InputError, match="is a folder"):
        pinflex.export_html(paper_motion, tmp_path)
    with pytest.raises(InputError, match="path must be a file path"):
        pinflex.export_html(paper_motion, 3)
    with pytest.raises(InputError, match="path must be a file path"):
        pinflex.export_html(paper_motion, "")


def test_the_folder_is_created_and_a_file_replaced(paper_motion, tmp_path):
    target = tmp_path / "new" / "deeper" / "replay.html"
    assert pinflex.export_html(paper_motion, str(target)) == target
    first = target.stat().st_size
    pinflex.export_html(paper_motion, target, segments=60)
    assert target.stat().st_size > first
    assert [p.name for p in target.parent.iterdir()] == ["replay.html"]


def test_a_failed_solve_says_not_converged_in_the_pages_title(paper_arm, tmp_path):
    motion = simulated(paper_arm, duration=0.2, samples=21)
    problem = pinflex.paper_case(4, paper_arm)
    failed = pinflex.Solution(problem, motion.t, motion.x, np.zeros_like(motion.x),
                              np.zeros(problem.n_parameters), converged=False)
    text, manifest, _ = read_page(pinflex.export_html(failed, tmp_path / "failed.html"))
    assert manifest["converged"] is False
    assert re.search(r"<title>[^<]*not converged</title>", text)
    text, manifest, _ = read_page(pinflex.export_html(motion, tmp_path / "motion.html"))
    assert manifest["converged"] is True and "not converged" not in text


def test_the_frame_holds_every_joint_over_the_motion(paper_arm, tmp_path):
    motion = simulated(paper_arm, duration=0.5, samples=51)
    _, manifest, _ = read_page(pinflex.export_html(motion, tmp_path / "motion.html"))
    frame = manifest["frame"]
    centre, half = np.array(frame["centre"][:2]), np.array(frame["half_extent"])
    tips = np.vstack([motion.rigid_tip, motion.elastic_tip, [[0.0, 0.0]]])   # the base joint too
    assert np.all(np.abs(tips - centre) <= half)
    assert frame["lift"] > 0.0


def test_an_arm_whose_last_link_is_rigid(middle_flexible_arm, tmp_path):
    """The beam in the middle drawn deformed, the rigid last link a box from its joint (riding
    the beam's deformed tip) to the tip, and the tip inside the camera's frame."""
    arm = middle_flexible_arm
    motion = simulated(arm, duration=0.5, samples=16)
    path = pinflex.export_html(motion, tmp_path / "middle.html", segments=20, magnification=20.0)
    _, manifest, commands = read_page(path)
    objects = objects_of(commands)
    assert {"/meshcat/middle_flexible/links/link1",
            "/meshcat/middle_flexible/links/link3"} <= set(objects)
    assert len(beam_paths(manifest)) == 20
    check_beam(arm, motion, motion.q, path, frames=[0, 8, 15], magnification=20.0)
