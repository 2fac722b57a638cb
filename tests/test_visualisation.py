"""export_html: the page is self-contained, holds the arm, and its beam is the arm's deformed beam.

The page is read back the way meshcat's viewer reads it: each base64 command is unpacked with
msgpack (umsgpack, meshcat's own packer), and the scene is rebuilt from the lowered commands:
geometry sizes from set_object, poses from the set_animation keyframes.
"""

from __future__ import annotations

import base64
import gzip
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

    packed = json.loads(block("pinflex-commands"))
    if isinstance(packed, dict):          # a spatial page: gzip of the commands, each after its length
        joined, packed = gzip.decompress(base64.b64decode(packed["gzip"])), []
        at = 0
        while at < len(joined):
            length = int.from_bytes(joined[at:at + 4], "little")
            packed.append(base64.b64encode(joined[at + 4:at + 4 + length]))
            at += 4 + length
    commands = [umsgpack.unpackb(base64.b64decode(c)) for c in packed]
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


# ---------------------------------------------------------------------------------------------
# Spatial arms: the URDF's meshes, the flexible link a tube along its 3-D centreline
# ---------------------------------------------------------------------------------------------


def swing(arm: pinflex.FlexibleArm, duration: float = 0.5, samples: int = 16,
          bending: float = 4e-3, twist: float = 0.02, desired_tip=None) -> SimpleNamespace:
    """What a Solution gives (problem.arm, t, x): the joints swung smoothly from a bent pose,
    theta(t) = theta_0 + 0.3 sin^2(pi t / 2 T), and every mode vibrating at 3 Hz, bending
    coordinates of amplitude ``bending`` (m) and twists of ``twist`` (rad), velocities exact."""
    t = np.linspace(0.0, duration, samples)
    nj = arm.n_joints
    theta0 = np.linspace(0.4, -1.1, nj)
    angle = np.pi * t / (2.0 * duration)
    theta = theta0 + 0.3 * np.sin(angle)[:, None] ** 2
    dtheta = 0.3 * np.pi / (2.0 * duration) * np.sin(2.0 * angle)[:, None] * np.ones(nj)
    amplitude = np.concatenate([family_amplitudes(link, bending, twist)
                                for link in arm.flexible_links])
    omega = 2.0 * np.pi * 3.0
    phi = amplitude * np.sin(omega * t + 0.4)[:, None]
    dphi = amplitude * omega * np.cos(omega * t + 0.4)[:, None]
    x = np.hstack([theta, phi, dtheta, dphi])
    return SimpleNamespace(t=t, x=x, problem=SimpleNamespace(arm=arm, desired_tip=desired_tip))


def family_amplitudes(link, bending: float, twist: float) -> np.ndarray:
    """Per modal coordinate [phi_y, phi_z, theta] of a spatial link: bending or twist, halved
    from mode to mode, the z family's of opposite sign."""
    beam = link.beam
    parts = [bending * 0.5 ** np.arange(beam.n_y),
             -0.7 * bending * 0.5 ** np.arange(beam.n_z)]
    n_twist = beam.n_modes - beam.n_y - beam.n_z
    parts.append(twist * 0.5 ** np.arange(n_twist))
    return np.concatenate(parts)


def tube_ends(objects: dict, clips: dict, path: str, frame: int) -> tuple[np.ndarray, ...]:
    """Both ends (3,) of a tube segment at a keyframe: a cylinder of height h turned onto its
    node's x axis, the node stretched along x by its scale."""
    [geometry] = objects[path]["geometries"]
    clip = clips[path]
    centre = clip["position"][1][frame]
    rotation = Rotation.from_quat(clip["quaternion"][1][frame]).as_matrix()
    half = 0.5 * clip["scale"][1][frame][0] * geometry["height"] * rotation[:, 0]
    return centre - half, centre + half


def drawn_kinematics(arm: pinflex.FlexibleArm, q: np.ndarray, magnification: float):
    """Pinocchio's data at q (n,) with the modal coordinates magnified."""
    drawn = np.array(q, dtype=float)
    drawn[arm.n_joints:] *= magnification
    data = arm.model.createData()
    pin.forwardKinematics(arm.model, data, arm.coordinate_map @ drawn)
    return drawn, data


