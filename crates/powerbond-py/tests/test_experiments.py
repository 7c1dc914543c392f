"""Experiments and sweeps: the shaker's step and sine figures and a sweep table equal
what the CLI computes."""

import csv
import io

import numpy as np
import pytest

import powerbond as pb
from conftest import ROOT, read_csv

SHAKER = ROOT / "examples" / "shaker" / "experiments"
MSD_SWEEP = ROOT / "examples" / "sweeps" / "msd-damping.toml"


def _summary(text):
    return list(csv.DictReader(io.StringIO(text)))


@pytest.mark.parametrize("name", ["step", "sine"])
def test_shaker_figures_equal_the_cli(cli, tmp_path, name):
    exp = SHAKER / f"{name}.toml"
    cli("run", exp, "-o", tmp_path, "--no-plots", "--quiet")
    ours = pb.run_experiment(exp)
    assert ours.kind == "time" and ours.error is None
    theirs = _summary((tmp_path / "summary.csv").read_text())
    assert len(theirs) == len(ours.checks) > 0
    for row, c in zip(theirs, ours.checks):
        assert (row["scenario"], row["metric"], row["bound"]) == (c.scenario, c.metric, c.bound)
        v = float(row["value"])
        assert abs(v - c.value) <= 1e-12 * max(1.0, abs(v)), (c.metric, v, c.value)
        assert (row["result"] == "PASS") == c.passed
    assert ours.summary_csv() == (tmp_path / "summary.csv").read_text()
    names, _, cols = read_csv(tmp_path / f"{name}.csv")
    r = ours.result
    assert names == ["time"] + r.names
    assert np.array_equal(cols["time"], r.time)
    for n in r.names:
        assert np.allclose(cols[n], r[n], rtol=1e-12, atol=1e-12 * np.max(np.abs(cols[n]))), n


def test_acceptance_table():
    pd = pytest.importorskip("pandas")
    res = pb.run_experiment(SHAKER / "step.toml")
    df = res.acceptance
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["scenario", "metric", "value", "bound", "passed", "note"]
    assert len(df) == len(res.checks)
    assert res.passed == bool(df["passed"].all())


def test_run_experiment_rejects_a_folder_and_runs_experiments_takes_it():
    with pytest.raises(ValueError, match="is a folder"):
        pb.run_experiment(ROOT / "examples" / "sweeps")
    results = pb.run_experiments(ROOT / "examples" / "sweeps")
    assert [r.name for r in results] == ["msd-damping"]


def test_run_experiment_with_params_overrides_the_model():
    a = pb.run_experiment(MSD_SWEEP, params={"b": "8 N*s/m"})
    r = pb.load(ROOT / "examples" / "verification" / "mass_spring_damper.toml").simulate(
        t_end=20.0, dt_out=0.001, params={"b": "8 N*s/m"}
    )
    assert np.allclose(a.result["x"], r["x"], rtol=1e-12, atol=1e-15)


def test_sweep_equals_the_cli_table(cli, tmp_path):
    rel = MSD_SWEEP.relative_to(ROOT)
    cli("sweep", rel, "--vary", "b=4,8,16", "--jobs", "2", "-o", tmp_path, "--no-plots", "--quiet")
    seen = []
    ours = pb.sweep(str(rel), vary={"b": "4,8,16"}, jobs=2, progress=lambda d, n, f: seen.append((d, n, f)))
    assert ours.table == (tmp_path / "sweep.csv").read_text()
    assert seen[-1] == (3, 3, 0) and [d for d, _, _ in seen] == [1, 2, 3]
    assert (ours.runs, ours.failed, ours.passed) == (3, 0, 3)
    assert ours.params == ["b"]
    assert np.array_equal(ours.column("b"), [4.0, 8.0, 16.0])
    # a list of values is the same grid
    again = pb.sweep(str(rel), vary={"b": [4, 8, 16]}, jobs=1, progress=False)
    assert again.table == ours.table


def test_monte_carlo_sweep_equals_the_cli_table(cli, tmp_path):
    rel = MSD_SWEEP.relative_to(ROOT)
    cli("sweep", rel, "--vary", "b~uniform(4,8)", "--samples", "3", "--seed", "7", "-o", tmp_path, "--no-plots", "--quiet")
    ours = pb.sweep(str(rel), vary={"b": "~uniform(4,8)"}, samples=3, seed=7, progress=False)
    assert ours.table == (tmp_path / "sweep.csv").read_text()
    b = ours.column("b")
    assert len(b) == 3 and ((4 <= b) & (b <= 8)).all()


def test_sweep_overshoot_follows_the_damping_ratio():
    pd = pytest.importorskip("pandas")
    res = pb.sweep(MSD_SWEEP, vary={"b": [4.0, 8.0]}, progress=False)
    df = res.to_pandas()
    col = [c for c in df.columns if c.startswith("overshoot_percent")][0]
    for b, os_ in zip(df["b"], df[col]):
        zeta = b / (2 * np.sqrt(200.0 * 2.0))
        assert os_ == pytest.approx(100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)), rel=1e-3)


def test_sweep_arguments_are_checked():
    with pytest.raises(ValueError):
        pb.sweep(MSD_SWEEP, vary={}, progress=False)
    with pytest.raises(ValueError, match="jobs"):
        pb.sweep(MSD_SWEEP, vary={"b": "4,8"}, jobs=0, progress=False)
    with pytest.raises(ValueError):
        pb.sweep(MSD_SWEEP, vary={"nope": "1,2"}, progress=False)
    with pytest.raises(TypeError):
        pb.sweep(MSD_SWEEP, vary=42, progress=False)
