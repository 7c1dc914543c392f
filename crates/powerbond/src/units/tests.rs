use super::dimension::*;
use super::table::*;
use super::*;
use std::f64::consts::PI;

fn close(a: f64, b: f64, rel: f64) -> bool {
    a == b || (a - b).abs() <= rel * a.abs().max(b.abs())
}

#[track_caller]
fn check(s: &str, value: f64, dim: Dimension) {
    let q = parse_quantity(s).unwrap_or_else(|e| panic!("{s:?}: {e}"));
    assert!(
        close(q.value, value, 1e-12),
        "{s:?}: got {} expected {}",
        q.value,
        value
    );
    assert_eq!(q.dim, dim, "{s:?}: got {} expected {}", q.dim, dim);
    // parse_expecting agrees.
    assert_eq!(parse_expecting(s, dim), Ok(q.value), "{s:?}");
}

#[track_caller]
fn err(s: &str) -> UnitError {
    match parse_quantity(s) {
        Ok(q) => panic!("{s:?} parsed as {q:?}, expected an error"),
        Err(e) => e,
    }
}

#[test]
fn brief_examples() {
    use Dimension as D;
    check("70 bar", 7e6, D::PRESSURE);
    check("38 L/min", 6.333_333_333_333_333e-4, D::VOLUME_FLOW);
    check("2.5 in", 0.0635, D::LENGTH);
    check("27 cSt", 27e-6, D::KINEMATIC_VISCOSITY);
    check("1e-12 m^3/(s*Pa)", 1e-12, D::HYD_CONDUCTANCE);
    check("2000 N*s/m", 2000.0, D::DAMPING);
    check("2000 N s/m", 2000.0, D::DAMPING);
    check("205.6 rad/s", 205.6, D::ANGULAR_VELOCITY);
    check("1.5 GPa", 1.5e9, D::PRESSURE);
    check("0.023409 Pa s", 0.023409, D::DYNAMIC_VISCOSITY);
    check("40 Ohm", 40.0, D::RESISTANCE);
    check("0.05 H", 0.05, D::INDUCTANCE);
    check("30 mA", 0.03, D::CURRENT);
    check("1 kHz", 1000.0, D::FREQUENCY);
    check("5 ms", 0.005, D::TIME);
    check("867 kg/m^3", 867.0, D::DENSITY);
    check("0.3", 0.3, D::NONE);
    check("-1e5 Pa", -1e5, D::PRESSURE);
    check("1e9 Pa*s/m^3", 1e9, D::HYD_RESISTANCE);
    check("10 um", 1e-5, D::LENGTH);
    check("1 µm", 1e-6, D::LENGTH);
    check("1 μm", 1e-6, D::LENGTH);
    check("90 deg", PI / 2.0, D::ANGLE);
    check("3000 rpm", 100.0 * PI, D::ANGULAR_VELOCITY);
    check("3000 rpm", 314.159_265_358_979_3, D::FREQUENCY);
    check("14 MPa", 14e6, D::PRESSURE);
    check("1 L", 1e-3, D::VOLUME);
    check("1 psi", 6894.757293168362, D::PRESSURE);
    check("1 lbf", 4.448_221_615_260_5, D::FORCE);
    check("1 ft", 0.3048, D::LENGTH);
    check("1 gal", 3.785_411_784e-3, D::VOLUME);
    check("1 cc", 1e-6, D::VOLUME);
    check("1 hp", 745.699_871_582_270_2, D::POWER);
    check("1 kW", 1000.0, D::POWER);
    check("12 V", 12.0, D::VOLTAGE);
    check("1 uF", 1e-6, D::CAPACITANCE);
    check("1 mH", 1e-3, D::INDUCTANCE);
    check("1 Nm", 1.0, D::TORQUE);
    check("1 N*m", 1.0, D::TORQUE);
    check("1 kg*m^2", 1.0, D::INERTIA);
    check("1 cm^3", 1e-6, D::VOLUME);
    check("1 mm^2", 1e-6, D::AREA);
}

