"""Errors: every case of the bad-input corpus (tests/bad-input/cases.toml, the CLI's
own corpus) raises the package's exception with the CLI's message and place; solver
failures keep their partial result; bad arguments are ValueError/TypeError."""

import math
import sys

import numpy as np
import pytest

import powerbond as pb
from conftest import ROOT, VERIFICATION

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    tomllib = pytest.importorskip("tomli")

CORPUS = ROOT / "tests" / "bad-input"
CASES = [c for c in tomllib.loads((CORPUS / "cases.toml").read_text())["case"] if "generate" not in c]
RC = VERIFICATION / "rc_discharge.toml"


def _id(c):
    return c["file"].replace("/", "-")


@pytest.mark.parametrize("case", CASES, ids=_id)
def test_bad_input_corpus_raises_with_the_cli_message(case):
    path = CORPUS / case["file"]
    code = case.get("code", 2)
    with pytest.raises((pb.ModelError, pb.SimulationError, OSError, ValueError)) as info:
        if case["command"] == "check":
            pb.load(path)
        else:
            pb.run_experiment(path)
    e = info.value
    text = str(e)
    for s in case["expect"]:
        if s.startswith(("scenarios with bad input:", "scenarios failed:")):
            continue  # the CLI's closing line over a batch of scenarios
        assert s in text, f"{s!r} not in {text!r}"
    if code == 3:
        assert isinstance(e, pb.SimulationError)
    else:
        assert not isinstance(e, pb.SimulationError), text
    if "at" in case and isinstance(e, pb.ModelError):
        line, col = (int(v) for v in case["at"].split(":"))
        assert (e.line, e.column) == (line, col), text
        assert e.file.endswith(case["file"].split("/")[-1]) or case["file"] in e.file
        assert e.kind and e.message in text


def test_model_error_attributes_and_cli_text(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(RC.read_text().replace('R1 = { type = "R", R = "R" }', 'R1 = { type = "Q", R = "R" }'))
    with pytest.raises(pb.ModelError) as info:
        pb.load(bad)
    e = info.value
    p = cli("check", bad, code=2)
    assert p.stderr.strip() == f"error: {e}"
    assert e.file == str(bad) and e.kind == "unknown_type"
    assert isinstance(e.line, int) and isinstance(e.column, int)
    assert isinstance(e, ValueError)  # a bad model is a bad value


def test_syntax_error_from_text():
    with pytest.raises(pb.ModelError) as info:
        pb.loads("[model\nname = 'x'\n", name="broken.toml")
    assert info.value.kind == "syntax" and info.value.file == "broken.toml"
    assert info.value.line == 1


def test_missing_file_is_an_os_error():
    with pytest.raises(OSError, match="cannot read"):
        pb.load(ROOT / "no" / "such.toml")


def test_failed_run_keeps_its_partial_result():
    m = pb.load(RC)
    with pytest.raises(pb.SimulationError) as info:
        m.simulate(t_end=5.0, max_steps=5)
    e = info.value
    r = e.result
    assert isinstance(r, pb.SimResult) and not r.ok
    assert 0 < len(r) < 501 and e.time == r.time[-1] < 5.0
    assert "maximum number of steps (5)" in str(e) and "attached as .result" in str(e)
    # what was computed is right: the closed form up to where it stopped
    assert np.max(np.abs(r["v"] - np.exp(-r.time))) < 1e-7
    r2 = m.simulate(t_end=5.0, max_steps=5, check=False)
    assert r2.error is not None and np.array_equal(r2.values, r.values)


@pytest.mark.parametrize(
    "kwargs, exc, text",
    [
        ({"dt_out": 0.0}, ValueError, "output interval 0 s must be positive"),
        ({"t_end": -1.0}, ValueError, "end time"),
        ({"t_end": math.nan}, ValueError, "t_end"),
        ({"solver": "nope"}, ValueError, "solver"),
        ({"rtol": -1.0}, ValueError, "rtol"),
        ({"atol": "sometimes"}, ValueError, "atol"),
        ({"atol": True}, TypeError, "atol"),
        ({"wall_clock_limit": -1.0}, ValueError, "wall_clock_limit"),
        ({"max_steps": 0}, ValueError, "max_steps"),
        ({"params": {"nope": 1.0}}, ValueError, r"params\['nope'\]: unknown parameter 'nope'"),
        ({"params": {"R": "2 bar"}}, ValueError, r"params\['R'\]: parameter 'R' is"),
        ({"params": {"R": None}}, TypeError, r"params\['R'\]"),
        ({"params": {"R": True}}, TypeError, r"params\['R'\]"),
        ({"params": {"R": math.inf}}, ValueError, "not a finite number"),
        ({"params": {1: 2.0}}, TypeError, "params key"),
        ({"t_end": "1 s"}, TypeError, "t_end"),
    ],
)
def test_bad_arguments(kwargs, exc, text):
    with pytest.raises(exc, match=text):
        pb.load(RC).simulate(**kwargs)


def test_bad_model_value_in_params_is_a_model_error_or_value_error():
    # a negative capacitance is non-physical: the model's own check rejects it
    with pytest.raises(ValueError):
        pb.load(RC).simulate(params={"C": "-1 F"})