def check_tube(arm: pinflex.FlexibleArm, q: np.ndarray, page: Path, frames: list[int],
               magnification: float = 1.0) -> None:
    """At each keyframe k (drawn at sample q[k]): each flexible link's segments join end to end
    from its clamp's origin, every end at (x_s, m v(x_s), m w(x_s)) in its clamp frame, the last
    at the origin of its last tip joint, which carries the rest of the arm, to 1e-9 m."""
    _, manifest, commands = read_page(page)
    objects, clips = objects_of(commands), animation_of(commands)
    root, nj = f"/meshcat/{manifest['arm']}/links", arm.n_joints
    for k in frames:
        _, data = drawn_kinematics(arm, q[k], magnification)
        for link in arm.flexible_links:
            paths = [p for p in beam_paths(manifest) if p.startswith(f"{root}/{link.name}/")]
            ends = [tube_ends(objects, clips, p, k) for p in paths]
            for (_, end), (start, _) in itertools.pairwise(ends):
                np.testing.assert_allclose(end, start, rtol=0, atol=1e-9)
            points = np.array([ends[0][0]] + [end for _, end in ends])
            joint = data.oMi[link.pin_joint]
            origin = joint.act(arm.model.frames[link.frame].placement.translation)
            axes = joint.rotation @ link.clamp_rotation
            local = (points - origin) @ axes
            x = np.linspace(0.0, link.beam.length, len(paths) + 1)
            phi = magnification * q[k, nj:][link.modes]
            beam = link.beam
            np.testing.assert_allclose(local[:, 0], x, rtol=0, atol=1e-9)
            np.testing.assert_allclose(local[:, 1], beam.bending_y.deflection(x, phi[:beam.n_y]),
                                       rtol=0, atol=1e-9)
            np.testing.assert_allclose(
                local[:, 2], beam.bending_z.deflection(x, phi[beam.n_y:beam.n_y + beam.n_z]),
                rtol=0, atol=1e-9)
            last_tip_joint = max(j for j in range(arm.model.njoints)
                                 if arm.model.names[j].startswith(f"{link.name}__tip_"))
            np.testing.assert_allclose(points[-1], data.oMi[last_tip_joint].translation,
                                       rtol=0, atol=1e-9)


@pytest.fixture(scope="module")
def ur5():
    from conftest import robot_arm

    return robot_arm("ur5_flexible_forearm")


@pytest.fixture(scope="module")
def panda():
    from conftest import robot_arm

    return robot_arm("panda_flexible_tool")


@pytest.fixture(scope="module")
def ur5_page(ur5, tmp_path_factory) -> tuple[Path, SimpleNamespace, dict, list[dict]]:
    motion = swing(ur5)
    path = pinflex.export_html(motion, tmp_path_factory.mktemp("ur5") / "ur5.html")
    _, manifest, commands = read_page(path)
    return path, motion, manifest, commands


def mesh_payloads(commands: list[dict]) -> dict[str, object]:
    """path -> the mesh file's data sent with each mesh object."""
    found = {}
    for c in commands:
        if c["type"] != "set_object":
            continue
        body = c["object"]
        if body["object"]["type"] == "_meshfile_object":
            found[c["path"]] = body["object"]["data"]
        elif body["geometries"] and body["geometries"][0]["type"] == "_meshfile_geometry":
            found[c["path"]] = body["geometries"][0]["data"]
    return found


