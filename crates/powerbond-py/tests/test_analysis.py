"""Linearisation, frequency response and metrics against closed forms."""

import math

import numpy as np
import pytest

import powerbond as pb
from conftest import VERIFICATION

MSD = VERIFICATION / "mass_spring_damper.toml"
K, M, B = 200.0, 2.0, 4.0


def test_linearize_mass_spring_damper_matches_its_equations():
    lm = pb.load(MSD).linearize(inputs=["Fin"], outputs=["x", "v"])
    s = lm.state_names
    assert sorted(s) == ["K.q", "M.p"]
    iq, ip = s.index("K.q"), s.index("M.p")
    A = np.zeros((2, 2))
    A[iq, ip] = 1 / M  # dq/dt = p / m
    A[ip, iq] = -K  # dp/dt = -k q - b p / m + F
    A[ip, ip] = -B / M
    assert np.allclose(lm.A, A, rtol=1e-9, atol=1e-12)
    Bm = np.zeros((2, 1))
    Bm[ip, 0] = 1.0
    assert np.allclose(lm.B, Bm, atol=1e-12)
    assert lm.output_names == ["x", "v"] and lm.input_names == ["Fin"]
    C = np.zeros((2, 2))
    C[0, iq] = 1.0
    C[1, ip] = 1 / M
    assert np.allclose(lm.C, C, atol=1e-12)
    assert np.allclose(lm.D, 0.0)
    wn, zeta = math.sqrt(K / M), B / (2 * math.sqrt(K * M))
    poles = sorted(lm.poles(), key=lambda p: p.imag)
    wd = wn * math.sqrt(1 - zeta**2)
    assert np.allclose(poles, [-zeta * wn - 1j * wd, -zeta * wn + 1j * wd], rtol=1e-9)


def test_linearize_to_pandas_names_rows_and_columns():
    pytest.importorskip("pandas")
    lm = pb.load(MSD).linearize(inputs="Fin", outputs="x")
    frames = lm.to_pandas()
    assert list(frames["B"].columns) == ["Fin"]
    assert list(frames["C"].index) == ["x"]
    assert np.array_equal(frames["A"].to_numpy(), lm.A)


def test_bode_matches_the_transfer_function():
    bd = pb.load(MSD).bode("Fin", "x", f_min=0.1, f_max=100.0, points=200)
    w = 2 * np.pi * bd.frequency_hz
    H = 1.0 / (K - M * w**2 + 1j * B * w)
    assert np.allclose(bd.response, H, rtol=1e-9)
    assert np.allclose(bd.magnitude_db, 20 * np.log10(np.abs(H)), atol=1e-9)
    assert bd.frequency_hz[0] == pytest.approx(0.1) and bd.frequency_hz[-1] == pytest.approx(100.0)
    peak = bd.peak()
    wr = math.sqrt(K / M) * math.sqrt(1 - 2 * (B / (2 * math.sqrt(K * M))) ** 2)
    assert peak["frequency_hz"] == pytest.approx(wr / (2 * math.pi), rel=1e-6)
    assert bd.phase_crossing_hz(-90.0) == pytest.approx(math.sqrt(K / M) / (2 * math.pi), rel=1e-6)
    assert len(bd) == 200 and bd.to_csv().startswith("frequency_hz")


def test_bode_equals_the_cli_csv(cli, tmp_path):
    out = tmp_path / "bode.csv"
    cli("bode", MSD, "--input", "Fin", "--output", "x", "--f-min", "0.5", "--f-max", "50", "--points", "50", "-o", out)
    bd = pb.load(MSD).bode("Fin", "x", f_min=0.5, f_max=50.0, points=50)
    assert out.read_text() == bd.to_csv()


def test_analysis_arguments_are_checked():
    m = pb.load(MSD)
    with pytest.raises(ValueError, match="f_min"):
        m.bode("Fin", "x", f_min=10.0, f_max=1.0)
    with pytest.raises(ValueError, match="unknown output 'nope'"):
        m.linearize(inputs=["Fin"], outputs=["nope"])
    with pytest.raises(ValueError, match="at"):
        m.linearize(inputs=["Fin"], at="sometime")
    with pytest.raises(ValueError, match="inputs"):
        m.linearize(inputs=[])
    with pytest.raises(ValueError):
        m.linearize(inputs=["nope"])


def test_linearize_at_a_time_and_steady():
    m = pb.load(MSD)
    # the state of the step response at t = 4.9 s, 4.4 s after the 10 N step
    lm = m.linearize(inputs=["Fin"], at=4.9)
    assert lm.t_op == pytest.approx(4.9)
    iq = lm.state_names.index("K.q")
    wn, zeta = math.sqrt(K / M), B / (2 * math.sqrt(K * M))
    wd, tau = wn * math.sqrt(1 - zeta**2), 4.4
    x = 10.0 / K * (1 - math.exp(-zeta * wn * tau) * (math.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * tau)))
    assert lm.x_op[iq] == pytest.approx(x, rel=1e-6)
    lm2 = m.linearize(inputs=["Fin"], at="steady")
    assert np.allclose(lm2.dx_op, 0.0, atol=1e-9)


def test_metrics_of_a_first_order_step():
    tau = 0.2
    t = np.linspace(0.0, 3.0, 30001)
    y = 1.0 - np.exp(-t / tau)
    m = pb.metrics(t, y)
    # final value from the last sample: 1 - exp(-15)
    fv = 1 - math.exp(-3.0 / tau)
    assert m["final_value"] == pytest.approx(fv)
    assert m["rise_time"] == pytest.approx(tau * math.log(9), rel=1e-4)
    assert m["settling_time_2"] == pytest.approx(-tau * math.log(0.02 * fv / 1.0), rel=1e-3)
    assert m["overshoot_percent"] == pytest.approx(0.0, abs=1e-9)
    r = np.ones_like(t)
    mr = pb.metrics(t, y, reference=r, t_from=1.0)
    # tracking error e = exp(-t / tau) on [1, 3]: its mean is known in closed form
    mean = tau * (math.exp(-1 / tau) - math.exp(-3 / tau)) / 2.0
    assert mr["tracking_mean"] == pytest.approx(mean, rel=1e-6)
    assert mr["tracking_max_abs"] == pytest.approx(math.exp(-1 / tau), rel=1e-9)


def test_metrics_arguments_are_checked():
    t = np.linspace(0, 1, 11)
    with pytest.raises(ValueError, match="values but time has"):
        pb.metrics(t, t[:5])
    with pytest.raises(ValueError, match="window"):
        pb.metrics(t, t, t_from=2.0)
    with pytest.raises(TypeError):
        pb.metrics(t, "abc")
    with pytest.raises(ValueError, match="before"):
        pb.metrics(t[::-1], t)
