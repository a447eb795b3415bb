"""The viewer's geometry, tracks, HTML export and live server (no browser; see test_browser.py for that)."""

from __future__ import annotations

import re
import types
import urllib.request

import numpy as np
import pytest

pytest.importorskip("viser")

import mvreach as mr  # noqa: E402
from mvreach.arms import HumanArm, PlanarArm, load_arm  # noqa: E402
from mvreach.human.baselines import minimum_jerk_joint  # noqa: E402
from mvreach.viewer import arm_parts, view  # noqa: E402
from mvreach.viewer.capsules import capsule_mesh  # noqa: E402
from mvreach.viewer.tracks import make_tracks  # noqa: E402

RNG = np.random.default_rng(13)
PANDA_START = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])
PANDA_GOAL = np.array([0.6, 0.2, 0.0, -1.2, 0.0, 1.8, 0.8])


def _tip(parts, q):
    """The far end of the last part, posed, for capsule drawings: (N, 3)."""
    poses, _ = parts.pose(q)
    length = parts.parts[-1].vertices[:, 2].max() - parts.parts[-1].vertices[:, 0].max()  # top minus radius
    return np.einsum("nij,j->ni", poses[:, -1], [0.0, 0.0, length, 1.0])[:, :3]


def test_capsule_mesh_volume_is_that_of_the_capsule_within_the_polygon_error():
    """A 20-gon holds n sin(2 pi / n) / (2 pi) = 0.9836 of the circle's area: the mesh volume lies between."""
    length, radius = 0.3, 0.05
    vertices, faces = capsule_mesh(length, radius)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0  # > 0: outward normals
    exact = np.pi * radius**2 * length + 4.0 / 3.0 * np.pi * radius**3
    assert 20 * np.sin(2 * np.pi / 20) / (2 * np.pi) * 0.99 < volume / exact < 1.0


@pytest.mark.parametrize("arm", [HumanArm(), PlanarArm([0.35, 0.3, 0.2])], ids=["human", "planar"])
def test_capsules_end_at_the_hand_point(arm):
    q = RNG.uniform(-1.0, 1.0, (5, arm.n_joints))
    parts = arm_parts(arm)
    hand = arm.fk(q)
    hand = np.concatenate([hand, np.zeros((5, 1))], axis=1) if hand.shape[1] == 2 else hand
    assert parts.source == "capsules"
    np.testing.assert_allclose(parts.pose(q)[1], hand, atol=1e-12)
    np.testing.assert_allclose(_tip(parts, q), hand, atol=1e-12)


def test_panda_is_drawn_with_its_meshes_and_its_hand_is_the_arms():
    arm = load_arm("panda")
    parts = arm_parts(arm)
    q = PANDA_START + RNG.uniform(-0.3, 0.3, (4, 7))
    assert parts.source == "meshes" and len(parts.parts) >= 8  # links 0-7 and the hand
    np.testing.assert_allclose(parts.pose(q)[1], arm.fk(q), atol=1e-12)  # world = base frame for the Panda
    assert arm_parts(arm, "collision").parts[1].faces.shape[0] < parts.parts[1].faces.shape[0]