def test_a_spatial_page_holds_each_mesh_once_and_hides_the_flexible_links(ur5_page, ur5):
    from pinflex.viz.spatial_replay import geometry_model, one_material_per_geometry

    path, _, manifest, commands = ur5_page
    assert not list(path.parent.glob("*.part"))
    text = path.read_text(encoding="utf-8")
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", text, re.I)
    assert "viewer.connect(" not in text and path.stat().st_size < 5e6    # gzipped: 3.5 MB
    geometry = geometry_model(ur5)
    drawn = [g for g in geometry.geometryObjects if g.name != "forearm_link_0"]
    assert manifest["hidden_geometries"] == ["forearm_link_0"]
    payloads = mesh_payloads(commands)
    # one object per drawn geometry, each with its own file's data, sent once
    assert sorted(manifest["meshes"]) == sorted(payloads)
    assert sorted(Path(f).name for f in manifest["meshes"].values()) == \
        sorted(Path(g.meshPath).name for g in drawn)
    for drawn_path, file in manifest["meshes"].items():
        assert payloads[drawn_path] == one_material_per_geometry(Path(file).read_bytes())
    texts = [v for v in payloads.values() if isinstance(v, str)]
    assert len(set(texts)) == len(texts) == len(drawn)
    forearm = next(g.meshPath for g in geometry.geometryObjects if g.name == "forearm_link_0")
    assert one_material_per_geometry(Path(forearm).read_bytes()) not in texts
    assert not any("forearm_link_0" in p for p in manifest["objects"])
    # the animation moves the nodes only: no command but set_object carries a mesh
    assert all("_meshfile" not in repr(c) for c in commands if c["type"] != "set_object")


def test_the_meshes_ride_their_joints(ur5_page, ur5):
    from pinflex.viz.spatial_replay import geometry_model

    _, motion, _, commands = ur5_page
    clips = animation_of(commands)
    geometry = geometry_model(ur5)
    q = motion.x[:, : ur5.nq]
    for k in (0, 9, 15):
        _, data = drawn_kinematics(ur5, q[k], 1.0)
        for g in geometry.geometryObjects:
            drawn_path = f"/meshcat/ur5_flexible_forearm/meshes/{g.name}"
            if drawn_path not in clips:
                continue
            pose = data.oMi[g.parentJoint] * g.placement
            np.testing.assert_allclose(clips[drawn_path]["position"][1][k], pose.translation,
                                       rtol=0, atol=1e-9)
            rotation = Rotation.from_quat(clips[drawn_path]["quaternion"][1][k]).as_matrix()
            np.testing.assert_allclose(rotation, pose.rotation, rtol=0, atol=1e-9)


def test_the_ur5_tube_follows_the_deformed_centreline(ur5_page, ur5):
    path, motion, manifest, _ = ur5_page
    q = motion.x[:, : ur5.nq]
    assert np.max(np.abs(q[:, ur5.n_joints:])) > 1e-3                # visibly deformed
    check_tube(ur5, q, path, frames=[0, 7, 15])
    # the wrist rides the tube's end: wrist_1_joint sits where the tube ends
    objects, clips = objects_of(read_page(path)[2]), animation_of(read_page(path)[2])
    last = manifest["beam_segments"][-1]
    _, data = drawn_kinematics(ur5, q[7], 1.0)
    np.testing.assert_allclose(tube_ends(objects, clips, last, 7)[1],
                               data.oMi[ur5.pin_joints[3]].translation, rtol=0, atol=1e-9)
    assert manifest["tube_radius"]["forearm_link"] == pytest.approx(
        np.sqrt((0.020**2 + 0.018**2) / 2.0), rel=1e-3)       # the 40/36 mm tube's gyration


def test_the_panda_tool_ends_at_the_elastic_tip_magnified(panda, tmp_path):
    motion = swing(panda, bending=2e-3)
    q = motion.x[:, : panda.nq]
    path = pinflex.export_html(motion, tmp_path / "panda.html", magnification=20.0)
    check_tube(panda, q, path, frames=[0, 8, 15], magnification=20.0)
    _, manifest, commands = read_page(path)
    objects, clips = objects_of(commands), animation_of(commands)
    assert manifest["hidden_geometries"] == ["tool_0"]
    assert manifest["tube_radius"]["tool"] == pytest.approx(0.01, abs=1e-12)   # its cylinder's
    last = manifest["beam_segments"][-1]
    payload = clips["/meshcat/panda_flexible_tool/meshes/tool_payload_0"]["position"][1]
    for k in (0, 8, 15):
        drawn, _ = drawn_kinematics(panda, q[k], 20.0)
        tip = panda.elastic_tip(drawn)
        np.testing.assert_allclose(tube_ends(objects, clips, last, k)[1], tip, rtol=0, atol=1e-9)
        np.testing.assert_allclose(payload[k], tip, rtol=0, atol=1e-9)   # rides the tip joints
        # the drawn tip is the rigid tip plus 20 times the deflection, to first order
        rigid, true = panda.rigid_tip(q[k, :panda.n_joints]), panda.elastic_tip(q[k])
        assert np.linalg.norm(tip - rigid - 20.0 * (true - rigid)) \
            < 0.05 * np.linalg.norm(20.0 * (true - rigid))
    assert objects["/meshcat/panda_flexible_tool/meshes/tool_payload_0"]["geometries"][0][
        "type"] == "CylinderGeometry"
    traces = {name: line_points(objects, f"/meshcat/panda_flexible_tool/{name}")
              for name in ("elastic_tip_trace", "magnified_tip_trace")}
    np.testing.assert_allclose(traces["elastic_tip_trace"], panda.elastic_tip_batch(q)[0],
                               rtol=0, atol=1e-6)