#[test]
fn exact_decimal_results() {
    // Prefix scaling by exact powers of ten rounds like the literal.
    assert_eq!(parse_quantity("27 cSt").unwrap().value, 27e-6);
    assert_eq!(parse_quantity("30 mA").unwrap().value, 0.03);
    assert_eq!(parse_quantity("10 um").unwrap().value, 1e-5);
    assert_eq!(parse_quantity("70 bar").unwrap().value, 7e6);
    assert_eq!(parse_quantity("2.5 in").unwrap().value, 2.5 * 0.0254);
    assert_eq!(parse_quantity("1 kg").unwrap().value, 1.0);
    assert_eq!(parse_quantity("1 mm^2").unwrap().value, 1e-6);
}

#[test]
fn more_units() {
    use Dimension as D;
    check("1 min", 60.0, D::TIME);
    check("2 h", 7200.0, D::TIME);
    check("1 atm", 101325.0, D::PRESSURE);
    check("1 lb", 0.45359237, D::MASS);
    check("1 rev", 2.0 * PI, D::NONE);
    check("60 rev/min", 2.0 * PI, D::ANGULAR_VELOCITY);
    check("10 cc/rev", 1e-5 / (2.0 * PI), D::VOLUME);
    check("1 mm", 1e-3, D::LENGTH);
    check("1 nm", 1e-9, D::LENGTH);
    check("1 dam", 10.0, D::LENGTH);
    check("1 daN", 10.0, D::FORCE);
    check("1 hPa", 100.0, D::PRESSURE);
    check("1 mbar", 100.0, D::PRESSURE);
    check("1 kNm", 1000.0, D::TORQUE);
    check("5 cP", 5e-3, D::DYNAMIC_VISCOSITY);
    check("1 mL", 1e-6, D::VOLUME);
    check("1 ml", 1e-6, D::VOLUME);
    check("2 kΩ", 2000.0, D::RESISTANCE);
    check("2 MΩ", 2e6, D::RESISTANCE);
    check("1 Ω", 1.0, D::RESISTANCE);
    check("1 mrad", 1e-3, D::ANGLE);
    check("90°", PI / 2.0, D::ANGLE);
    check("1 mWb", 1e-3, D::MAGNETIC_FLUX);
    check("300 K", 300.0, D::TEMPERATURE);
    check("1 mol", 1.0, D::AMOUNT);
    check("1 cd", 1.0, D::LUMINOUS_INTENSITY);
    check("1 C", 1.0, D::CHARGE);
    check("1 J", 1.0, D::ENERGY);
    check("1 pF", 1e-12, D::CAPACITANCE);
    check("1 fs", 1e-15, D::TIME);
    check("1 as", 1e-18, D::TIME);
    check("1 Ym", 1e24, D::LENGTH);
    check("1 Zm", 1e21, D::LENGTH);
    check("1 Em", 1e18, D::LENGTH);
    check("1 Pm", 1e15, D::LENGTH);
    check("1 Tm", 1e12, D::LENGTH);
    check("1 dm^3", 1e-3, D::VOLUME);
    check("1 km/h", 1.0 / 3.6, D::VELOCITY);
    check("9.81 m/s^2", 9.81, D::ACCELERATION);
    check("9.81 m s^-2", 9.81, D::ACCELERATION);
    check("9.81 m s^(-2)", 9.81, D::ACCELERATION);
    check("9.81 m/s²", 9.81, D::ACCELERATION);
    check("9.81 m s⁻²", 9.81, D::ACCELERATION);
    check("1 m³", 1.0, D::VOLUME);
    check("1 m·s", 1.0, D::new(1, 0, 1, 0, 0, 0, 0));
    check("1 m⋅s", 1.0, D::new(1, 0, 1, 0, 0, 0, 0));
    check("1e4 N/m", 1e4, D::STIFFNESS);
    check("1 N m s", 1.0, D::ROT_DAMPING);
    check("2 N m/rad", 2.0, D::ROT_STIFFNESS);
    check("1 N s", 1.0, D::MOMENTUM);
    check("1e10 Pa s^2/m^3", 1e10, D::HYD_INERTANCE);
    check("1e-12 m^3/Pa", 1e-12, D::HYD_CAPACITANCE);
    check("1 kg/s", 1.0, D::MASS_FLOW);
    check("50 Hz", 50.0, D::FREQUENCY);
    check("100 1/s", 100.0, D::FREQUENCY);
    check("1 1/(s Pa)", 1.0, D::new(1, -1, 1, 0, 0, 0, 0));
    check("1 m^0", 1.0, D::NONE);
    check("1 m/m", 1.0, D::NONE);
    check(
        "1 psi/in",
        6894.757293168362 / 0.0254,
        D::new(-2, 1, -2, 0, 0, 0, 0),
    );
}

