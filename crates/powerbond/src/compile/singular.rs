//! Algebraic loops that have no regular solution at the initial point (issue #20 item 8):
//! a loop whose equations are singular there (a linear loop whose determinant vanishes
//! at the parameter values, a Newton loop whose Jacobian is singular or that finds no
//! solution) would make the first evaluation NaN; [`check_initial`] makes it an error
//! of the compilation, naming the loop's elements, instead of NaN at t = 0.

use super::{CompileError, System};

/// Evaluate the right-hand side of `sys` at its initial point (`t0`, the initial
/// states). When an algebraic loop fails there, or a value on a loop is not finite
/// while every state is, the loop is singular at the initial point: an error naming
/// its elements and unknowns, with what went wrong.
pub(crate) fn check_initial(
    sys: &System,
    model: &crate::graph::Model,
    t0: f64,
) -> Result<(), CompileError> {
    let loops: Vec<&super::LoopInfo> = sys.report.loops.iter().filter(|l| !l.derivative).collect();
    if loops.is_empty() {
        return Ok(());
    }
    let x0 = sys.x0();
    if x0.iter().any(|v| !v.is_finite()) {
        return Ok(()); // reported elsewhere (NonFiniteInitial)
    }
    let mut dx = vec![0.0; x0.len()];
    sys.rhs(t0, x0, &mut dx);
    let singular = |l: &super::LoopInfo, detail: String| CompileError::SingularLoopAt {
        elements: l.elements.clone(),
        unknowns: l.unknowns.clone(),
        t: t0,
        detail,
        loc: super::error::decl_loc(model, &l.elements),
    };
    if let Some((_, msg)) = sys.loop_failure() {
        // the Newton loop named in the message, or the first Newton loop
        let l = loops
            .iter()
            .find(|l| l.newton && l.elements.iter().all(|e| msg.contains(e.as_str())))
            .or_else(|| loops.iter().find(|l| l.newton))
            .unwrap_or(&loops[0]);
        return Err(singular(l, msg));
    }
    let Some(bad) = dx.iter().position(|v| !v.is_finite()) else {
        return Ok(());
    };
    let why = sys.explain_non_finite(t0, x0, bad);
    // A non-finite value made by a loop's own law: the loop is singular there.
    let quoted = |e: &str| format!("'{e}'");
    let culprit = loops.iter().find(|l| match &why {
        Some(w) => l
            .elements
            .iter()
            .chain(&l.unknowns)
            .any(|e| w.contains(&quoted(e)) || w.contains(e.as_str())),
        None => true,
    });
    match culprit {
        Some(l) => Err(singular(
            l,
            why.unwrap_or_else(|| {
                format!(
                    "the derivative of the state {} is not finite",
                    sys.state_names().get(bad).map_or("?", String::as_str)
                )
            }),
        )),
        None => Ok(()),
    }
}
