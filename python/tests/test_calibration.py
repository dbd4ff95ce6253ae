"""metrobot.calibration against the simulated truth: the zero-noise
recovery of the true robot (the C++ tests' truth), an honest predicted
error with tracker noise, and the measurement file's refusals."""

import os
import pathlib

import numpy as np
import pytest
import yaml

import metrobot
from metrobot import calibration as cal

DATA = pathlib.Path(os.environ.get("METROBOT_DATA_DIR", pathlib.Path(__file__).parents[2] / "data"))


@pytest.fixture(scope="module")
def setup():
    chain = metrobot.RobotModel.from_urdf("panda").chain("panda_link8")
    markers = np.array(yaml.safe_load((DATA / "tools" / "markers7.yaml").read_text())["markers"])
    model = cal.CalibrationModel.build(chain, markers)
    rng = np.random.default_rng(4)
    span = chain.upper - chain.lower
    q = chain.lower + 0.1 * span + 0.8 * span * rng.random((160, chain.dof))
    return chain, markers, model, q[:100], q[100:]


def test_the_minimal_model_of_the_panda(setup):
    _, _, model, _, _ = setup
    assert model.n_free == 4 * 7 + 3 * 7  # 4N + 3M
    assert model.rules_verified
    names = [p.name for p in model.parameters if p.free]
    assert "panda_joint2.offset" in names and "marker7.z" in names


def test_noise_free_data_recover_the_true_robot(setup):
    chain, markers, model, q, q_val = setup
    sim = cal.SimulationOptions(tracker_noise_m=0)
    truth = cal.make_true_robot(chain, markers, sim, seed=5)
    measured, exact = cal.simulate_measurements(truth, q, sim, seed=6)
    np.testing.assert_array_equal(measured, exact)
    r = cal.identify(model, q, measured)
    assert r.converged and r.final_rms_mm < 1e-6 and r.initial_rms_mm > 1.0
    _, val_truth = cal.simulate_measurements(truth, q_val, sim, seed=7)
    after = cal.verify(model, r.T_tracker_base_fit, r.values, q_val, val_truth)
    # The nominal model at its rigid best fit to the data, for comparison.
    before = cal.verify(model, r.T_tracker_base_fit, model.nominal_values, q_val, val_truth)
    assert after["rms_mm"] < 1e-6, after
    assert before["rms_mm"] > 1.0, before
    assert after["count"] == 60 * 7 and after["errors_mm"].shape == (420,)


def test_noisy_data_predict_their_own_error(setup):
    chain, markers, model, q, q_val = setup
    sim = cal.SimulationOptions()  # 0.2 mm per axis
    truth = cal.make_true_robot(chain, markers, sim, seed=5)
    measured, _ = cal.simulate_measurements(truth, q, sim, seed=8)
    r = cal.identify(model, q, measured)
    assert abs(r.sigma_m / 0.2e-3 - 1) < 0.1  # the residual is the noise
    assert len(r.estimated) == model.n_free and not r.unidentifiable
    assert r.covariance.shape == (model.n_free, model.n_free)
    _, val_truth = cal.simulate_measurements(truth, q_val, sim, seed=9)
    real = cal.verify(model, r.T_tracker_base_fit, r.values, q_val, val_truth)["rms_mm"]
    predicted = cal.predicted_rms_error_mm(model, r, q_val)
    assert 0.5 < real / predicted < 2.0, (real, predicted)
    assert real < 0.15
    # The residual explains itself by the stated noise; a noise stated five times too large is caught.
    a = cal.assess_adequacy(r, 0.2e-3)
    assert a.adequate and not a.noise_overstated and abs(a.ratio - 1) < 0.1
    assert cal.assess_adequacy(r, 1.0e-3).noise_overstated
    assert not cal.assess_adequacy(r, 0.05e-3).adequate  # understated: the residual is 4x the noise


def test_measurement_files_and_their_errors(setup, tmp_path):
    chain, markers, model, q, _ = setup
    sim = cal.SimulationOptions()
    truth = cal.make_true_robot(chain, markers, sim, seed=5)
    measured, _ = cal.simulate_measurements(truth, q[:10], sim, seed=8)
    header = [f"q{i + 1}" for i in range(7)] + [f"m{k + 1}_{a}" for k in range(7) for a in "xyz"]
    rows = np.hstack([q[:10], measured.reshape(10, 21)])
    good = tmp_path / "m.csv"
    good.write_text(",".join(header) + "\n" + "\n".join(",".join(repr(v) for v in r) for r in rows) + "\n")
    q_read, m_read = cal.read_measurements(good, chain, 7)  # a pathlib.Path
    np.testing.assert_array_equal(q_read, q[:10])
    np.testing.assert_array_equal(m_read, measured)
    bad = tmp_path / "bad.csv"
    lines = good.read_text().splitlines()
    lines[3] = lines[3].replace(lines[3].split(",")[2], "nan", 1)
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(metrobot.InputError) as e:
        cal.read_measurements(str(bad), chain, 7)
    assert e.value.file == str(bad) and e.value.line == 4 and e.value.field == "q3"
    with pytest.raises(ValueError, match=r"\(10, 7, 3\)"):
        cal.identify(model, q[:10], measured[:, :5])
    # Vectors of the wrong size are ValueErrors, not reads past their end.
    r = cal.identify(model, q, cal.simulate_measurements(truth, q, sim, seed=3)[0])
    with pytest.raises(ValueError, match="candidate parameters"):
        model.predict(r.T_tracker_base_fit, r.values[:10], q[0])
    with pytest.raises(ValueError, match="7 joints"):
        model.predict(r.T_tracker_base_fit, r.values, q[0, :6])
    other = cal.CalibrationModel.build(chain, markers[:4])
    with pytest.raises(ValueError, match="another model"):
        cal.predicted_rms_error_mm(other, r, q[:3])
    with pytest.raises(TypeError):
        cal.make_true_robot(chain, markers)  # the seed is not optional