#[test]
fn number_syntax() {
    use Dimension as D;
    check("  +1.5e3   Pa  ", 1500.0, D::PRESSURE);
    check(".5 m", 0.5, D::LENGTH);
    check("5. m", 5.0, D::LENGTH);
    check("1.e3 m", 1000.0, D::LENGTH);
    check("1E-3 m", 1e-3, D::LENGTH);
    check("70bar", 7e6, D::PRESSURE);
    check("1e3m", 1000.0, D::LENGTH);
    check("\t42\n", 42.0, D::NONE);
    check("-0", 0.0, D::NONE);
    // 'E' as exa prefix after a number without exponent digits.
    check("1Em", 1e18, D::LENGTH);
}

#[test]
fn division_is_left_associative() {
    let (f, d) = parse_unit("N/m/s").unwrap();
    assert_eq!((f, d), parse_unit("N/(m s)").unwrap());
    assert_eq!(d, Dimension::new(0, 1, -3, 0, 0, 0, 0));
    // Juxtaposition has the same precedence as '/': (kg/m) s.
    let (_, d) = parse_unit("kg/m s").unwrap();
    assert_eq!(
        d,
        Dimension::new(-1, 1, -1, 0, 0, 0, 0).mul(Dimension::TIME.powi(2))
    );
    assert_eq!(
        parse_unit("kg/(m s)").unwrap().1,
        Dimension::DYNAMIC_VISCOSITY
    );
}

#[test]
fn unit_round_trips() {
    use Dimension as D;
    let cases: &[(&str, f64, Dimension)] = &[
        ("m^3/(s Pa)", 1.0, D::HYD_CONDUCTANCE),
        ("m^3/(s*Pa)", 1.0, D::HYD_CONDUCTANCE),
        ("Pa s/m^3", 1.0, D::HYD_RESISTANCE),
        ("Pa s^2/m^3", 1.0, D::HYD_INERTANCE),
        ("m^3/Pa", 1.0, D::HYD_CAPACITANCE),
        ("L/min", 1e-3 / 60.0, D::VOLUME_FLOW),
        ("N s/m", 1.0, D::DAMPING),
        ("N m s", 1.0, D::ROT_DAMPING),
        ("kg m^2", 1.0, D::INERTIA),
        ("kg m/s", 1.0, D::MOMENTUM),
        ("N/m", 1.0, D::STIFFNESS),
        ("m^2/s", 1.0, D::KINEMATIC_VISCOSITY),
        ("Pa s", 1.0, D::DYNAMIC_VISCOSITY),
        ("kg/m^3", 1.0, D::DENSITY),
        ("A s", 1.0, D::CHARGE),
        ("C/V", 1.0, D::CAPACITANCE),
        ("V s/A", 1.0, D::INDUCTANCE),
        ("V/A", 1.0, D::RESISTANCE),
        ("W/A", 1.0, D::VOLTAGE),
        ("J/s", 1.0, D::POWER),
        ("N m", 1.0, D::ENERGY),
        ("N/m^2", 1.0, D::PRESSURE),
        ("kg m/s^2", 1.0, D::FORCE),
        ("m/s^2", 1.0, D::ACCELERATION),
        ("rad/s^2", 1.0, D::ANGULAR_ACCELERATION),
        ("1/s", 1.0, D::FREQUENCY),
        ("kg/s", 1.0, D::MASS_FLOW),
        ("V s", 1.0, D::MAGNETIC_FLUX),
        ("1", 1.0, D::NONE),
        ("rad", 1.0, D::ANGLE),
        ("rpm", 2.0 * PI / 60.0, D::ANGULAR_VELOCITY),
        ("cSt", 1e-6, D::KINEMATIC_VISCOSITY),
        ("((m))", 1.0, D::LENGTH),
    ];
    for &(s, f, d) in cases {
        let (gf, gd) = parse_unit(s).unwrap_or_else(|e| panic!("{s:?}: {e}"));
        assert!(close(gf, f, 1e-12), "{s:?}: factor {gf} expected {f}");
        assert_eq!(gd, d, "{s:?}: {gd} expected {d}");
    }
    // The SI form printed by Display parses back to the same dimension.
    for &(d, _) in KNOWN_DIMENSIONS {
        let text = d.to_string();
        assert_eq!(parse_unit(&text), Ok((1.0, d)), "{text}");
    }
}

