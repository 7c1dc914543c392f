//! Four-way, critically centred servovalve (Moog D765 type): torque motor, second-order
//! spool and four square-root metering lands (Arvani et al. 2011, eq. 1-10).

use crate::components::{ComponentDef, Expansion, ParamDef, PortDef, SignalDef};
use crate::graph::Domain;
use crate::spec::ModelError;
use crate::units::Dimension;

/// `servovalve`: four-way critically centred flow-control servovalve.
pub static SERVOVALVE: ComponentDef = ComponentDef {
    type_name: "servovalve",
    category: "hydraulic",
    summary: "four-way servovalve (critically centred by default): torque motor, 2nd-order spool, four square-root lands; lap, coil/spool order and clamp options",
    doc: r#"Four-way, critically centred flow-control servovalve of the Moog D765 type, after
Arvani, Rideout, Krouglicof and Butt (2011), section 2.1, eq. 1-10.

**Ports** `P` (supply), `T` (return), `A`, `B` (load lines). Each port is an inner
0-junction (the port pressure `p_P`, `p_T`, `p_A`, `p_B`), so the direction of the
outer bonds does not matter. Flows `q_A`, `q_B` are counted positive **out of the
valve into the line** (A or B); `q_PA`, `q_BT`, `q_PB`, `q_AT`, `q_ST` are positive
in the direction of their names.

**Input** `u`: the normalised command (-1..1; 1 = rated current).

**Torque motor** (eq. 8), driven by a voltage amplifier: an electrical MSe
`V = u R_c i_rated` on a 1-junction with an I (`L_c`) and an R (`R_c`):
`L_c di/dt = V - R_c i`; normalised current `i_n = i / i_rated` (so `i_n -> u` with
the time constant `L_c / R_c`, 1.25 ms by default).

**Spool** (eq. 10): a `second_order` signal block,
`x_v'' + 2 zeta omega x_v' + omega^2 x_v = omega^2 i_n`, output `x_v` (the normalised
spool state before the clamp); the spool position is `y = clamp(x_v, -1, 1)`.

**Metering lands** (eq. 1-7, 9), each an MR element on its own 1-junction between two
port 0-junctions, with the regularised root `sroot(dp, dp_lam) = dp/(dp^2+dp_lam^2)^(1/4)`
(-> sign(dp) sqrt(|dp|) for |dp| >> dp_lam, linear near 0 so the Jacobian stays finite):

    K_V   = Q_N / sqrt(dP_N)                       (eq. 2)
    K_VPL = K_V sqrt(1 + rho_V^2)                   (eq. 4)
    K_VRL = K_V sqrt(1 + rho_V^2) / rho_V           (eq. 5)
    q_PA = K_VPL max( y, 0) sroot(p_P - p_A, dp_lam)
    q_BT = K_VRL max( y, 0) sroot(p_B - p_T, dp_lam)
    q_PB = K_VPL max(-y, 0) sroot(p_P - p_B, dp_lam)
    q_AT = K_VRL max(-y, 0) sroot(p_A - p_T, dp_lam)
    q_ST = G_ST (p_P - p_T)                         (internal leakage, linear R)
    q_A  = q_PA - q_AT,   q_B = q_PB - q_BT

With `rho_V = 1`, the two lands of one flow path in series with a load of zero pressure
drop pass `Q_N` at the rated total valve drop `dP_N` (`dP_N / 2` per land), which is the
Moog rating convention (eq. 6).

**Datasheet forms of the spool dynamics.** Give either `omega_V` (rad/s) or `f_V` (Hz,
the natural frequency; when given it overrides `omega_V`: `omega = 2 pi f_V`). Give
either `zeta_V` or `peak_dB` (the resonance peaking of the datasheet's frequency
response; when given it overrides `zeta_V`): with `M = 10^(peak_dB/20)` and eq. 10,
`M = 1/(2 zeta sqrt(1 - zeta^2))`, the underdamped root is
`zeta = sqrt((1 - sqrt(1 - 1/M^2)) / 2)` (`peak_dB` must be > 0; 1.49 dB gives 0.480).
The values used are the derived parameters `omega` and `zeta` of the instance; the
form is chosen in the model file (a later `--set` of the unused form has no effect).
The defaults of `f_V` and `peak_dB` are the values equivalent to `omega_V` and `zeta_V`.

**Options** (the defaults keep the valve above). `lap` (a fraction of the rated stroke)
shifts every land: `max(y - lap, 0)` and `max(-y - lap, 0)`, so `lap > 0` is an overlapped
valve with a dead band of `+-lap` and `lap < 0` an underlapped one whose four lands are open
by `-lap` at centre (Merritt 1967, section 3.4). `coil_order` 0 drives the spool with
`i_n = u` directly (no torque-motor lag), 1 is the L_c/R_c coil above, 2 adds a second
first-order lag `tau_c2` after the coil. `spool_order` 0 gives `x_v = i_n` (static spool),
1 a first-order spool `tau_V x_v' = i_n - x_v`, 2 the second-order spool above.
`clamp_input = 1` moves the limit from the spool position to the command:
`u_c = clamp(u, -1, 1)` drives the amplifier and `y = x_v` is not clamped (a dynamic
overshoot of the spool past 1 then opens the valve further).

**Derived parameters**: `K_V`, `K_VPL`, `K_VRL`, `omega`, `zeta`.

**Defaults**: `Q_N` 38 L/min and `dP_N` 70 bar (*assumed*, the
datasheet is not at hand), `rho_V` 1 (paper), `dp_lam` 1e4 Pa (*assumed*), `G_ST`
1e-12 m^3/(s Pa) (the paper's "infinitesimal leakage"), `R_c` 40 Ohm, `L_c` 0.05 H,
`i_rated` 30 mA (*assumed*), `zeta_V` 0.48 (paper: 1.5 dB peaking), `omega_V`
205.6 rad/s (chosen so that the 2 % settling time of the spool step is the paper's
0.04 s; the overshoot is 17.9 %).

Source: Arvani et al., "Bond graph modeling of a hydraulic vibration system:
simulation and control", 2011, eq. 1-10 and figures 3-7."#,
    ports: &[
        PortDef {
            name: "P",
            domain: Domain::Hydraulic,
            description: "supply port (pressure p_P)",
        },
        PortDef {
            name: "T",
            domain: Domain::Hydraulic,
            description: "return (tank) port (pressure p_T)",
        },
        PortDef {
            name: "A",
            domain: Domain::Hydraulic,
            description: "load line A; q_A positive out of the valve into the line",
        },
        PortDef {
            name: "B",
            domain: Domain::Hydraulic,
            description: "load line B; q_B positive out of the valve into the line",
        },
    ],
    params: &[
        ParamDef {
            name: "Q_N",
            unit: "m^3/s",
            dim: Dimension::VOLUME_FLOW,
            default: Some("38 L/min"),
            description: "rated flow at the rated valve drop dP_N (assumed)",
        },
        ParamDef {
            name: "dP_N",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("70 bar"),
            description: "rated total valve pressure drop (both lands; assumed)",
        },
        ParamDef {
            name: "rho_V",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("1"),
            description: "valve ratio K_VPL / K_VRL (eq. 3)",
        },
        ParamDef {
            name: "dp_lam",
            unit: "Pa",
            dim: Dimension::PRESSURE,
            default: Some("1e4 Pa"),
            description: "regularisation pressure of the square root (assumed)",
        },
        ParamDef {
            name: "G_ST",
            unit: "m^3/(s Pa)",
            dim: Dimension::HYD_CONDUCTANCE,
            default: Some("1e-12 m^3/(s*Pa)"),
            description: "laminar internal leakage conductance P -> T",
        },
        ParamDef {
            name: "R_c",
            unit: "Ohm",
            dim: Dimension::RESISTANCE,
            default: Some("40 Ohm"),
            description: "coil + current-sense resistance (assumed)",
        },
        ParamDef {
            name: "L_c",
            unit: "H",
            dim: Dimension::INDUCTANCE,
            default: Some("0.05 H"),
            description: "coil inductance (assumed)",
        },
        ParamDef {
            name: "i_rated",
            unit: "A",
            dim: Dimension::CURRENT,
            default: Some("0.030 A"),
            description: "rated coil current (u = 1; assumed)",
        },
        ParamDef {
            name: "zeta_V",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("0.48"),
            description: "spool damping ratio (overridden by peak_dB when given)",
        },
        ParamDef {
            name: "omega_V",
            unit: "rad/s",
            dim: Dimension::FREQUENCY,
            default: Some("205.6 rad/s"),
            description: "spool natural frequency (overridden by f_V when given)",
        },
        ParamDef {
            name: "f_V",
            unit: "Hz",
            dim: Dimension::FREQUENCY,
            default: Some("omega_V / (2 * pi)"),
            description: "spool natural frequency in Hz (datasheet form; overrides omega_V when given)",
        },
        ParamDef {
            name: "peak_dB",
            unit: "dB",
            dim: Dimension::NONE,
            default: Some(
                "if(zeta_V < sqrt(0.5), 20 * log10(1 / (2 * zeta_V * sqrt(max(1 - zeta_V^2, 1e-12)))), 0)",
            ),
            description: "resonance peaking of the spool response in dB (datasheet form; overrides zeta_V when given)",
        },
        ParamDef {
            name: "lap",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("0"),
            description: "land lap as a fraction of the rated stroke: > 0 overlap (dead band), < 0 underlap (open centre); 0 critically centred",
        },
        ParamDef {
            name: "coil_order",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("1"),
            description: "torque-motor lag: 0 none (i_n = u), 1 the L_c/R_c coil, 2 the coil and a second lag tau_c2 (literal)",
        },
        ParamDef {
            name: "tau_c2",
            unit: "s",
            dim: Dimension::TIME,
            default: Some("L_c / R_c"),
            description: "time constant of the second torque-motor lag (coil_order = 2)",
        },
        ParamDef {
            name: "spool_order",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("2"),
            description: "spool dynamics: 0 none (x_v = i_n), 1 first order tau_V, 2 second order omega, zeta (literal)",
        },
        ParamDef {
            name: "tau_V",
            unit: "s",
            dim: Dimension::TIME,
            default: Some("1 / omega_V"),
            description: "spool time constant (spool_order = 1)",
        },
        ParamDef {
            name: "clamp_input",
            unit: "1",
            dim: Dimension::NONE,
            default: Some("0"),
            description: "0: the spool position is clamped to -1..1 (output); 1: the command is clamped instead (input) and the spool is not",
        },
    ],
    inputs: &[SignalDef {
        name: "u",
        unit: "1",
        description: "normalised command (-1..1), amplifier voltage u R_c i_rated",
    }],
    outputs: &[
        SignalDef {
            name: "x_v",
            unit: "1",
            description: "normalised spool state of the second-order model (before the clamp)",
        },
        SignalDef {
            name: "y",
            unit: "1",
            description: "spool position clamp(x_v, -1, 1)",
        },
        SignalDef {
            name: "i",
            unit: "A",
            description: "coil current",
        },
        SignalDef {
            name: "i_n",
            unit: "1",
            description: "normalised coil current i / i_rated",
        },
        SignalDef {
            name: "q_A",
            unit: "m^3/s",
            description: "net flow out of port A into line A (q_PA - q_AT)",
        },
        SignalDef {
            name: "q_B",
            unit: "m^3/s",
            description: "net flow out of port B into line B (q_PB - q_BT)",
        },
        SignalDef {
            name: "q_PA",
            unit: "m^3/s",
            description: "land flow P -> A",
        },
        SignalDef {
            name: "q_BT",
            unit: "m^3/s",
            description: "land flow B -> T",
        },
        SignalDef {
            name: "q_PB",
            unit: "m^3/s",
            description: "land flow P -> B",
        },
        SignalDef {
            name: "q_AT",
            unit: "m^3/s",
            description: "land flow A -> T",
        },
        SignalDef {
            name: "q_ST",
            unit: "m^3/s",
            description: "internal leakage P -> T",
        },
    ],
    uses_fluid: false,
    expand,
};

fn expand(ex: &mut Expansion<'_>) -> Result<(), ModelError> {
    use crate::components::parts::choice;
    let coil_order = choice(ex, "coil_order", &[0, 1, 2])?;
    let spool_order = choice(ex, "spool_order", &[0, 1, 2])?;
    let clamp_input = choice(ex, "clamp_input", &[0, 1])? == 1;
    let u_given = ex.input("u")?;
    let u_cmd = u_given.clone();
    let u = if clamp_input {
        format!("clamp({u_given}, -1, 1)")
    } else {
        u_given
    };
    let p = |ex: &Expansion<'_>, n: &str| ex.p(n);

    // ---- derived parameters
    let k_v = format!("{} / sqrt({})", p(ex, "Q_N"), p(ex, "dP_N"));
    ex.derived("K_V", &k_v);
    let k_vpl = format!("{} * sqrt(1 + {}^2)", p(ex, "K_V"), p(ex, "rho_V"));
    ex.derived("K_VPL", &k_vpl);
    let k_vrl = format!(
        "{} * sqrt(1 + {r}^2) / {r}",
        p(ex, "K_V"),
        r = p(ex, "rho_V")
    );
    ex.derived("K_VRL", &k_vrl);
    let omega = if ex.given("f_V") {
        format!("2 * pi * {}", p(ex, "f_V"))
    } else {
        p(ex, "omega_V")
    };
    ex.derived("omega", &omega);
    let zeta = if ex.given("peak_dB") {
        format!(
            "sqrt((1 - sqrt(1 - 1 / (10^({} / 20))^2)) / 2)",
            p(ex, "peak_dB")
        )
    } else {
        p(ex, "zeta_V")
    };
    ex.derived("zeta", &zeta);

    // ---- torque motor: MSe (amplifier) - 1 - I (L_c), R (R_c)
    if coil_order == 0 {
        ex.output("i", &format!("{u} * {}", p(ex, "i_rated")));
    } else {
        let volts = format!("{u} * {} * {}", p(ex, "R_c"), p(ex, "i_rated"));
        ex.element(
            "Amp",
            "MSe",
            &[("effort", volts), ("domain", "electrical".into())],
        );
        ex.element("Coil", "1", &[("domain", "electrical".into())]);
        ex.element("Lc", "I", &[("I", p(ex, "L_c"))]);
        ex.element("Rc", "R", &[("R", p(ex, "R_c"))]);
        ex.bond("Amp", "Coil");
        ex.bond("Coil", "Lc");
        ex.bond("Coil", "Rc");
        let i = ex.q("Lc.f");
        ex.output("i", &i);
    }
    let i_n = format!("{} / {}", ex.q("i"), p(ex, "i_rated"));
    if coil_order == 2 {
        ex.output("i_n1", &i_n);
        ex.block(
            "i_n",
            "first_order",
            &[("input", ex.q("i_n1")), ("tau", p(ex, "tau_c2"))],
        );
    } else {
        ex.output("i_n", &i_n);
    }

    // ---- spool: second-order block and clamp
    match spool_order {
        0 => ex.output("x_v", &ex.q("i_n")),
        1 => ex.block(
            "x_v",
            "first_order",
            &[("input", ex.q("i_n")), ("tau", p(ex, "tau_V"))],
        ),
        _ => ex.block(
            "x_v",
            "second_order",
            &[
                ("input", ex.q("i_n")),
                ("omega", p(ex, "omega")),
                ("zeta", p(ex, "zeta")),
            ],
        ),
    }
    let y = if clamp_input {
        ex.q("x_v")
    } else {
        format!("clamp({}, -1, 1)", ex.q("x_v"))
    };
    ex.output("y", &y);

    // ---- ports: 0-junctions
    for port in ["P", "T", "A", "B"] {
        ex.element(port, "0", &[("domain", "hydraulic".into())]);
        ex.port(port, port);
    }

    // ---- lands: MR on a 1-junction from -> J -> to, so that e = p_from - p_to
    let y = ex.q("y");
    let lap = p(ex, "lap");
    let lands = [
        ("PA", "P", "A", "K_VPL", format!("max({y} - {lap}, 0)")),
        ("BT", "B", "T", "K_VRL", format!("max({y} - {lap}, 0)")),
        ("PB", "P", "B", "K_VPL", format!("max(-{y} - {lap}, 0)")),
        ("AT", "A", "T", "K_VRL", format!("max(-{y} - {lap}, 0)")),
    ];
    for (name, from, to, k, open) in lands {
        let j = format!("J_{name}");
        let r = format!("R_{name}");
        let law = format!("{} * {open} * sroot(e, {})", p(ex, k), p(ex, "dp_lam"));
        ex.element(&j, "1", &[("domain", "hydraulic".into())]);
        ex.element(&r, "MR", &[("flow", law)]);
        ex.bond(from, &j);
        ex.bond(&j, to);
        ex.bond(&j, &r);
        let q = ex.q(&format!("{r}.f"));
        ex.output(&format!("q_{name}"), &q);
    }

    // ---- internal leakage P -> T (linear, written as a conductance so G_ST = 0 is allowed)
    ex.element("J_ST", "1", &[("domain", "hydraulic".into())]);
    let leak = format!("{} * e", p(ex, "G_ST"));
    ex.element("R_ST", "R", &[("flow", leak)]);
    ex.bond("P", "J_ST");
    ex.bond("J_ST", "T");
    ex.bond("J_ST", "R_ST");
    let q = ex.q("R_ST.f");
    ex.output("q_ST", &q);

    let q_a = format!("{} - {}", ex.q("q_PA"), ex.q("q_AT"));
    ex.output("q_A", &q_a);
    let q_b = format!("{} - {}", ex.q("q_PB"), ex.q("q_BT"));
    ex.output("q_B", &q_b);

    // Guard rails (warnings): the valve saturates.
    use crate::graph::MonitorKind::Above;
    let spool = format!("abs({})", ex.q("x_v"));
    // 1e-3 above the travel limit, so a spool that settles exactly at the limit (a rated
    // command held) is not reported at every instant because of round-off.
    ex.monitor(
        "spool_limit",
        &spool,
        Above,
        "1.001",
        "the spool went past its travel limit (|x_v| > 1.001): the opening is clamped, the valve saturates",
    );
    ex.monitor(
        "command_limit",
        &format!("abs({u_cmd})"),
        Above,
        "1",
        "the command is beyond the rated current (|u| > 1)",
    );
    Ok(())
}
