"""metrobot.handeye against the simulated truth: exact recovery without
noise for every method and both modes, stated standard deviations that
match the observed errors over seeds, and the refusals."""

import numpy as np
import pytest

import metrobot
from metrobot import handeye as he

NO_NOISE = dict(camera_rotation_rad=0, camera_translation_m=0, robot_rotation_rad=0, robot_translation_m=0)


@pytest.mark.parametrize("mode", [he.Mode.EyeInHand, he.Mode.EyeToHand])
@pytest.mark.parametrize("method", [he.Method.Park, he.Method.Daniilidis, he.Method.Shah, he.Method.Refined])
def test_noise_free_data_give_back_x_and_z(mode, method):
    sim = he.SimulationOptions(mode=mode, noise=he.NoiseModel(**NO_NOISE))
    if mode == he.Mode.EyeToHand:  # a camera in the cell, the target on the flange
        sim.X = np.array([[0, 0, 1, 0.9], [-1, 0, 0, 0.1], [0, -1, 0, 0.6], [0, 0, 0, 1.0]])
        sim.Z = np.array([[1, 0, 0, 0.01], [0, 1, 0, -0.02], [0, 0, 1, 0.05], [0, 0, 0, 1.0]])
    d = he.simulate_half_sphere(sim, seed=2)
    r = he.solve(d["robot_poses"], d["camera_poses"], he.SolveOptions(mode=mode, method=method))
    for got, want in ((r.X, d["X"]), (r.Z, d["Z"])):
        rot, trans = he.pose_error(got, want)
        assert rot < 1e-9 and trans < 1e-9, (method, mode, rot, trans)
    assert r.has_covariance == (method == he.Method.Refined)


def test_stated_deviations_match_the_observed_errors():
    """30 seeds of the default noise (2 mrad / 1 mm camera, 0.5 mrad / 0.1 mm robot)."""
    err2, std2 = [], []
    for seed in range(30):
        d = he.simulate_half_sphere(he.SimulationOptions(), seed=100 + seed)
        r = he.solve(d["robot_poses"], d["camera_poses"])
        assert 0.7 < r.sigma0 < 1.3  # the noise model fits the simulated noise
        # Translation error of X in the flange frame, and the rotation's, against the stated stds.
        dt = r.X[:3, 3] - d["X"][:3, 3]
        rot, _ = he.pose_error(r.X, d["X"])
        err2.append([dt @ dt, rot**2])
        std2.append([np.sum(r.std_X[3:] ** 2), np.sum(r.std_X[:3] ** 2)])
    ratio = np.mean(err2, axis=0) / np.mean(std2, axis=0)
    # 90 squared normal errors each: the ratio is within 0.6-1.5 with > 99 % probability.
    assert np.all(ratio > 0.6) and np.all(ratio < 1.5), ratio


def test_refusals():
    d = he.simulate_half_sphere(he.SimulationOptions(), seed=1)
    with pytest.raises(metrobot.InputError) as e:
        he.solve(d["robot_poses"][:2], d["camera_poses"][:2])
    assert "at least 3" in e.value.message
    with pytest.raises(ValueError, match="robot poses but"):
        he.solve(d["robot_poses"], d["camera_poses"][:5])
    bad = d["robot_poses"].copy()
    bad[3, :3, :3] *= 1.1
    with pytest.raises(ValueError, match=r"robot_poses\[3\].*not a rotation"):
        he.solve(bad, d["camera_poses"])
    with pytest.raises(TypeError, match="no field 'sigma'"):
        he.SolveOptions(sigma=1)
    # Copies that an in-place edit would not reach fail loudly instead.
    sim = he.SimulationOptions()
    with pytest.raises(ValueError, match="read-only"):
        sim.X[0, 3] = 0.1
    with pytest.raises(AttributeError):
        sim.latitudes_rad.append(0.2)
    sim.latitudes_rad = [0.9, 0.5]
    assert sim.latitudes_rad == (0.9, 0.5)
    # Rows that do not correspond (the camera poses shuffled) are refused, not fitted.
    with pytest.raises(metrobot.InputError):
        he.solve(d["robot_poses"], d["camera_poses"][np.random.default_rng(0).permutation(24)])