#[test]
fn dimension_algebra_and_display() {
    use Dimension as D;
    assert_eq!(D::FORCE.div(D::AREA), D::PRESSURE);
    assert_eq!(D::FORCE / D::AREA, D::PRESSURE);
    assert_eq!(D::PRESSURE.mul(D::VOLUME_FLOW), D::POWER);
    assert_eq!(D::PRESSURE * D::VOLUME_FLOW, D::POWER);
    assert_eq!(D::VOLTAGE.mul(D::CURRENT), D::POWER);
    assert_eq!(D::FORCE.mul(D::VELOCITY), D::POWER);
    assert_eq!(D::TORQUE.mul(D::ANGULAR_VELOCITY), D::POWER);
    assert_eq!(D::VOLUME_FLOW.div(D::PRESSURE), D::HYD_CONDUCTANCE);
    assert_eq!(D::HYD_RESISTANCE.inv(), D::HYD_CONDUCTANCE);
    assert_eq!(D::LENGTH.powi(3), D::VOLUME);
    assert_eq!(D::TIME.powi(-1), D::FREQUENCY);
    assert_eq!(D::LENGTH.powi(0), D::NONE);
    assert_eq!(D::LENGTH.powi(1000).exps[0], i8::MAX);
    assert_eq!(D::LENGTH.powi(-1000).exps[0], i8::MIN);
    assert_eq!(D::ANGLE, D::NONE);
    assert!(D::NONE.is_dimensionless());
    assert!(!D::LENGTH.is_dimensionless());
    assert_eq!(D::default(), D::NONE);

    assert_eq!(D::PRESSURE.to_string(), "kg m^-1 s^-2");
    assert_eq!(D::NONE.to_string(), "1");
    assert_eq!(D::FREQUENCY.to_string(), "s^-1");
    assert_eq!(D::CAPACITANCE.to_string(), "kg^-1 m^-2 s^4 A^2");
    assert_eq!(D::new(0, 0, 0, 0, 1, -1, 1).to_string(), "K mol^-1 cd");

    assert_eq!(D::PRESSURE.describe(), "pressure (Pa)");
    assert_eq!(D::VOLUME_FLOW.describe(), "volume flow (m^3/s)");
    assert_eq!(D::new(-5, 1, 0, 0, 0, 0, 0).describe(), "kg m^-5");
    assert_eq!(D::NONE.describe(), "dimensionless (1)");
}

#[test]
fn known_dimensions_are_distinct() {
    for (i, (a, na)) in KNOWN_DIMENSIONS.iter().enumerate() {
        for (b, nb) in &KNOWN_DIMENSIONS[i + 1..] {
            assert_ne!(a, b, "{na} and {nb}");
        }
    }
}

