"""Models: loading, their parameters, states and outputs, causality, equations and
diagram (compared with the CLI), simulation against closed forms and the CLI's CSV."""

import math

import numpy as np
import pytest

import powerbond as pb
from conftest import ROOT, VERIFICATION, read_csv

RC = VERIFICATION / "rc_discharge.toml"
MSD = VERIFICATION / "mass_spring_damper.toml"


def test_load_gives_parameters_in_si_with_their_units():
    m = pb.load(RC)
    assert m.name == "rc_discharge"
    assert list(m.parameters) == ["R", "C", "q0"]
    p = m.parameters["R"]
    assert (p.value, p.unit, p.si_unit, p.derived) == (1.0, "Ohm", "Ohm", False)
    assert m.states == ["C1.q"]
    assert m.outputs == ["q", "v", "i"]
    assert m.x0 == [1.0]
    msd = pb.load(MSD)
    # "4 N*s/m" and "200 N/m" in SI
    assert msd.parameters["b"].value == 4.0
    assert msd.parameters["k"].value == 200.0


def test_rc_discharge_follows_the_closed_form():
    m = pb.load(RC)
    r = m.simulate(t_end=5.0, params={"R": "2 Ohm", "C": "500 mF"})
    tau = 2.0 * 0.5
    exact = 1.0 / 0.5 * np.exp(-r.time / tau)  # v = q0 / C exp(-t / RC)
    assert r.ok and r.error is None
    assert np.max(np.abs(r["v"] - exact)) < 1e-7
    assert np.allclose(r["i"], r["v"] / 2.0, rtol=1e-12, atol=0)
    assert r.time[0] == 0.0 and r.time[-1] == pytest.approx(5.0)


def test_mass_spring_damper_step_follows_the_closed_form():
    m = pb.load(MSD)
    r = m.simulate()
    k, mass, b, F, t0 = 200.0, 2.0, 4.0, 10.0, 0.5
    wn = math.sqrt(k / mass)
    zeta = b / (2 * math.sqrt(k * mass))
    wd = wn * math.sqrt(1 - zeta**2)
    tau = np.clip(r.time - t0, 0, None)
    exact = F / k * (1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau)))
    assert np.max(np.abs(r["x"] - exact)) < 1e-7
    # the velocity is the derivative of x: m.f = dx/dt
    dx = F / k * np.exp(-zeta * wn * tau) * wn / math.sqrt(1 - zeta**2) * np.sin(wd * tau)
    assert np.max(np.abs(r["v"] - dx)) < 1e-6


def test_parameters_as_numbers_and_as_unit_strings_agree():
    m = pb.load(RC)
    a = m.simulate(t_end=1.0, params={"R": 2.0, "C": 0.5})
    b = m.simulate(t_end=1.0, params={"R": "2 Ohm", "C": "500 mF"})
    c = m.simulate(t_end=1.0, params={"R": "2000 mOhm", "C": "0.5 F"})
    d = m.simulate(t_end=1.0, params={"R": 2, "C": np.float64(0.5)})
    for other in (b, c, d):
        assert np.array_equal(a.values, other.values)
    # and R C = 1 s: v(1) = v(0) / e
    assert a.last("v") / a["v"][0] == pytest.approx(math.exp(-1), rel=1e-7)


def test_outputs_are_views_of_one_block_not_copies():
    r = pb.load(MSD).simulate()
    x = r["x"]
    assert np.shares_memory(x, r.values)
    assert x.flags["C_CONTIGUOUS"]
    assert r.values.shape == (len(r.names), len(r.time))
    assert np.array_equal(r.values[r.names.index("x")], x)
    assert r["time"] is not None and np.shares_memory(r["time"], r.time)
    assert r.states.shape == (len(r.state_names), len(r.time))


def test_simulate_equals_the_cli_csv_and_its_units(cli, tmp_path):
    out = tmp_path / "msd.csv"
    cli("simulate", MSD, "--set", "b=8 N*s/m", "--t-end", "2", "-o", out, "--quiet")
    names, units, cols = read_csv(out)
    r = pb.load(MSD).simulate(t_end=2.0, params={"b": "8 N*s/m"})
    assert names == ["time"] + r.names
    for n, u in zip(names, units):
        assert (r.units[n] or "") == u, n
    assert np.array_equal(cols["time"], r.time)
    for n in r.names:
        assert np.allclose(cols[n], r[n], rtol=1e-12, atol=0), n


def test_to_pandas_has_time_and_every_output_with_units():
    pd = pytest.importorskip("pandas")
    r = pb.load(RC).simulate(t_end=1.0)
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["time", "q", "v", "i"]
    assert np.array_equal(df["v"].to_numpy(), r["v"])
    assert df.attrs["units"]["v"] == "V"


def test_unknown_output_is_a_key_error():
    r = pb.load(RC).simulate(t_end=0.1)
    with pytest.raises(KeyError, match="no output 'nope'"):
        r["nope"]
    assert "v" in r and "nope" not in r
    assert r.keys() == ["time", "q", "v", "i"]


def test_causality_equations_and_diagram_equal_the_cli(cli):
    shaker = ROOT / "examples" / "shaker" / "models" / "simplified.toml"
    for f in (RC, shaker):
        m = pb.load(f)
        assert str(m.causality()) == cli("causality", f).stdout
        assert m.equations() == cli("equations", f).stdout
        assert m.equations(latex=True) == cli("equations", f, "--latex").stdout
        assert m.diagram() == cli("diagram", f).stdout
    svg = pb.load(RC)._repr_svg_()
    assert svg is not None and "<svg" in svg
    assert "digraph" in pb.load(RC).diagram(format="dot")


def test_causality_names_the_strokes():
    c = pb.load(RC).causality()
    assert [s.bond for s in c.strokes] == ["b1", "b2"]
    assert c.integral == ["C1"] and c.derivative == []
    # the capacitor sets the junction's effort
    assert c.strokes[0].effort_by == "C1"


def test_energy_columns_balance():
    r = pb.load(RC).simulate(t_end=5.0, energy=True, rtol=1e-10)
    for col in ("E_stored", "E_diss", "E_residual"):
        assert col in r
    # q0^2 / (2 C) = 0.5 J stored at first, dissipated in R afterwards
    assert r["E_stored"][0] == pytest.approx(0.5)
    assert np.allclose(r["E_stored"] + r["E_diss"], 0.5, atol=1e-8)


def test_with_params_and_loads():
    text = RC.read_text()
    m = pb.loads(text, name="rc.toml")
    assert m.file == "rc.toml"
    m2 = m.with_params({"R": "3 Ohm"})
    assert m2.parameters["R"].value == 3.0
    assert m.parameters["R"].value == 1.0


def test_params_may_be_expressions_and_keep_the_dimension_checks():
    m = pb.load(RC)
    a = m.simulate(t_end=1.0, params={"R": "1 + 1"})
    b = m.simulate(t_end=1.0, params={"R": 2.0})
    assert np.array_equal(a.values, b.values)
    assert a.last("v") == pytest.approx(math.exp(-0.5), rel=1e-7)  # R C = 2 s
    # R = 4 C is a capacitance: the model's dimension check rejects it, with the place
    with pytest.raises(pb.ModelError, match="'R' is capacitance") as info:
        m.simulate(params={"R": "4 * C"})
    assert info.value.kind == "unit" and info.value.line is not None
