//! Expansions shared by the translation and rotation components (the same bond graphs
//! in two domains).

use crate::components::parts::{check_order, check_signs, input_q};
use crate::components::Expansion;
use crate::spec::ModelError;

/// A node of the domain: a 1-junction.
fn node(ex: &mut Expansion<'_>, local: &str, domain: &str) {
    ex.element(local, "1", &[("domain", domain.into())]);
}

/// Two ports `a`, `b` (1-junctions) with a 0-junction `Z` between them whose flow is
/// the relative velocity `v_a - v_b` (bonds a -> Z -> b).
fn two_port(ex: &mut Expansion<'_>, domain: &str) {
    node(ex, "a", domain);
    node(ex, "b", domain);
    ex.element("Z", "0", &[("domain", domain.into())]);
    ex.bond("a", "Z");
    ex.bond("Z", "b");
    ex.port("a", "a");
    ex.port("b", "b");
}

/// Inertia (mass or rotor) with optional end stops on its position.
/// Parameters: `m` (the inertia), `x0`, `v0`, `x_min`, `x_max`, `k_stop`, `c_stop`.
pub(super) fn inertia(ex: &mut Expansion<'_>, domain: &str, m: &str) -> Result<(), ModelError> {
    check_signs(ex, &[m], &["k_stop", "c_stop"])?;
    check_order(ex, "x_min", "x_max")?;
    node(ex, "J", domain);
    ex.element("M", "I", &[("I", ex.p(m)), ("f0", ex.p("v0"))]);
    ex.bond("J", "M");
    let (lo, hi, k, c) = (ex.p("x_min"), ex.p("x_max"), ex.p("k_stop"), ex.p("c_stop"));
    ex.element(
        "Stop",
        "C",
        &[
            (
                "effort",
                format!("{k} * (max(q - {hi}, 0) + min(q - {lo}, 0))"),
            ),
            ("q0", ex.p("x0")),
        ],
    );
    ex.bond("J", "Stop");
    let x = ex.q("Stop.q");
    ex.element(
        "Dstop",
        "R",
        &[(
            "effort",
            format!("if({x} > {hi}, {c} * f, if({x} < {lo}, {c} * f, 0))"),
        )],
    );
    ex.bond("J", "Dstop");
    ex.port("a", "J");
    ex.port("b", "J");
    ex.output("x", &x);
    let v = ex.q("M.f");
    ex.output("v", &v);
    let f = format!("{} + {}", ex.q("Stop.e"), ex.q("Dstop.e"));
    ex.output("F_stop", &f);
    Ok(())
}

/// Linear spring between `a` and `b`: `F = k (s0 + integral(v_a - v_b))`.
pub(super) fn spring(ex: &mut Expansion<'_>, domain: &str) -> Result<(), ModelError> {
    check_signs(ex, &["k"], &[])?;
    two_port(ex, domain);
    ex.element(
        "C",
        "C",
        &[("C", format!("1 / {}", ex.p("k"))), ("q0", ex.p("s0"))],
    );
    ex.bond("Z", "C");
    let s = ex.q("C.q");
    ex.output("s", &s);
    let f = ex.q("C.e");
    ex.output("F", &f);
    Ok(())
}

/// Linear damper between `a` and `b`: `F = b (v_a - v_b)`.
pub(super) fn damper(ex: &mut Expansion<'_>, domain: &str) -> Result<(), ModelError> {
    check_signs(ex, &[], &["b"])?;
    two_port(ex, domain);
    ex.element("R", "R", &[("R", ex.p("b"))]);
    ex.bond("Z", "R");
    let f = ex.q("R.e");
    ex.output("F", &f);
    let v = ex.q("R.f");
    ex.output("v_rel", &v);
    Ok(())
}

/// Regularised Coulomb-Stribeck-viscous friction between `a` and `b`.
pub(super) fn friction(ex: &mut Expansion<'_>, domain: &str) -> Result<(), ModelError> {
    check_signs(ex, &["v_reg", "v_s"], &["F_c", "F_s", "b"])?;
    two_port(ex, domain);
    let law = format!(
        "({fc} + ({fs} - {fc}) * exp(-(f / {vs})^2)) * tanh(f / {vr}) + {b} * f",
        fc = ex.p("F_c"),
        fs = ex.p("F_s"),
        vs = ex.p("v_s"),
        vr = ex.p("v_reg"),
        b = ex.p("b")
    );
    ex.element("R", "R", &[("effort", law)]);
    ex.bond("Z", "R");
    let f = ex.q("R.e");
    ex.output("F", &f);
    let v = ex.q("R.f");
    ex.output("v_rel", &v);
    Ok(())
}