#[test]
fn unit_table_is_unambiguous() {
    for (i, u) in UNITS.iter().enumerate() {
        // Names are unique.
        for v in &UNITS[i + 1..] {
            assert_ne!(u.name, v.name);
        }
        // No exact name is also prefix + prefixable unit.
        for &(p, _) in PREFIXES {
            if let Some(rest) = u.name.strip_prefix(p) {
                assert!(
                    !UNITS.iter().any(|v| v.prefixable && v.name == rest),
                    "{} is also {p} + {rest}",
                    u.name
                );
            }
        }
        assert!(!TEMPERATURE_OFFSETS.contains(&u.name));
    }
    // Every prefix + prefixable unit has exactly one decomposition.
    for u in UNITS.iter().filter(|u| u.prefixable) {
        for &(p, _) in PREFIXES {
            let name = format!("{p}{}", u.name);
            let splits = PREFIXES
                .iter()
                .filter(|(q, _)| {
                    name.strip_prefix(q)
                        .is_some_and(|rest| UNITS.iter().any(|v| v.prefixable && v.name == rest))
                })
                .count();
            assert_eq!(splits, 1, "{name} is ambiguous");
            assert!(lookup(&name).is_some(), "{name}");
        }
    }
}

#[test]
fn module_doc_table_lists_every_unit() {
    let src = include_str!("mod.rs");
    let doc_rows: Vec<&str> = src.lines().filter(|l| l.starts_with("//! | `")).collect();
    for u in UNITS {
        // Both omega code points are documented on the `Ohm` row.
        let doc_name = match u.name {
            "\u{2126}" | "\u{03A9}" => "Ohm",
            other => other,
        };
        let needle = format!("`{doc_name}`");
        let found = doc_rows.iter().any(|row| row.contains(&needle));
        assert!(found, "unit {} missing from the module doc table", u.name);
        let prefix_col = if u.prefixable { "| yes |" } else { "| no |" };
        assert!(
            doc_rows
                .iter()
                .any(|row| row.contains(&needle) && row.ends_with(prefix_col)),
            "unit {} has the wrong prefix column in the doc table",
            u.name
        );
    }
}

