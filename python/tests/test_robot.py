"""metrobot.RobotModel / KinematicChain against an independent forward
kinematics written here from the URDF (xml.etree + NumPy), finite
differences for the Jacobian, and analytic poses of a small URDF."""

import os
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import metrobot

DATA = pathlib.Path(os.environ.get("METROBOT_DATA_DIR", pathlib.Path(__file__).parents[2] / "data"))
PANDA = DATA / "robots" / "panda.urdf"


def rpy_matrix(r, p, y):
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def axis_angle(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def urdf_forward(path, tip, q):
    """T_root_tip from the URDF's joints, walked from the tip up to the root."""
    joints = {}
    for j in ET.parse(path).getroot().findall("joint"):
        joints[j.find("child").get("link")] = j
    chain, link = [], tip
    while link in joints:
        chain.append(joints[link])
        link = joints[link].find("parent").get("link")
    chain.reverse()
    T, i = np.eye(4), 0
    for j in chain:
        o = j.find("origin")
        xyz = np.array([float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()])
        rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        A = np.eye(4)
        A[:3, :3], A[:3, 3] = rpy_matrix(*rpy), xyz
        M = np.eye(4)
        if j.get("type") != "fixed":
            ax = j.find("axis")
            axis = [float(v) for v in (ax.get("xyz") if ax is not None else "1 0 0").split()]
            if j.get("type") == "prismatic":
                M[:3, 3] = q[i] * np.asarray(axis) / np.linalg.norm(axis)
            else:
                M[:3, :3] = axis_angle(axis, q[i])
            i += 1
        T = T @ A @ M
    assert i == len(q)
    return T


@pytest.fixture(scope="module")
def panda():
    return metrobot.RobotModel.from_urdf(str(PANDA)).chain("panda_link8")


def random_configurations(chain, n, seed=3):
    rng = np.random.default_rng(seed)
    return chain.lower + (chain.upper - chain.lower) * rng.random((n, chain.dof))


def test_forward_matches_an_independent_urdf_walk(panda):
    assert panda.dof == 7
    assert panda.joint_names == [f"panda_joint{i}" for i in range(1, 8)]
    for q in random_configurations(panda, 20):
        T = panda.forward(q)
        assert T.shape == (4, 4)
        np.testing.assert_allclose(T, urdf_forward(PANDA, "panda_link8", q), atol=1e-12)


def test_a_batch_is_the_single_calls_stacked(panda):
    Q = random_configurations(panda, 50)
    Ts = panda.forward(Q)
    assert Ts.shape == (50, 4, 4)
    for q, T in zip(Q, Ts):
        np.testing.assert_array_equal(T, panda.forward(q))
    Js = panda.jacobian(Q)
    assert Js.shape == (50, 6, 7)
    np.testing.assert_array_equal(Js[7], panda.jacobian(Q[7]))
    # Lists and integer arrays are converted.
    np.testing.assert_array_equal(panda.forward([0] * 7), panda.forward(np.zeros(7)))


def rotation_log(R):
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.zeros(3)
    return angle / (2 * np.sin(angle)) * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def test_jacobian_matches_central_differences(panda):
    point = np.array([0.01, -0.02, 0.1])
    for q in random_configurations(panda, 5, seed=11):
        J = panda.jacobian(q, point)
        assert J.shape == (6, 7)
        h = 1e-6
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = h
            Tp, Tm = panda.forward(q + dq), panda.forward(q - dq)
            v = ((Tp[:3, :3] @ point + Tp[:3, 3]) - (Tm[:3, :3] @ point + Tm[:3, 3])) / (2 * h)
            w = rotation_log(Tp[:3, :3] @ Tm[:3, :3].T) / (2 * h)
            np.testing.assert_allclose(J[:3, i], v, atol=1e-8)
            np.testing.assert_allclose(J[3:, i], w, atol=1e-8)


SLIDER = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/><link name="carriage"/><link name="arm"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="carriage"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="turn" type="revolute">
    <parent link="carriage"/><child link="arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def test_an_analytic_slider_and_turn():
    chain = metrobot.RobotModel.from_urdf_string(SLIDER, "slider.urdf").chain("arm")
    T = chain.forward([0.3, np.pi / 2])
    want = np.array([[0, -1, 0, 0.3], [1, 0, 0, 0], [0, 0, 1, 0.6], [0, 0, 0, 1]])
    np.testing.assert_allclose(T, want, atol=1e-15)
    J = chain.jacobian([0.3, np.pi / 2], [1.0, 0, 0])
    # The point 1 m along the arm's x (now the base's y): the slide moves it along x,
    # the turn at x = 0.3 moves it along -x at 1 m/rad.
    np.testing.assert_allclose(J[:, 0], [1, 0, 0, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(J[:, 1], [-1, 0, 0, 0, 0, 1], atol=1e-15)
    np.testing.assert_array_equal(chain.lower, [-1, -3])
    with pytest.raises(ValueError, match="read-only"):
        chain.lower[0] = 0
    assert chain.within_limits([0.3, 1.0]) and not chain.within_limits([1.5, 0])
    assert chain.link_frames([0.3, 0]).shape == (2, 4, 4)


def test_singularity_measures(panda):
    q = np.zeros(7)  # the Panda stretched upright: joints 1, 3, 5, 7 line up
    s = panda.singularity(q)
    assert s.sigma_min < 1e-9
    q2 = np.array([0, -0.5, 0, -2.0, 0, 1.5, 0.8])
    assert panda.singularity(q2).sigma_min > 1e-2
    assert "sigma_min" in repr(s)


def test_shipped_name_and_path_objects():
    by_name = metrobot.RobotModel.from_urdf("panda")
    by_path = metrobot.RobotModel.from_urdf(PANDA)
    assert by_name.name == by_path.name == "panda"
    assert "panda_link8" in by_name.links and by_name.has_link("panda_link0")
    assert by_name.root_link == "panda_link0"
    assert "RobotModel('panda'" in repr(by_name)


def test_input_errors_name_file_line_and_field(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text('<?xml version="1.0"?>\n<robot name="x">\n  <link name="a">\n</robot>\n')
    with pytest.raises(metrobot.InputError) as e:
        metrobot.RobotModel.from_urdf(bad)
    assert e.value.file == str(bad) and e.value.line >= 1
    assert isinstance(e.value, ValueError)
    with pytest.raises(metrobot.InputError) as e:
        metrobot.RobotModel.from_urdf("panda").chain("no_such_link")
    assert e.value.field == "tip_link" and "no_such_link" in str(e.value)
    with pytest.raises(metrobot.InputError) as e:
        metrobot.RobotModel.from_urdf("pandaa")
    assert e.value.field == "robot" and "panda" in e.value.message
    with pytest.raises(metrobot.InputError):
        metrobot.RobotModel.from_urdf(tmp_path / "missing.urdf")


def test_bad_configurations_are_value_errors(panda):
    with pytest.raises(ValueError, match="6 joint values .* has 7 joints"):
        panda.forward(np.zeros(6))
    with pytest.raises(ValueError, match="not finite"):
        panda.forward([0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="shape"):
        panda.forward(np.zeros((2, 2, 7)))
    with pytest.raises(ValueError, match="one configuration"):
        panda.singularity(np.zeros((3, 7)))