def test_the_tubes_cross_section_turns_with_the_twist(ur5, tmp_path):
    """Twist alone (no bending): each segment's cross-section axis e1' is the clamp's e1 turned
    by chi(x_mid)^T theta about the beam axis, and every segment's rotation is proper."""
    motion = swing(ur5, bending=0.0, twist=0.05)
    q = motion.x[:, : ur5.nq]
    _, manifest, commands = read_page(pinflex.export_html(motion, tmp_path / "twist.html"))
    clips = animation_of(commands)
    [link] = ur5.flexible_links
    paths = beam_paths(manifest)
    x = np.linspace(0.0, link.beam.length, len(paths) + 1)
    middle = 0.5 * (x[1:] + x[:-1])
    for k in (3, 12):
        _, data = drawn_kinematics(ur5, q[k], 1.0)
        axes = data.oMi[link.pin_joint].rotation @ link.clamp_rotation
        twist = link.beam.torsion.twist(middle, q[k, ur5.n_joints:][link.modes][-1:])
        assert np.max(np.abs(twist)) > 0.01
        for s, segment in enumerate(paths):
            rotation = Rotation.from_quat(clips[segment]["quaternion"][1][k]).as_matrix()
            np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), rtol=0, atol=1e-12)
            assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-12)
            np.testing.assert_allclose(rotation[:, 0], axes[:, 0], rtol=0, atol=1e-9)
            expected = np.cos(twist[s]) * axes[:, 1] + np.sin(twist[s]) * axes[:, 2]
            np.testing.assert_allclose(rotation[:, 1], expected, rtol=0, atol=1e-9)


def test_the_spatial_frame_holds_the_whole_motion(ur5_page, ur5):
    _, motion, manifest, _ = ur5_page
    frame = manifest["frame"]
    low, high = np.array(frame["low"]), np.array(frame["high"])
    q = motion.x[:, : ur5.nq]
    tips = ur5.elastic_tip_batch(q)[0]
    joints = np.array([drawn_kinematics(ur5, state, 1.0)[1].oMi[j].translation
                       for state in q for j in ur5.pin_joints])
    for points in (tips, joints, np.array(frame["outline"])):
        assert np.all(points >= low - 1e-5) and np.all(points <= high + 1e-5)
    # the outline is the hull's vertices: the box's extremes are among them
    outline = np.array(frame["outline"])
    np.testing.assert_allclose(outline.min(axis=0), low, atol=1e-5)
    np.testing.assert_allclose(outline.max(axis=0), high, atol=1e-5)


def test_a_light_spatial_page_draws_the_collision_meshes(ur5, ur5_page, tmp_path):
    from pinflex.viz.spatial_replay import geometry_model

    motion = ur5_page[1]
    path = pinflex.export_html(motion, tmp_path / "light.html", light=True)
    _, manifest, _ = read_page(path)
    assert manifest["light"] is True and manifest["hidden_geometries"] == ["forearm_link_0"]
    collision = geometry_model(ur5, light=True)
    stl = {g.name for g in collision.geometryObjects if g.meshPath.endswith(".stl")}
    drawn = {Path(p).name: f for p, f in manifest["meshes"].items()}
    assert {n for n, f in drawn.items() if f.endswith(".stl")} == stl - {"forearm_link_0"}
    assert {f for f in drawn.values() if not f.endswith(".stl")} == {"BOX"}   # the ee_link box
    # the light page is under half the visual one (gzipped both), under 1.5 MB
    assert path.stat().st_size < min(1.5e6, ur5_page[0].stat().st_size / 2)
    check_tube(ur5, motion.x[:, : ur5.nq], path, frames=[5])