#[test]
fn error_cases_with_offsets() {
    use UnitError as E;
    assert_eq!(
        err("70 barr"),
        E::UnknownUnit {
            unit: "barr".into(),
            offset: 3
        }
    );
    assert_eq!(
        err("70 barr").to_string(),
        "unknown unit 'barr' at column 3"
    );
    assert_eq!(
        err("1 m/xyz"),
        E::UnknownUnit {
            unit: "xyz".into(),
            offset: 4
        }
    );
    assert_eq!(err("1 m;"), E::UnexpectedChar { ch: ';', offset: 3 });
    assert_eq!(err("1 m ;"), E::UnexpectedChar { ch: ';', offset: 4 });
    assert_eq!(err("1.2.3"), E::UnexpectedChar { ch: '.', offset: 3 });
    assert_eq!(err("1 m, 2 m"), E::UnexpectedChar { ch: ',', offset: 3 });
    assert_eq!(err(""), E::ExpectedNumber { offset: 0 });
    assert_eq!(err("").to_string(), "expected a number at column 0");
    assert_eq!(err("   "), E::ExpectedNumber { offset: 3 });
    assert_eq!(err("bar"), E::ExpectedNumber { offset: 0 });
    assert_eq!(err("  bar"), E::ExpectedNumber { offset: 2 });
    assert_eq!(err("-"), E::ExpectedNumber { offset: 0 });
    assert_eq!(err("- 5"), E::ExpectedNumber { offset: 0 });
    assert_eq!(err("."), E::ExpectedNumber { offset: 0 });
    assert_eq!(err("1e999"), E::NotFinite { offset: 0 });
    assert_eq!(err("1e999").to_string(), "value is not finite at column 0");
    assert_eq!(err("  -1e999 Pa"), E::NotFinite { offset: 2 });
    assert_eq!(err("1e300 GPa^3"), E::NotFinite { offset: 0 });
    assert_eq!(err("nan"), E::NotFinite { offset: 0 });
    assert_eq!(err("NaN m"), E::NotFinite { offset: 0 });
    assert_eq!(err("inf"), E::NotFinite { offset: 0 });
    assert_eq!(err("-inf"), E::NotFinite { offset: 0 });
    assert_eq!(err("+Infinity"), E::NotFinite { offset: 0 });
    assert_eq!(err("1 m^"), E::BadExponent { offset: 4 });
    assert_eq!(
        err("1 m^").to_string(),
        "exponent must be an integer at column 4"
    );
    assert_eq!(err("1 m^2.5"), E::BadExponent { offset: 4 });
    assert_eq!(err("1 m^x"), E::BadExponent { offset: 4 });
    assert_eq!(err("1 m^-"), E::BadExponent { offset: 4 });
    assert_eq!(err("1 m^200"), E::ExponentOutOfRange { offset: 4 });
    assert_eq!(
        err("1 m^99999999999999999999999"),
        E::ExponentOutOfRange { offset: 4 }
    );
    assert_eq!(err("1 (m^100)^100"), E::ExponentOutOfRange { offset: 9 });
    assert_eq!(err("1 m^100 m^100"), E::ExponentOutOfRange { offset: 8 });
    // Found by the fuzzer: Pa^64 has s^-128, which fits an i8 but cannot be written
    // back; dimension exponents stay within +-127 like written ones.
    assert_eq!(err("1Pa^64"), E::ExponentOutOfRange { offset: 3 });
    assert_eq!(err("1 s^-64 s^-64"), E::ExponentOutOfRange { offset: 8 });
    assert!(parse_quantity("1 s^-127").is_ok());
    assert!(parse_quantity("1 s^-64 s^-63").is_ok());
    assert_eq!(err("1 m^(2"), E::UnbalancedParen { offset: 4 });
    assert_eq!(err("1 (m"), E::UnbalancedParen { offset: 2 });
    assert_eq!(
        err("1 (m").to_string(),
        "unbalanced parenthesis at column 2"
    );
    assert_eq!(err("1 m)"), E::UnbalancedParen { offset: 3 });
    assert_eq!(err("1 )"), E::UnbalancedParen { offset: 2 });
    assert_eq!(err("1 (m))"), E::UnbalancedParen { offset: 5 });
    assert_eq!(err("1 ((m)"), E::UnbalancedParen { offset: 2 });
    assert_eq!(err("1 ()"), E::ExpectedUnit { offset: 3 });
    assert_eq!(err("1 m/"), E::ExpectedUnit { offset: 4 });
    assert_eq!(err("1 m*"), E::ExpectedUnit { offset: 4 });
    assert_eq!(err("1 m**2"), E::ExpectedUnit { offset: 4 });
    assert_eq!(err("1 /s"), E::ExpectedUnit { offset: 2 });
    assert_eq!(err("1 2 m"), E::NumberInUnit { offset: 2 });
    assert_eq!(err("1 m 2"), E::NumberInUnit { offset: 4 });
    assert_eq!(err("1 m^2^3"), E::UnexpectedChar { ch: '^', offset: 5 });
    assert_eq!(
        err("1 degC"),
        E::TemperatureOffset {
            unit: "degC".into(),
            offset: 2
        }
    );
    let msg = err("20 degC").to_string();
    assert!(msg.contains("'degC'") && msg.contains(" K"), "{msg}");
    assert!(matches!(
        err("20 degF"),
        E::TemperatureOffset { offset: 3, .. }
    ));
    assert!(matches!(
        err("20 °C"),
        E::TemperatureOffset { offset: 3, .. }
    ));
    assert!(matches!(
        err("20 ℃"),
        E::TemperatureOffset { offset: 3, .. }
    ));
    // Case sensitivity: "MM" is not a unit, "Mm" is the megametre.
    assert!(matches!(err("1 MM"), E::UnknownUnit { .. }));
    assert_eq!(parse_quantity("1 Mm").unwrap().value, 1e6);
    // Prefixes on non-prefixable units, and bare or doubled prefixes.
    assert!(matches!(err("1 kft"), E::UnknownUnit { .. }));
    assert!(matches!(err("1 mmin"), E::UnknownUnit { .. }));
    assert!(matches!(err("1 k"), E::UnknownUnit { .. }));
    assert!(matches!(err("1 da"), E::UnknownUnit { .. }));
    assert!(matches!(err("1 kkm"), E::UnknownUnit { .. }));
    assert!(matches!(err("1 d"), E::UnknownUnit { .. }));
    // Greek letters are names: offset is the byte offset.
    assert_eq!(
        err("1 µx"),
        E::UnknownUnit {
            unit: "µx".into(),
            offset: 2
        }
    );
    assert_eq!(err("1 µm !"), E::UnexpectedChar { ch: '!', offset: 6 });

    // parse_unit offsets are relative to the unit string.
    assert_eq!(
        parse_unit("L/mn"),
        Err(E::UnknownUnit {
            unit: "mn".into(),
            offset: 2
        })
    );
    assert_eq!(parse_unit(""), Err(E::ExpectedUnit { offset: 0 }));
    assert_eq!(parse_unit("  "), Err(E::ExpectedUnit { offset: 2 }));
    assert_eq!(parse_unit("2 m"), Err(E::NumberInUnit { offset: 0 }));
    assert_eq!(parse_unit("(Ym)^127"), Err(E::NotFinite { offset: 0 }));
    for e in [err("1 m;"), err("1 (m"), err("nan"), err("1 m^")] {
        let off = e.offset();
        assert!(e.to_string().contains(&format!("column {off}")), "{e}");
    }
}