/// One-sided or two-sided hard stop on a node: a penalty spring-damper beyond the
/// stop positions.
pub(super) fn hard_stop(ex: &mut Expansion<'_>, domain: &str) -> Result<(), ModelError> {
    check_signs(ex, &[], &["k_stop", "c_stop"])?;
    check_order(ex, "x_min", "x_max")?;
    node(ex, "J", domain);
    let (lo, hi, k, c) = (ex.p("x_min"), ex.p("x_max"), ex.p("k_stop"), ex.p("c_stop"));
    ex.element(
        "Stop",
        "C",
        &[
            (
                "effort",
                format!("{k} * (max(q - {hi}, 0) + min(q - {lo}, 0))"),
            ),
            ("q0", ex.p("x0")),
        ],
    );
    ex.bond("J", "Stop");
    let x = ex.q("Stop.q");
    ex.element(
        "Dstop",
        "R",
        &[(
            "effort",
            format!("if({x} > {hi}, {c} * f, if({x} < {lo}, {c} * f, 0))"),
        )],
    );
    ex.bond("J", "Dstop");
    ex.port("a", "J");
    ex.output("x", &x);
    let f = format!("{} + {}", ex.q("Stop.e"), ex.q("Dstop.e"));
    ex.output("F", &f);
    Ok(())
}

/// Backlash between `a` and `b`: a stiff contact spring-damper acting only beyond the
/// half-gap (a dead-zone spring). The damping is part of the C's effort law (it may use
/// the flow `f` of its bond, the relative velocity), so no resistor sits in a loop
/// whose law vanishes inside the play.
pub(super) fn backlash(ex: &mut Expansion<'_>, domain: &str) -> Result<(), ModelError> {
    check_signs(ex, &["k"], &["gap", "c"])?;
    two_port(ex, domain);
    let g = format!("(0.5 * {})", ex.p("gap"));
    ex.element(
        "C",
        "C",
        &[
            (
                "effort",
                format!(
                    "{k} * (q - clamp(q, -{g}, {g})) + if(q > {g}, {c} * f, if(q < -{g}, {c} * f, 0))",
                    k = ex.p("k"),
                    c = ex.p("c")
                ),
            ),
            ("q0", ex.p("s0")),
        ],
    );
    ex.bond("Z", "C");
    let s = ex.q("C.q");
    ex.output("s", &s);
    let f = ex.q("C.e");
    ex.output("F", &f);
    Ok(())
}

/// Effort source on a node: `S -> J`, the port is `J`.
pub(super) fn effort_source(
    ex: &mut Expansion<'_>,
    domain: &str,
    input: &str,
) -> Result<(), ModelError> {
    let e = input_q(ex, input)?;
    ex.element("S", "MSe", &[("effort", e), ("domain", domain.into())]);
    node(ex, "J", domain);
    ex.bond("S", "J");
    ex.port("a", "J");
    let v = ex.q("J.f");
    ex.output("v", &v);
    Ok(())
}

/// Flow source on a node: `S -> J`, the port is `J`.
pub(super) fn flow_source(
    ex: &mut Expansion<'_>,
    domain: &str,
    input: &str,
) -> Result<(), ModelError> {
    let f = input_q(ex, input)?;
    ex.element("S", "MSf", &[("flow", f), ("domain", domain.into())]);
    node(ex, "J", domain);
    ex.bond("S", "J");
    ex.port("a", "J");
    let e = ex.q("S.e");
    ex.output("F", &e);
    Ok(())
}

/// A transformer between two nodes `a` (p1) and `b` (p2): `f_b = n f_a`, `e_a = n e_b`.
pub(super) fn transformer(
    ex: &mut Expansion<'_>,
    d1: &str,
    d2: &str,
    ratio: &str,
) -> Result<(), ModelError> {
    node(ex, "A", d1);
    node(ex, "B", d2);
    ex.element(
        "T",
        "TF",
        &[
            ("ratio", ratio.to_string()),
            ("domain1", d1.into()),
            ("domain2", d2.into()),
        ],
    );
    ex.bond("A", "T.p1");
    ex.bond("T.p2", "B");
    ex.port("a", "A");
    ex.port("b", "B");
    Ok(())
}