def test_package_paths_resolve_and_a_urdf_without_meshes_falls_back_to_capsules(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    package = tmp_path / "share" / "toy_description"
    (package / "meshes").mkdir(parents=True)
    trimesh.creation.box(extents=(0.05, 0.05, 0.3)).export(package / "meshes" / "link.stl")
    joint = (
        '<joint name="j{k}" type="revolute"><parent link="l{k}"/><child link="l{n}"/>'
        '<origin xyz="0 0 {z}"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
    )
    mesh = '<visual><geometry><mesh filename="package://toy_description/meshes/link.stl"/></geometry></visual>'
    links = "".join(f'<link name="l{k}">{mesh if k < 2 else ""}</link>' for k in range(3))
    joints = "".join(joint.format(k=k, n=k + 1, z=0.3 if k else 0.1) for k in range(2))
    urdf = package / "toy.urdf"
    urdf.write_text(f'<robot name="toy">{links}{joints}</robot>')
    arm = mr.UrdfArm(urdf, tip="l2")
    parts = arm_parts(arm)
    assert parts.source == "meshes" and [part.name for part in parts.parts] == ["l0", "l1"]
    np.testing.assert_allclose(np.ptp(parts.parts[1].vertices, axis=0), [0.05, 0.05, 0.3], atol=1e-12)
    bare = mr.UrdfArm(urdf.read_text().replace(mesh, ""), tip="l2")
    q = RNG.uniform(-1.0, 1.0, (3, 2))
    capsules = arm_parts(bare)
    assert capsules.source == "capsules"
    np.testing.assert_allclose(_tip(capsules, q), bare.fk(q), atol=1e-12)


def test_hand_speed_is_the_norm_of_j_qd():
    """Central differences at 1 kHz: error ~ dt^2 / 6 |x'''| (about 1e-5 m/s here); one-sided at the ends."""
    arm = HumanArm()
    motion = mr.reach(np.array([0, -1, 0, 1.5, 0, 0, 0.0]), np.array([0.3, 0, 0, 0.5, 0, 0, 0.0]), 0.8, arm=arm)
    (track,) = make_tracks(motion, arm, arm_parts(arm))
    exact = np.linalg.norm(np.einsum("nij,nj->ni", arm.jacobian(motion.q), motion.qd), axis=-1)
    assert np.max(np.abs(track.speed - exact)[1:-1]) < 1e-4 * exact.max()


def test_bad_motions_are_refused_naming_the_motion():
    arm, parts = PlanarArm([0.3, 0.3]), arm_parts(PlanarArm([0.3, 0.3]))
    motion = mr.reach(np.array([0.0, 1.5]), np.array([0.4, 1.0]), 0.8, arm=arm)
    with pytest.raises(ValueError, match=r"motion 'mvreach': q must have shape \(N, 3\)"):
        make_tracks(motion, PlanarArm([0.3, 0.3, 0.3]), parts)
    with pytest.raises(ValueError, match="labels must hold one label per motion"):
        make_tracks([motion, motion], arm, parts, labels=["one"])
    with pytest.raises(TypeError, match="must have t"):
        make_tracks({"x": object()}, arm, parts)
    with pytest.raises(ValueError, match="fps must be"):
        view(motion, arm, html="out.html", fps=0.0)


def _samples(t, q):
    """A duck-typed motion: sample times t (N,) [s] and joint angles q (N, n) [rad]."""
    return types.SimpleNamespace(t=t, q=q)


PLANAR = PlanarArm([0.3, 0.3])
PLANAR_MOTION = mr.reach(np.array([0.0, 1.5]), np.array([0.4, 1.0]), 0.8, arm=PLANAR)


@pytest.mark.parametrize(
    ("motions", "arm", "options", "error", "message"),
    [
        ({}, PLANAR, {}, ValueError, r"motions must hold at least one motion \(a Motion.*; got an empty mapping"),
        ([], PLANAR, {}, ValueError, r"motions must hold at least one motion \(a Motion.*; got an empty list"),
        ("mvreach", PLANAR, {}, TypeError, r"motions must be a Motion or anything with t and q.*got a string"),
        (_samples(np.zeros(0), np.zeros((0, 2))), PLANAR, {}, ValueError, r"motion 'mvreach': t must not be empty"),
        (_samples([0.0], [[0.0, 1.5]]), PLANAR, {}, ValueError, r"'mvreach': t must hold at least 2 sample times"),
        (_samples([0.0, 0.1], "ab"), PLANAR, {}, TypeError, r"motion 'mvreach': q must be an array of numbers"),
        (_samples([0.0, 1e300], [[0, 1.5], [0.1, 1.4]]), PLANAR, {}, ValueError, r"lasts 1e\+300 s.*MAX_FRAMES"),
        (_samples([0.0, 1e-300], [[0, 1.5], [0.1, 1.4]]), PLANAR, {}, ValueError, r"the hand speed overflows"),
        (PLANAR_MOTION, None, {}, TypeError, r"arm must be an Arm .*got None without n_joints, fk"),
        (PLANAR_MOTION, "panda", {}, TypeError, r"arm must be an Arm .*got a string 'panda'"),
        (PLANAR_MOTION, PLANAR, {"labels": "mine"}, TypeError, r"labels must be a sequence of str.*got str 'mine'"),
        (PLANAR_MOTION, PLANAR, {"labels": 5}, TypeError, r"labels must be a sequence of str.*got int 5"),
        (PLANAR_MOTION, PLANAR, {"fps": True}, TypeError, r"fps must be a real number, got a bool"),
        (PLANAR_MOTION, PLANAR, {"fps": "30"}, TypeError, r"fps must be a real number, got a string '30'"),
        (PLANAR_MOTION, PLANAR, {"hold": float("nan")}, ValueError, r"hold must be finite, got nan"),
    ],
)
def test_empty_and_odd_inputs_are_refused_naming_the_argument(tmp_path, motions, arm, options, error, message):
    """Fuzz finding 18: ``view({}, arm, html=...)`` said "max() arg is an empty sequence"."""
    with pytest.raises(error, match=message):
        view(motions, arm, html=tmp_path / "view.html", **options)
    assert not (tmp_path / "view.html").exists()


def test_a_folder_as_html_is_refused_before_the_work(tmp_path, monkeypatch):
    monkeypatch.setattr("mvreach.viewer.api.make_tracks", lambda *args: pytest.fail("view started the work"))
    with pytest.raises(ValueError, match=r"html must name a file to write, got the folder .*view\.html"):
        view(PLANAR_MOTION, PLANAR, html=tmp_path)


def test_html_is_one_file_that_names_no_network_address(tmp_path):
    arm = load_arm("panda")
    motion = mr.reach(PANDA_START, PANDA_GOAL, 0.8, arm=arm)
    path = view([motion, minimum_jerk_joint(PANDA_START, PANDA_GOAL, motion.t)], arm, html=tmp_path / "p.html")
    text = path.read_text()
    assert "__VISER_EMBED_DATA__" in text
    assert "window.mvreachView = state" in text  # the rendered-state signal, inline (test_browser.py polls it)
    addresses = set(re.findall(r"(?:https?:)?//[a-z0-9.-]+\.[a-z]{2,}[^\s\"')]*", text))
    assert {address for address in addresses if "w3.org" not in address} == set()  # only XML namespaces


def test_live_server_serves_the_viewer_on_localhost():
    arm = PlanarArm([0.35, 0.35])
    motion = mr.reach(np.array([0.0, 1.5]), np.array([0.4, 1.0]), 0.8, arm=arm)
    server = view(motion, arm, port=0)
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{server.get_port()}/", timeout=120) as response:
            assert response.status == 200 and b"<html" in response.read().lower()
    finally:
        server.stop()


def test_cli_writes_the_html(tmp_path):
    from click.testing import CliRunner

    from mvreach.cli import main

    out = tmp_path / "out.html"
    result = CliRunner().invoke(
        main,
        [
            "view",
            "--arm",
            "panda",
            "--start",
            "0,-0.5,0,-2,0,1.6,0.8",
            "--goal-hand",
            "0.5,0.2,0.4",
            "--html",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 100_000 and "__VISER_EMBED_DATA__" in out.read_text()
    result = CliRunner().invoke(main, ["view", "--arm", "panda", "--start", "0,-0.5,0,-2,0,1.6,0.8", "--goal", "0"])
    assert result.exit_code == 2 and "--html FILE" in result.output