#[test]
fn parse_expecting_checks_dimension() {
    assert_eq!(parse_expecting("70 bar", Dimension::PRESSURE), Ok(7e6));
    let e = parse_expecting("38 L/min", Dimension::PRESSURE).unwrap_err();
    assert_eq!(
        e.to_string(),
        "unit 'L/min' is volume flow (m^3/s), expected pressure (Pa)"
    );
    assert_eq!(e.offset(), 3);
    assert_eq!(
        e,
        UnitError::DimensionMismatch {
            unit: "L/min".into(),
            found: Dimension::VOLUME_FLOW,
            expected: Dimension::PRESSURE,
            offset: 3,
        }
    );
    let e = parse_expecting(" 1 kg m^-5 ", Dimension::DENSITY).unwrap_err();
    assert_eq!(
        e.to_string(),
        "unit 'kg m^-5' is kg m^-5, expected density (kg/m^3)"
    );
    let e = parse_expecting("0.3", Dimension::PRESSURE).unwrap_err();
    assert_eq!(
        e.to_string(),
        "value has no unit (dimensionless), expected pressure (Pa)"
    );
    assert_eq!(e.offset(), 3);
    assert_eq!(parse_expecting("0.3", Dimension::NONE), Ok(0.3));
    assert!(close(
        parse_expecting("90 deg", Dimension::ANGLE).unwrap(),
        PI / 2.0,
        1e-15
    ));
    // Syntax errors pass through unchanged.
    assert_eq!(
        parse_expecting("1 (m", Dimension::LENGTH),
        Err(UnitError::UnbalancedParen { offset: 2 })
    );
    assert_eq!("70 bar".parse::<Quantity>().unwrap().value, 7e6);
}

#[test]
fn nesting_depth_is_limited() {
    let ok = format!("1 {}m{}", "(".repeat(MAX_DEPTH), ")".repeat(MAX_DEPTH));
    assert_eq!(parse_quantity(&ok).unwrap().dim, Dimension::LENGTH);
    let deep = format!(
        "1 {}m{}",
        "(".repeat(MAX_DEPTH + 1),
        ")".repeat(MAX_DEPTH + 1)
    );
    assert_eq!(
        parse_quantity(&deep),
        Err(UnitError::TooDeep {
            offset: 2 + MAX_DEPTH
        })
    );
    let huge = format!("1 {}", "(".repeat(1_000_000));
    assert!(matches!(
        parse_quantity(&huge),
        Err(UnitError::TooDeep { .. })
    ));
}

/// Checks the no-panic contract and that offsets point into the string.
fn no_panic(s: &str) {
    let results = [
        parse_quantity(s).err(),
        parse_unit(s).err(),
        parse_expecting(s, Dimension::PRESSURE).err(),
    ];
    for e in results.into_iter().flatten() {
        let off = e.offset();
        assert!(off <= s.len(), "{s:?}: offset {off} > len {}", s.len());
        assert!(
            s.is_char_boundary(off),
            "{s:?}: offset {off} not on a char boundary"
        );
        let _ = e.to_string();
    }
    if let Ok(q) = parse_quantity(s) {
        assert!(q.value.is_finite(), "{s:?}");
    }
    if let Ok((f, _)) = parse_unit(s) {
        assert!(f.is_finite(), "{s:?}");
    }
}

