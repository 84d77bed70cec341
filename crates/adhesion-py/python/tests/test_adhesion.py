"""The Python package against the CLI on the same scenarios (to 1e-12), bad input,
streaming against batch."""

import math
import pathlib

import numpy as np
import pytest

import adhesion
from adhesion import Classifier, Estimator, Vehicle

TOL = 1e-12


def assert_same_columns(py, cli, columns=None):
    """Every CLI column present in ``py`` with the same values (1e-12 relative to the
    column's scale, NaN where the CLI has NaN); text columns identical."""
    names = columns if columns is not None else list(cli)
    assert names, "no columns compared"
    for name in names:
        assert name in py, f"column {name} missing"
        a, b = np.asarray(py[name]), cli[name]
        assert len(a) == len(b), f"{name}: {len(a)} rows, CLI {len(b)}"
        if b.dtype == object:
            assert list(a) == list(b), name
            continue
        a = a.astype(float)
        assert np.array_equal(np.isnan(a), np.isnan(b)), f"{name}: NaN pattern"
        ok = ~np.isnan(b)
        scale = max(1.0, float(np.max(np.abs(b[ok]))) if ok.any() else 1.0)
        err = float(np.max(np.abs(a[ok] - b[ok]))) if ok.any() else 0.0
        assert err <= TOL * scale, f"{name}: max |diff| {err} (scale {scale})"


@pytest.fixture(scope="module")
def sim_seed3():
    return adhesion.simulate(Vehicle.mk3(), seed=3)


def test_simulate_defaults_equal_the_cli(sim_seed3, run_cli):
    cli = run_cli("simulate", "--seed", "3")
    assert list(sim_seed3) == list(cli), "same columns in the same order"
    assert len(cli["time_s"]) == 60 * 200
    assert_same_columns(sim_seed3, cli)


def test_simulate_options_equal_the_cli(run_cli):
    py = adhesion.simulate(
        speed_mps=25.0,
        duration_s=12.0,
        condition="wet",
        patches=["100:200:low", (220.0, 260.0, "very-low")],
        seed=7,
        irregularity_scale=2.0,
    )
    cli = run_cli(
        "simulate", "--speed", "25", "--duration", "12", "--condition", "wet",
        "--patch", "100:200:low", "--patch", "220:260:very-low", "--seed", "7",
        "--irregularity-scale", "2",
    )
    assert_same_columns(py, cli)
    assert set(py["ws1_adhesion_true"]) == {"wet", "low", "very-low"}


def test_simulate_as_frame():
    pd = pytest.importorskip("pandas")
    df = adhesion.simulate(duration_s=1.0, as_frame=True)
    assert isinstance(df, pd.DataFrame)
    assert len(df) == 200 and "ws1_force_lat_true_n" in df.columns


@pytest.fixture(scope="module")
def short_run(tmp_path_factory, cli):
    """A 20 s step test simulated by the CLI (its CSV) and read back as columns."""
    import subprocess

    from conftest import read_csv

    d = tmp_path_factory.mktemp("short")
    path = d / "sim.csv"
    subprocess.run(
        [cli, "simulate", "--duration", "20", "--seed", "2", "--step-at", "8",
         "--step-to", "low", "--quiet", "--output", str(path)],
        check=True,
    )
    return path, read_csv(path)


def test_estimator_run_equals_the_cli(short_run, run_cli):
    path, data = short_run
    py = Estimator().run(data)
    cli = run_cli("estimate", "--input", str(path))
    assert_same_columns(py, cli, [c for c in cli if c not in ("distance_m", "speed_mps")])


def test_smoother_run_equals_the_cli(short_run, run_cli):
    path, data = short_run
    py = Estimator(lag_s=0.3).run(data)
    cli = run_cli("estimate", "--input", str(path), "--lag", "0.3")
    assert_same_columns(py, cli, [c for c in cli if c not in ("distance_m", "speed_mps")])


def test_estimator_streaming_equals_batch(short_run):
    _, data = short_run
    batch = Estimator().run(data)
    est = Estimator()
    names = adhesion.sensor_columns()
    n = 600
    streamed = np.array(
        [est.step([data[c][k] for c in names], data["speed_mps"][k]) for k in range(n)]
    )
    cols = [c for c in batch if c != "time_s"]
    for j, c in enumerate(cols):
        assert np.array_equal(streamed[:, j], batch[c][:n]), c


def test_classifier_run_equals_the_cli(short_run, run_cli):
    path, data = short_run
    clf = Classifier()
    py = clf.run(data)
    cli = run_cli("classify", "--input", str(path))
    assert list(py) == list(cli)
    assert_same_columns(py, cli)
    assert clf.classes == ["dry", "wet", "low", "very-low"]


def test_classifier_streaming_equals_batch(short_run):
    _, data = short_run
    batch = Classifier().run(data)
    clf = Classifier()
    names = adhesion.sensor_columns()
    for k in range(0, 400):
        out = clf.step([data[c][k] for c in names], data["speed_mps"][k])
        for c, v in out.items():
            b = batch[c][k]
            if isinstance(v, str):
                assert v == b, (k, c)
            else:
                assert (math.isnan(v) and math.isnan(b)) or v == b, (k, c, v, b)