def test_a_spatial_desired_path_is_drawn_in_3d(ur5, tmp_path):
    def helix(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t)
        return np.column_stack([0.4 + 0.05 * np.cos(t), 0.1 + 0.05 * np.sin(t), 0.3 + 0.1 * t])

    motion = swing(ur5, desired_tip=helix)
    _, _, commands = read_page(pinflex.export_html(motion, tmp_path / "helix.html"))
    objects, clips = objects_of(commands), animation_of(commands)
    line = line_points(objects, "/meshcat/ur5_flexible_forearm/desired_path")
    np.testing.assert_allclose(line, helix(np.linspace(0.0, 0.5, len(line))), atol=1e-6)
    marker = clips["/meshcat/ur5_flexible_forearm/desired_tip"]["position"][1]
    np.testing.assert_allclose(marker, helix(np.arange(16) / 30.0), atol=1e-12)
    given = np.array([[0.4, 0.1, 0.3], [0.5, 0.0, 0.2]])
    _, _, commands = read_page(pinflex.export_html(motion, tmp_path / "given.html",
                                                   desired_path=given))
    np.testing.assert_allclose(
        line_points(objects_of(commands), "/meshcat/ur5_flexible_forearm/desired_path"), given,
        atol=1e-6)
    with pytest.raises(InputError, match=r"desired_path must have shape \(k, 3\)"):
        pinflex.export_html(motion, tmp_path / "bad.html", desired_path=given[:, :2])
    bad = swing(ur5, desired_tip=lambda t: np.zeros((len(t), 2)))
    with pytest.raises(InputError, match=r"desired_tip\(t\) must return shape \(m, 3\)"):
        pinflex.export_html(bad, tmp_path / "bad.html")
    assert not (tmp_path / "bad.html").exists()


def test_a_spatial_page_that_cannot_be_built_leaves_the_old_one(ur5, ur5_page, tmp_path):
    import copy

    target = tmp_path / "kept.html"
    motion = ur5_page[1]
    pinflex.export_html(motion, target, light=True)
    before = target.read_bytes()
    broken = copy.copy(ur5)
    broken.package_dirs = (str(tmp_path / "nowhere"),)
    with pytest.raises(pinflex.PinflexError, match="meshes"):
        pinflex.export_html(SimpleNamespace(arm=broken, t=motion.t, x=motion.x), target)
    assert target.read_bytes() == before
    with pytest.raises(InputError, match="light must be True or False"):
        pinflex.export_html(motion, target, light="yes")


def test_one_material_per_geometry_keeps_every_triangle():
    from conftest import robots_installed
    from lxml import etree

    from pinflex.viz.spatial_replay import one_material_per_geometry

    if not robots_installed():
        pytest.skip("example-robot-data is not installed")
    from pinflex.model.robot_data import package_share

    folder = Path(package_share()) / "example-robot-data/robots/ur_description/meshes/ur5/visual"
    original = (folder / "wrist2.dae").read_bytes()
    split = etree.fromstring(one_material_per_geometry(original).encode("utf-8"))
    source = etree.fromstring(original)

    def triangles(root):
        return sorted((t.get("material"), int(t.get("count"))) for t in root.iter("{*}triangles"))

    assert triangles(split) == triangles(source)
    assert all(len(g.findall("{*}mesh/{*}triangles")) == 1 for g in split.iter("{*}geometry"))
    instances = list(split.iter("{*}instance_geometry"))
    assert len(instances) == len(triangles(source)) == 3
    ids = [e.get("id") for e in split.iter() if isinstance(e.tag, str) and e.get("id")]
    assert len(ids) == len(set(ids))
    for instance in instances:
        [geometry] = [g for g in split.iter("{*}geometry")
                      if g.get("id") == instance.get("url")[1:]]
        [bound] = list(instance.iter("{*}instance_material"))
        assert bound.get("symbol") == geometry.find("{*}mesh/{*}triangles").get("material")
    # one mesh alone, which the viewer keeps whole: unchanged
    base = (folder / "base.dae").read_bytes()
    assert one_material_per_geometry(base) == base.decode("utf-8")
