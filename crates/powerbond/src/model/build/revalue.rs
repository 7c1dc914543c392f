//! New values for some parameters of a built model, without building it again: what a
//! sweep run does when it changes only parameters that change no structure.
//!
//! The build of a model reads parameter values in three places only: the parameters'
//! own values (a number, a quantity, or an expression of other parameters, then every
//! value finite), the declared ranges of submodel parameters, and the checks on
//! parameter-only expressions of the elements and blocks (a positive capacitance, a
//! non-zero ratio, a limiter's min below its max: [`ValueCheck`]). The build records the
//! last two ([`super::build_checked`]); [`Revalue::apply`] evaluates the derived
//! parameters again in dependency order (the same operations as the build, so the same
//! bits) and replays the checks. When one would fail it changes nothing and says so: the
//! caller then builds the model to get the build's own message and place.

use super::ctx::ValueCheck;
use crate::expr::{Pool, Var};
use crate::graph::Model;

/// The derived parameters of a built model in dependency order and the checks its build
/// made on parameter values.
#[derive(Clone, Debug)]
pub(crate) struct Revalue {
    /// Indices of the derived parameters, each after the parameters it uses.
    order: Vec<usize>,
    checks: Vec<ValueCheck>,
}

impl Revalue {
    /// For `model` as built with `checks` ([`super::build_checked`]).
    pub(crate) fn new(model: &Model, checks: Vec<ValueCheck>) -> Revalue {
        let n = model.params.len();
        let deps: Vec<Vec<usize>> = model
            .params
            .iter()
            .map(|p| match p.derived {
                Some(e) => model
                    .pool
                    .vars_of(&[e])
                    .into_iter()
                    .filter_map(|v| match v {
                        Var::Param(j) => Some(j as usize),
                        _ => None,
                    })
                    .collect(),
                None => Vec::new(),
            })
            .collect();
        // depth-first, with an explicit stack (chains may be long); the build has
        // already refused cycles
        let mut state = vec![0u8; n];
        let mut order = Vec::new();
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for root in 0..n {
            if state[root] != 0 {
                continue;
            }
            state[root] = 1;
            stack.push((root, 0));
            while let Some(top) = stack.last_mut() {
                let (i, k) = *top;
                if let Some(&j) = deps[i].get(k) {
                    top.1 += 1;
                    if state[j] == 0 {
                        state[j] = 1;
                        stack.push((j, 0));
                    }
                } else {
                    stack.pop();
                    state[i] = 2;
                    if model.params[i].derived.is_some() {
                        order.push(i);
                    }
                }
            }
        }
        Revalue { order, checks }
    }

    /// Give the parameters `set` (index, value) their values in `model`, evaluate the
    /// derived ones again and replay the build's checks. Returns false, with `model`
    /// unchanged, when a value is not finite or a check fails: the build would refuse
    /// these values (build the model to get its message).
    pub(crate) fn apply(&self, model: &mut Model, set: &[(usize, f64)]) -> bool {
        let mut vals: Vec<f64> = model.params.iter().map(|p| p.value).collect();
        for &(i, v) in set {
            match vals.get_mut(i) {
                Some(x) if model.params[i].derived.is_none() => *x = v,
                _ => return false,
            }
        }
        for &i in &self.order {
            if let Some(e) = model.params[i].derived {
                vals[i] = model.pool.eval(e, &|v| match v {
                    Var::Param(j) => vals[j as usize],
                    _ => f64::NAN,
                });
            }
        }
        if vals.iter().any(|v| !v.is_finite())
            || self.checks.iter().any(|c| c.fails(&model.pool, &vals))
        {
            return false;
        }
        for (p, v) in model.params.iter_mut().zip(vals) {
            p.value = v;
        }
        true
    }
}

/// The value the build gives a parameter written as `text` (a `--set` value) when that
/// is a number or a quantity with a unit ("550", "-1.5e-3", "550 kg"), as
/// [`super::ctx::Ctx::text_value`] reads it; None for anything else (an expression of
/// names, a bad text), which only a build reads.
pub(crate) fn literal_value(text: &str) -> Option<f64> {
    let mut pool = Pool::default();
    // Every name resolves here, so that a text that fails to parse fails whatever the
    // model's names are (then it is read as a quantity, as the build does); a text
    // with a name in it is not a literal.
    let mut named = false;
    let mut resolve = |p: &mut Pool, _name: &str| {
        named = true;
        Some(p.time())
    };
    match crate::expr::parse::parse(&mut pool, text, &mut resolve) {
        Ok(e) if !named => pool.as_const(e),
        Ok(_) => None,
        Err(_) => crate::units::parse_quantity(text.trim())
            .ok()
            .map(|q| q.value),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model with a derived parameter, a positive capacitance and a ratio: new values
    /// through [`Revalue::apply`] give the values and the verdict of a build with the
    /// values as `--set`.
    #[test]
    fn apply_equals_a_build() {
        let text = r#"
[model]
name = "m"
[parameters]
a = "2 Pa*s/m^3"
c = "0.5 m^3/Pa"
n = 3
tau = "a * c / n"
k = "tau - 1"
[elements]
S = { type = "Sf", flow = "1 m^3/s" }
J = { type = "0" }
C = { type = "C", C = "c * n" }
R = { type = "R", R = "a" }
[bonds]
b0 = "S -> J"
b1 = "J -> C"
b2 = "J -> R"
[outputs]
p = "C.e"
[simulation]
t_end = 1.0
"#;
        let spec = crate::model::read_model_str("m.toml", text).unwrap();
        let (base, checks) = super::super::build_checked(&spec).unwrap();
        let rv = Revalue::new(&base, checks);
        let idx = |m: &Model, n: &str| m.params.iter().position(|p| p.name == n).unwrap();
        let cases: &[(&str, &str)] = &[
            ("c", "0.25 m^3/Pa"),
            ("c", "700 dm^3/Pa"),
            ("n", "7"),
            ("n", "-1.5e-3"),
            ("c", "-0.5 m^3/Pa"),
            ("a", "-2 Pa*s/m^3"),
            ("a", "0 Pa*s/m^3"),
            ("n", "0"),
        ];
        for (name, value) in cases {
            let mut s = spec.clone();
            s.set(name, value);
            let built = crate::model::build(&s);
            let mut m = base.clone();
            let v = literal_value(value).unwrap();
            let ok = rv.apply(&mut m, &[(idx(&base, name), v)]);
            match built {
                Ok(b) => {
                    assert!(ok, "{name} = {value}: the build accepts it");
                    for (p, q) in m.params.iter().zip(&b.params) {
                        assert_eq!(p.value.to_bits(), q.value.to_bits(), "{}", p.name);
                    }
                }
                Err(e) => {
                    assert!(!ok, "{name} = {value}: the build refuses it ({e})");
                    for (p, q) in m.params.iter().zip(&base.params) {
                        assert_eq!(p.value.to_bits(), q.value.to_bits(), "unchanged");
                    }
                }
            }
        }
        // tau = 2 * 0.5 / 3, k = tau - 1: the arithmetic of the build
        let t = base.params[idx(&base, "tau")].value;
        assert_eq!(t, 2.0 * 0.5 / 3.0);
        assert_eq!(base.params[idx(&base, "k")].value, t - 1.0);
    }

    #[test]
    fn literals() {
        assert_eq!(literal_value("550"), Some(550.0));
        assert_eq!(literal_value("-1.5e-3"), Some(-1.5e-3));
        assert_eq!(literal_value("210 bar"), Some(210e5));
        assert_eq!(literal_value("2*x"), None);
        assert_eq!(literal_value("5 furlongs"), None);
    }
}
