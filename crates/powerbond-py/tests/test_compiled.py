"""Compiled models: re-runs with new parameter values equal fresh loads."""

import numpy as np
import pytest

import powerbond as pb
from conftest import ROOT, VERIFICATION

MSD = VERIFICATION / "mass_spring_damper.toml"
SHAKER = ROOT / "examples" / "shaker" / "models" / "simplified.toml"


def test_compiled_rerun_equals_a_fresh_load():
    c = pb.load(MSD).compile()
    for b, k in [(8.0, 200.0), (2.0, "300 N/m"), (4.0, 200.0)]:
        r = c.simulate(params={"b": b, "k": k}, t_end=2.0)
        fresh = pb.load(MSD).simulate(params={"b": b, "k": k}, t_end=2.0)
        assert r.names == fresh.names
        assert np.allclose(r.values, fresh.values, rtol=1e-12, atol=1e-15)


def test_compiled_puts_back_the_parameters_a_run_does_not_give():
    m = pb.load(MSD)
    c = m.compile()
    c.simulate(params={"b": 16.0}, t_end=1.0)
    again = c.simulate(t_end=1.0)
    base = m.simulate(t_end=1.0)
    assert np.allclose(again.values, base.values, rtol=1e-12, atol=1e-15)


DERIVED = """
[model]
name = "derived_rc"
[parameters]
R = "1 Ohm"
C = "1 F"
Rd = "2 * R"
[elements]
J  = { type = "0" }
C1 = { type = "C", C = "C", q0 = "1 C", domain = "electrical" }
R1 = { type = "R", R = "Rd" }
[bonds]
b1 = "J -> C1"
b2 = "J -> R1"
[outputs]
v = "C1.e"
[simulation]
t_end = 1.0
dt_out = 0.1
rtol = 1e-10
atol = 1e-12
"""


def test_compiled_derived_parameters_follow_and_come_back():
    m = pb.loads(DERIVED)
    assert m.parameters["Rd"].derived
    c = m.compile()
    # R = 2 Ohm: Rd = 4 Ohm follows from its formula
    r = c.simulate(params={"R": 2.0})
    assert np.allclose(r["v"], np.exp(-r.time / 4.0), rtol=1e-7)
    # overriding the derived parameter itself, then not: the formula is back
    c.simulate(params={"Rd": 10.0})
    back = c.simulate(params={"R": 2.0})
    assert np.allclose(back.values, r.values, rtol=1e-12, atol=0)


def test_compiled_parameter_errors():
    c = pb.load(MSD).compile()
    with pytest.raises(ValueError, match=r"params\['nope'\]: unknown parameter"):
        c.simulate(params={"nope": 1.0})
    with pytest.raises(ValueError, match=r"params\['k'\]: parameter 'k' is .*but '3 bar' is pressure"):
        c.simulate(params={"k": "3 bar"})
    with pytest.raises(ValueError, match="not a finite number"):
        c.simulate(params={"k": float("inf")})
    with pytest.raises(TypeError):
        c.simulate(params={"k": True})
    with pytest.raises(TypeError):
        c.simulate(params={"k": [1.0]})
    # the failed calls changed nothing
    assert np.allclose(c.simulate(t_end=1.0).values, pb.load(MSD).simulate(t_end=1.0).values, rtol=1e-12, atol=1e-15)


def test_compiled_shaker_step_equals_model_simulate():
    m = pb.load(SHAKER)
    c = m.compile()
    params = {"ctl.K_p": 40.0, "P_S": "180 bar"} if "ctl.K_p" in m.parameters else {"P_S": "180 bar"}
    a = c.simulate(params=params, t_end=0.2)
    b = m.simulate(params=params, t_end=0.2)
    assert np.allclose(a.values, b.values, rtol=1e-12, atol=1e-12)
