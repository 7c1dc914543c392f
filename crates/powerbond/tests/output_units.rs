//! The unit of every output is inferred from the model, never from the column's name:
//! checked against units known by hand for outputs across the domains (electrical,
//! translation, rotation, hydraulic, signals), for outputs named to mislead, for the
//! energy columns, and for outputs whose unit cannot be known. Then the CSV round trip:
//! what `write_csv` writes, `read_csv` reads back (names, units, values bit for bit).

use powerbond::compile::{compile, CompileOptions};
use powerbond::sim::{read_csv, simulate, Unit};
use powerbond::solve::SolverOptions;
use powerbond::units::{parse_unit, Dimension};

fn units_of(src: &str, energy: bool) -> Vec<(String, Unit)> {
    let model = powerbond::model::load_str("units.toml", src).expect("model");
    let sys = compile(
        &model,
        &CompileOptions {
            energy,
            ..Default::default()
        },
    )
    .expect("compile");
    assert_eq!(sys.output_units().len(), sys.output_names().len());
    sys.output_names()
        .iter()
        .cloned()
        .zip(sys.output_units().iter().cloned())
        .collect()
}

/// `(name, expected SI spelling)`; `""` dimensionless, `"?"` unknown.
fn check(src: &str, expected: &[(&str, &str)]) {
    let got = units_of(src, false);
    for (name, want) in expected {
        let (_, u) = got
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no output {name}"));
        match *want {
            "?" => assert_eq!(*u, Unit::Unknown, "{name}"),
            "" => assert_eq!(*u, Unit::Dimensionless, "{name}"),
            s => {
                assert_eq!(u.symbol(), s, "{name}: {u:?}");
                // the spelling means the dimension it names
                let (scale, dim) = parse_unit(s).expect("a unit");
                assert_eq!((scale, Some(dim)), (1.0, u.dimension()), "{name}");
            }
        }
    }
}

#[test]
fn electrical_rlc_outputs() {
    // Se - 1(R, L, C): every quantity of the series loop.
    check(
        r#"
        [model]
        name = "rlc"
        [parameters]
        V = "12 V"
        R = "10 Ohm"
        L = "1 mH"
        C = "1 uF"
        [elements]
        S = { type = "Se", effort = "V", domain = "electrical" }
        J = { type = "1" }
        Rr = { type = "R", R = "R" }
        Li = { type = "I", I = "L" }
        Cc = { type = "C", C = "C" }
        [bonds]
        b1 = "S -> J"
        b2 = "J -> Rr"
        b3 = "J -> Li"
        b4 = "J -> Cc"
        [outputs]
        v_C = "Cc.e"
        i = "Li.f"
        q = "Cc.q"
        flux = "Li.p"
        P_R = "Rr.e * Rr.f"
        i_over = "Cc.e / R"
        x = "V - Rr.e"
        tau = "R * C"
        omega0 = "1 / sqrt(L * C)"
        "#,
        &[
            ("v_C", "V"),
            ("i", "A"),
            ("q", "C"),
            ("flux", "V s"),
            ("P_R", "W"),
            ("i_over", "A"),
            // named like a position, it is a voltage
            ("x", "V"),
            ("tau", "s"),
            ("omega0", "1/s"),
        ],
    );
}

#[test]
fn translation_and_energy_outputs() {
    let src = r#"
        [model]
        name = "msd"
        [parameters]
        m = "1 kg"
        k = "4 N/m"
        b = "0.5 N*s/m"
        x_off = "0.01 m"
        [elements]
        J = { type = "1" }
        M = { type = "I", I = "m", domain = "translation" }
        K = { type = "C", C = "1/k", q0 = "0.1 m" }
        B = { type = "R", R = "b" }
        [bonds]
        b1 = "J -> M"
        b2 = "J -> K"
        b3 = "J -> B"
        [outputs]
        pos = "K.q - x_off"
        shifted = "K.q + 0.02[m]"
        v = "M.f"
        p = "M.p"
        F = "K.e"
        F_b = "B.e"
        E = "M.p^2 / (2 * m) + k * K.q^2 / 2"
        a = "-(k * K.q + b * M.f) / m"
        ratio = "K.q / x_off"
        "#;
    check(
        src,
        &[
            ("pos", "m"),
            // a literal in a sum carries its unit (a bare number there is rejected by
            // the dimension check)
            ("shifted", "m"),
            ("v", "m/s"),
            ("p", "N s"),
            ("F", "N"),
            ("F_b", "N"),
            ("E", "N m"),
            ("a", "m/s^2"),
            ("ratio", ""),
        ],
    );
    // The energy columns are J and W by definition.
    let got = units_of(src, true);
    let tail: Vec<(&str, &str)> = got[got.len() - 6..]
        .iter()
        .map(|(n, u)| (n.as_str(), u.symbol()))
        .collect();
    assert_eq!(
        tail,
        [
            ("E_stored", "J"),
            ("P_in", "W"),
            ("P_diss", "W"),
            ("E_in", "J"),
            ("E_diss", "J"),
            ("E_residual", "J")
        ]
    );
}