def test_run_chain_equals_the_cli(tmp_path, run_cli):
    args = ["--duration", "30", "--patch", "300:450:low", "--seed", "4"]
    res = adhesion.run_chain(duration_s=30.0, patches=["300:450:low"], seed=4)
    scores, cls_scores = tmp_path / "r2.csv", tmp_path / "cls.csv"
    run_cli("run", *args, "--quiet", "--scores", str(scores),
            "--classification-scores", str(cls_scores), output=False)
    from conftest import read_csv

    r2 = read_csv(scores)
    for k, ch in enumerate(r2["channel"]):
        got = res["scores"]["estimator"][ch]
        for m in ("r2", "rms_true", "rms_error"):
            assert abs(got[m] - r2[m][k]) <= TOL * max(1.0, abs(r2[m][k])), (ch, m)
    summary = read_csv(cls_scores)
    fused = res["scores"]["classification"]
    assert len(summary["metric"]) == len(fused)
    for name, v in zip(summary["metric"], summary["value"]):
        got = fused[name]
        assert (math.isnan(v) and math.isnan(got)) or abs(got - v) <= TOL * max(1.0, abs(v)), name
    sim = run_cli("simulate", *args)
    assert_same_columns(res["estimates"], {"time_s": sim["time_s"]})


def test_run_chain_per_sample_equals_estimate_and_classify(tmp_path, cli, run_cli):
    import subprocess

    path = tmp_path / "sim.csv"
    subprocess.run(
        [cli, "simulate", "--duration", "15", "--patch", "150:300:wet", "--quiet",
         "--output", str(path)],
        check=True,
    )
    res = adhesion.run_chain(duration_s=15.0, patches=["150:300:wet"])
    est = run_cli("estimate", "--input", str(path))
    assert_same_columns(res["estimates"], est,
                        [c for c in est if c not in ("distance_m", "speed_mps")])
    cls = run_cli("classify", "--input", str(path))
    assert_same_columns(res["classification"], cls)


def test_creep_curve_equals_the_cli(run_cli):
    py = adhesion.creep_curve()
    cli = run_cli("creep-curve", quiet=False)
    assert list(py) == list(cli)
    assert_same_columns(py, cli)
    py = adhesion.creep_curve(["wet"], speed_mps=20.0, points=11, creepage_max=0.01)
    cli = run_cli("creep-curve", "--condition", "wet", "--speed", "20", "--points", "11",
                  "--creepage-max", "0.01", quiet=False)
    assert_same_columns(py, cli)


def test_signal_methods():
    dt = 0.005
    t = np.arange(0, 60, dt)
    x = np.sin(2 * np.pi * 3.0 * t)
    f, p = adhesion.psd(x, dt)
    assert abs(f[np.argmax(p)] - 3.0) <= f[1] - f[0]
    # Not contiguous: converted once, same answer.
    f2, p2 = adhesion.psd(np.repeat(x, 2)[::2], dt)
    assert np.array_equal(p, p2)
    freqs, w = adhesion.cwt(x, dt)
    assert w.shape == (len(freqs), len(x))
    peak = freqs[np.argmax(np.mean(w[:, 2000:-2000] ** 2, axis=1))]
    assert 2.0 < peak < 4.5
    sg = adhesion.sprague_geers(x, 1.2 * x)
    assert abs(sg["magnitude"] - 0.2) < 1e-12 and abs(sg["phase"]) < 1e-6
    # R² closed form: computed = measured + e with e orthogonal to the centred measured
    # signal gives 1 - |e|²/|m - mean|²; a constant measured signal has no R².
    m = np.array([1.0, 2.0, 3.0, 4.0])
    e = np.array([0.5, -0.5, -0.5, 0.5])
    assert abs(adhesion.r_squared(m, m + e) - (1.0 - 1.0 / 5.0)) < 1e-15
    assert adhesion.r_squared(x, x) == 1.0
    with pytest.raises(ValueError, match="variance"):
        adhesion.r_squared(np.ones(10), np.arange(10.0))
    # A first-order decay y[k+1] = a y[k] + noise: eigenvalue ln(a)/dt.
    rng = np.random.default_rng(1)
    a = math.exp(-2.0 * dt)
    y = np.zeros(4000)
    for k in range(1, len(y)):
        y[k] = a * y[k - 1] + rng.normal()
    re, avg = adhesion.ar_eigenvalues(y, dt)
    assert abs(np.median(re[2000:]) + 2.0) < 1.0


def test_bad_input_raises_value_error_naming_the_field():
    with pytest.raises(ValueError, match=r"speed.*100"):
        adhesion.simulate(speed_mps=500.0)
    with pytest.raises(ValueError, match=r"duration_s"):
        adhesion.simulate(duration_s=-1.0)
    with pytest.raises(ValueError, match="patch"):
        adhesion.simulate(patches=["1:2"])
    with pytest.raises(ValueError, match="unknown|condition"):
        adhesion.simulate(condition="icy", duration_s=1.0)
    with pytest.raises(ValueError, match="sensor_preset"):
        adhesion.simulate(sensor_preset="perfect")
    with pytest.raises(ValueError, match="lag_s"):
        Estimator(lag_s=20.0)
    with pytest.raises(ValueError, match="14 expected"):
        Estimator().step([0.0] * 13, 30.0)
    with pytest.raises(ValueError, match="step_at_s"):
        adhesion.simulate(step_at_s=5.0)


