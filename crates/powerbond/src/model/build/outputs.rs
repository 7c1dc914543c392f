//! Outputs, monitors and the per-state tolerances: the last stage, once every name of
//! the model exists.

use super::ctx::{err, Ctx};
use crate::graph::{Domain, Loc, Monitor, Output};
use crate::spec::{ErrorKind, ModelError, ModelSpec, Spanned, Value};

/// The named outputs and the monitors (guard rails declared by components) as
/// expressions; every state named in `[simulation.nominal]` must be a state of the model.
pub(super) fn outputs(
    ctx: &mut Ctx,
    spec: &ModelSpec,
    floc: &dyn Fn(&Loc) -> Loc,
) -> Result<(), ModelError> {
    // ---- outputs (names seen so far in a set: a scan of the earlier outputs per output
    // made this quadratic in their number)
    let mut seen: std::collections::HashSet<String> =
        ctx.model.outputs.iter().map(|x| x.name.clone()).collect();
    for o in &spec.outputs {
        let mut v = o.value.clone();
        v.loc = floc(&v.loc);
        let e = ctx.expr(&v, &[], None, &format!("output '{}'", o.name))?;
        if o.name == "time" {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&o.loc),
                "the output name 'time' is taken by the time column; choose another name",
            ));
        }
        if !seen.insert(o.name.clone()) {
            return Err(err(
                ErrorKind::Duplicate,
                &floc(&o.loc),
                format!("the output '{}' is declared twice", o.name),
            ));
        }
        ctx.model.outputs.push(Output {
            name: o.name.clone(),
            expr: e,
            loc: floc(&o.loc),
        });
    }
    // ---- monitors (guard rails declared by components)
    for m in &spec.monitors {
        let loc = floc(&m.loc);
        let side = |s: &str| Spanned {
            value: Value::Text(s.to_string()),
            loc: loc.clone(),
        };
        let what = format!("monitor '{}'", m.name);
        let quantity = ctx.expr(&side(&m.quantity), &[], None, &what)?;
        let limit = ctx.expr(&side(&m.limit), &[], None, &what)?;
        ctx.model.monitors.push(Monitor {
            name: m.name.clone(),
            quantity,
            kind: m.kind,
            limit,
            message: m.message.clone(),
        });
    }
    // ---- [simulation.nominal]: every state name must name a state of the model
    let model = &ctx.model;
    let state_names: Vec<&str> = model
        .elements
        .iter()
        .filter_map(|e| e.stored)
        .chain(model.block_states.iter().map(|b| b.sym))
        .map(|s| model.symbols[s as usize].name.as_str())
        .collect();
    let state_set: std::collections::HashSet<&str> = state_names.iter().copied().collect();
    for (name, _, loc) in &model.sim.nominal.states {
        if !state_set.contains(name.as_str()) {
            let mut close: Vec<&str> = state_names
                .iter()
                .copied()
                .filter(|s| s.split('.').next() == name.split('.').next())
                .collect();
            if close.is_empty() {
                close = state_names.to_vec();
            }
            close.truncate(8);
            return Err(err(
                ErrorKind::UnknownName,
                &floc(loc),
                format!(
                    "[simulation.nominal]: '{name}' is neither a domain ({}) nor a state of the model (states such as {})",
                    Domain::NAMES[..4].join(", "),
                    close.join(", ")
                ),
            ));
        }
    }
    Ok(())
}