#[test]
fn rotation_outputs_and_states_without_outputs() {
    let src = r#"
        [model]
        name = "rot"
        [parameters]
        Jm = "2e-5 kg*m^2"
        kt = "0.3 N*m/rad"
        c = "1e-4 N*m*s/rad"
        [elements]
        T = { type = "Se", effort = "0.01 N*m", domain = "rotation" }
        J = { type = "1" }
        In = { type = "I", I = "Jm" }
        K = { type = "C", C = "1/kt" }
        D = { type = "R", R = "c" }
        [bonds]
        b1 = "T -> J"
        b2 = "J -> In"
        b3 = "J -> K"
        b4 = "J -> D"
        "#;
    // no [outputs]: the states are the columns, angle (rad: no unit) and momentum
    let got = units_of(src, false);
    let by_name = |n: &str| got.iter().find(|(m, _)| m == n).map(|(_, u)| u.clone());
    assert_eq!(by_name("K.q"), Some(Unit::Dimensionless));
    assert_eq!(
        by_name("In.p").map(|u| u.symbol().to_string()),
        Some("N m s".into())
    );
    let with_outputs = format!(
        "{src}\n[outputs]\nomega = \"In.f\"\ntorque = \"K.e\"\nangle = \"K.q\"\npower = \"D.e * D.f\"\n"
    );
    check(
        &with_outputs,
        &[
            ("omega", "1/s"),
            ("torque", "N m"),
            ("angle", ""),
            ("power", "W"),
        ],
    );
}

#[test]
fn hydraulic_outputs_named_freely() {
    check(
        r#"
        [model]
        name = "tank"
        [parameters]
        Q = "10 L/min"
        Ch = "1e-9 m^3/Pa"
        Rh = "1e9 Pa*s/m^3"
        rho = "870 kg/m^3"
        A_o = "1 mm^2"
        [elements]
        P = { type = "Sf", flow = "Q", domain = "hydraulic" }
        N = { type = "0" }
        T = { type = "C", C = "Ch" }
        O = { type = "R", R = "Rh" }
        [bonds]
        b1 = "P -> N"
        b2 = "N -> T"
        b3 = "N -> O"
        [outputs]
        pressure_chamber = "T.e"
        level = "T.q"
        q_out = "O.f"
        speed = "sqrt(2 * T.e / rho)"
        q_orifice = "0.6 * A_o * sroot(2 * T.e / rho, 1[m^2/s^2])"
        root_p = "sqrt(T.e)"
        pump_power = "T.e * P.f"
        "#,
        &[
            ("pressure_chamber", "Pa"),
            ("level", "m^3"),
            ("q_out", "m^3/s"),
            ("speed", "m/s"),
            ("q_orifice", "m^3/s"),
            // Pa^(1/2) has no integer SI exponents: not known rather than made up
            ("root_p", "?"),
            ("pump_power", "W"),
        ],
    );
}

#[test]
fn signal_outputs() {
    check(
        r#"
        [model]
        name = "signals"
        [parameters]
        r0 = "0.15 m"
        r1 = "0.05 m"
        f = "2 Hz"
        v_ref = "1 m/s"
        tau = "0.1 s"
        K_bare = 2.5
        [signals]
        ref = { type = "expression", expr = "r0 + r1 * sin(2 * pi * f * t)" }
        ref_dot = { type = "expression", expr = "2 * pi * f * r1 * cos(2 * pi * f * t)" }
        vstep = { type = "step", t0 = 0.1, after = "v_ref" }
        pos = { type = "integrator", input = "vstep" }
        lag = { type = "first_order", input = "ref", tau = "tau" }
        e = { type = "sum", inputs = ["ref", "lag"], signs = "+-" }
        lim = { type = "limiter", input = "e", min = "-0.01 m", max = "0.01 m" }
        norm = { type = "expression", expr = "e / r1" }
        gained = { type = "gain", input = "e", k = "K_bare" }
        lut = { type = "table", x = [0, 1], y = [0, 1] }
        [elements]
        M = { type = "MSf", flow = "vstep", domain = "translation" }
        R = { type = "R", R = "1 N*s/m" }
        [bonds]
        b1 = "M -> R"
        [outputs]
        ref = "ref"
        ref_dot = "ref_dot"
        pos = "pos"
        lag = "lag"
        lim = "lim"
        norm = "norm"
        gained = "gained"
        lut = "lut"
        clock = "2 * t"
        "#,
        &[
            ("ref", "m"),
            ("ref_dot", "m/s"),
            // the integral of a velocity
            ("pos", "m"),
            ("lag", "m"),
            ("lim", "m"),
            ("norm", ""),
            // a parameter written as a bare number has no known dimension
            ("gained", "?"),
            ("lut", "?"),
            ("clock", "s"),
        ],
    );
}