def test_bad_files_raise_with_the_source_chain(tmp_path):
    with pytest.raises(OSError, match="vehicle file"):
        Vehicle.from_toml(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[body]\nmass_kg = 'heavy'\n")
    with pytest.raises(ValueError) as e:
        Vehicle.from_toml(bad)
    assert str(bad) in str(e.value)
    assert e.value.__cause__ is not None, "the library's source error is chained"
    with pytest.raises(OSError):
        Classifier(tmp_path / "missing-calibration.toml")


def test_bad_sensor_data_raises(short_run):
    _, data = short_run
    d = dict(data)
    del d["ws2_yaw_rate_radps"]
    with pytest.raises(ValueError, match="ws2_yaw_rate_radps"):
        Estimator().run(d)
    d = {k: v[:100].copy() for k, v in data.items() if v.dtype != object}
    d["time_s"][50] += 0.001
    with pytest.raises(ValueError, match="row 50.*non-uniform"):
        Estimator().run(d)
    d = {k: v[:100].copy() for k, v in data.items() if v.dtype != object}
    d["ws1_acc_lat_mps2"][7] = 5000.0
    with pytest.raises(ValueError, match=r"row 7, column 'ws1_acc_lat_mps2'.*1000"):
        Estimator().run(d)
    d = {k: v[:100].copy() for k, v in data.items() if v.dtype != object}
    d["speed_mps"][:] = 0.0
    with pytest.raises(ValueError, match="speed_mps"):
        Classifier().run(d)
    with pytest.raises(ValueError, match="speed_mps"):
        Classifier().step([0.0] * 14, 150.0)


def test_vehicle():
    v = Vehicle.mk3()
    assert v.path is None and len(v.wheelset_offsets_m) == 4
    assert repr(v) == "Vehicle.mk3()"


def heavier_mk3(tmp_path):
    """The bundled Mk3 with a 20 % heavier body: another vehicle (another fingerprint)."""
    root = pathlib.Path(__file__).resolve().parents[4]
    text = (root / "fixtures" / "vehicles" / "mk3.toml").read_text()
    assert "body_kg = 26000.0" in text
    path = tmp_path / "heavy.toml"
    path.write_text(text.replace("body_kg = 26000.0", "body_kg = 31200.0"))
    return Vehicle.from_toml(path)


def test_vehicle_mismatch_refused_unless_allowed(tmp_path, short_run):
    # The bundled Mk3 calibration and speed schedule with another vehicle: refused with
    # both vehicles named; allow_vehicle_mismatch=True runs with one UserWarning per
    # artefact let through (the CLI's --allow-vehicle-mismatch).
    _, data = short_run
    heavy = heavier_mk3(tmp_path)
    with pytest.raises(ValueError, match="not for the vehicle in use") as e:
        Estimator(heavy).run(data)
    assert "BR Mk3" in str(e.value) and "02c93b09eb3a3f11" in str(e.value)
    with pytest.warns(UserWarning, match="allow_vehicle_mismatch=True: .*using it anyway"):
        out = Estimator(heavy, allow_vehicle_mismatch=True).run(data)
    assert len(out["time_s"]) == len(data["time_s"])
    with pytest.raises(ValueError, match="not for the vehicle in use"):
        Classifier(vehicle=heavy).step([0.0] * 14, 30.0)
    with pytest.warns(UserWarning) as record:
        Classifier(vehicle=heavy, allow_vehicle_mismatch=True).step([0.0] * 14, 30.0)
    texts = [str(w.message) for w in record]
    assert any("calibration" in t for t in texts), texts
    assert any("schedule" in t for t in texts), texts
    with pytest.raises(ValueError, match="not for the vehicle in use"):
        adhesion.run_chain(heavy, duration_s=12.0)
    with pytest.warns(UserWarning):
        adhesion.run_chain(heavy, duration_s=12.0, allow_vehicle_mismatch=True)


def test_quickstart_runs_are_the_fig1_recipe(run_cli):
    # examples/python/quickstart.py: `just fig1`'s runs (here the very-low one).
    py = adhesion.simulate(Vehicle.mk3(), condition="very-low", speed_mps=30.0,
                           duration_s=20.0, seed=1)
    cli = run_cli("simulate", "--condition", "very-low", "--speed", "30", "--duration",
                  "20", "--seed", "1")
    assert_same_columns(py, cli)


def test_dataframe_input_equals_dict_input(short_run):
    pd = pytest.importorskip("pandas")
    _, data = short_run
    df = pd.DataFrame({k: v for k, v in data.items()})
    a = Estimator().run(df)
    b = Estimator().run(data)
    for c in b:
        assert np.array_equal(a[c], b[c]), c