#[test]
fn odd_inputs_do_not_panic() {
    let fixed = [
        "",
        " ",
        "\0",
        "\u{feff}1 m",
        "1\u{a0}m",
        "1 m\u{200b}",
        "١ m",
        "１ m",
        "1 ｍ",
        "𝟙 m",
        "1 🦀",
        "🦀",
        "1 m🦀",
        "1 é",
        "1 µ",
        "1 μ",
        "1 Ω Ω",
        "1 ⁻",
        "1 m⁻",
        "1 m⁻⁻1",
        "1 m²³⁴⁵⁶⁷⁸⁹⁰",
        "1 m¹²⁷",
        "1 m¹²⁸",
        "1 m⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹⁹",
        "1 °",
        "1 °°",
        "1 ^",
        "1 ^2",
        "1 m^^2",
        "1 m^(",
        "1 m^()",
        "1 m^(-)",
        "1 m^(--2)",
        "1 m^−2",
        "1 (",
        ")",
        "1 )(",
        "1 ()()",
        "1 (*)",
        "1 (/)",
        "1 */",
        "1 1",
        "1 1 1",
        "1 11",
        "1 1.",
        "1 .",
        "1 ..",
        "1e",
        "1e+",
        "1e-",
        "1ee5",
        "1e5e5",
        "1e-999999999999",
        "1e99999999999999999999",
        "0e999999",
        "-0 m",
        "++1",
        "+-1",
        "--1",
        ".e5",
        "e5",
        "0x10",
        "1_000",
        "1,5 m",
        "1 m/s/",
        "1 m//s",
        "1 (m/s",
        "1 m/(s",
        "1 (((m)))",
        "1 degC/s",
        "1 kdegC",
        "1 mdeg",
        "1 Ym^127",
        "1 ym^-127",
        "1 (Ym/m)^127",
        "1 (ym/m)^-127 (ym/m)^-127",
        "1 in^-127 in^-127",
        "0 in^-127 in^-127 in^-127",
        "1e-300 ym^-10",
        "1e308 Ym",
        "1 · m",
        "1 ··",
        "1 ⋅",
        "nanm",
        "infm",
        "1 nan",
        "1 inf",
        "NAN",
        "iNf",
        "-nan",
        "1\n m",
        "1\r\nm\r\n",
        "1 m\t/\ts",
    ];
    for s in fixed {
        no_panic(s);
    }
    // Long inputs.
    no_panic(&"m*".repeat(50_000));
    no_panic(&format!("1 {}m", "m*".repeat(50_000)));
    no_panic(&format!("1 {}m", "m/".repeat(200)));
    no_panic(&format!("1 {}", "(m)".repeat(10_000)));
    no_panic(&format!("1 {}", ")".repeat(10_000)));
    no_panic(&"9".repeat(10_000));
    no_panic(&format!("0.{}1 m", "0".repeat(10_000)));
    no_panic(&format!("1 {}", "k".repeat(10_000)));
    no_panic(&"(".repeat(100_000));
    no_panic(&format!("1 {}m{}", "(".repeat(63), ")".repeat(10)));
    no_panic(&format!("1 {}m^2)^2", "(".repeat(60)));

    // Random strings from an alphabet of interesting pieces (deterministic LCG).
    let pieces = [
        "1", "0", "9", ".", "e", "E", "-", "+", " ", "m", "k", "g", "s", "Pa", "bar", "L", "min",
        "/", "*", "·", "^", "(", ")", "²", "⁻", "³", "µ", "Ω", "°", "C", "deg", "in", "da", "h",
        "nan", "\u{0}", "🦀", "é", "\t", "1e308", "127", "-127", "Y", "y",
    ];
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut next = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) as usize
    };
    for _ in 0..20_000 {
        let len = next() % 12;
        let s: String = (0..len).map(|_| pieces[next() % pieces.len()]).collect();
        no_panic(&s);
        no_panic(&format!("1 {s}"));
    }
}