#[test]
fn the_shaker_outputs_have_the_units_of_their_quantities() {
    // Not by their names: by the components' laws and the parameters' units.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/shaker");
    let file = ["models/simplified.toml", "simplified.toml"]
        .iter()
        .map(|f| path.join(f))
        .find(|p| p.exists())
        .expect("the simplified shaker model");
    let model = powerbond::model::load(&file).expect("model");
    let sys = compile(&model, &CompileOptions::default()).expect("compile");
    let want = [
        ("r", "m"),
        ("x", "m"),
        ("v", "m/s"),
        ("p_A", "Pa"),
        ("p_B", "Pa"),
        ("i_coil", "A"),
        ("q_A", "m^3/s"),
        ("q_B", "m^3/s"),
        ("q_rvA", "m^3/s"),
        ("q_rvB", "m^3/s"),
    ];
    for (n, u) in want {
        let k = sys.output_names().iter().position(|m| m == n).expect(n);
        assert_eq!(sys.output_units()[k].symbol(), u, "{n}");
    }
}

#[test]
fn csv_round_trip_keeps_names_units_and_values() {
    let model = powerbond::model::load_str(
        "rt.toml",
        r#"
        [model]
        name = "rt"
        [parameters]
        m = "1 kg"
        k = "4 N/m"
        K_bare = 3
        [elements]
        J = { type = "1" }
        M = { type = "I", I = "m", domain = "translation" }
        K = { type = "C", C = "1/k", q0 = "0.1 m" }
        [bonds]
        b1 = "J -> M"
        b2 = "J -> K"
        [outputs]
        x = "K.q"
        v = "M.f"
        ratio = "K.q / (0.1 * K.q + 1e-3[m])"
        odd = "K_bare * K.q"
        tiny = "1e-300 * K.q"
        "#,
    )
    .expect("model");
    let sys = compile(&model, &CompileOptions::default()).expect("compile");
    let opts = SolverOptions {
        t_end: 1.0,
        dt_out: 0.1,
        rtol: 1e-8,
        atol: vec![1e-10],
        ..Default::default()
    };
    let r = simulate(&sys, &opts);
    assert!(r.error.is_none());
    assert_eq!(r.unit("x").map(Unit::symbol), Some("m"));
    assert_eq!(r.unit("odd"), Some(&Unit::Unknown));
    assert_eq!(r.unit("nope"), None);
    let mut buf = Vec::new();
    r.write_csv(&mut buf).expect("write");
    let text = String::from_utf8(buf).expect("utf-8");
    assert_eq!(
        text.lines().next(),
        Some("time [s],x [m],v [m/s],ratio,odd,tiny [m]")
    );
    let t = read_csv(&text).expect("read back");
    assert_eq!(t.names[0], "time");
    assert_eq!(t.names[1..], r.names[..]);
    assert_eq!(t.units, ["s", "m", "m/s", "", "", "m"]);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(t.time()), bits(&r.t));
    for (k, n) in r.names.iter().enumerate() {
        assert_eq!(
            bits(&t.columns[k + 1]),
            bits(&r.column(n).expect("column")),
            "{n}"
        );
    }
}

#[test]
fn every_named_spelling_reads_back_as_its_dimension() {
    use powerbond::sim::output_units::si_symbol;
    let dims = [
        Dimension::LENGTH,
        Dimension::FORCE,
        Dimension::PRESSURE,
        Dimension::VOLUME_FLOW,
        Dimension::ENERGY,
        Dimension::POWER,
        Dimension::VOLTAGE,
        Dimension::CURRENT,
        Dimension::MAGNETIC_FLUX,
        Dimension::ROT_DAMPING,
        Dimension::HYD_RESISTANCE,
        Dimension::HYD_CAPACITANCE,
        Dimension::HYD_INERTANCE,
        Dimension::HYD_CONDUCTANCE,
        Dimension::DYNAMIC_VISCOSITY,
        Dimension::INERTIA,
        Dimension::new(-5, 1, 0, 0, 0, 0, 0),
    ];
    for d in dims {
        let s = si_symbol(d);
        assert_eq!(parse_unit(&s).ok(), Some((1.0, d)), "{s}");
    }
    assert_eq!(si_symbol(Dimension::NONE), "");
}
