//! Explanations and printouts of a [`System`]: where a non-finite value comes from,
//! the state equations as text and LaTeX.

use super::*;

impl System {
    /// Why the right-hand side is non-finite at `(t, x)`: the first symbol (bond effort or
    /// flow, stored quantity, signal) whose value is NaN or infinite although every input
    /// of its law is finite names the element that produced it; the message gives the
    /// value and its inputs' values (states, bond variables, parameters, `t`). `None`
    /// when every law is finite there (or only a nonlinear loop's unknowns are not).
    /// `index` is the state whose derivative the solver found non-finite.
    pub fn explain_non_finite(&self, t: f64, x: &[f64], index: usize) -> Option<String> {
        let val = |e: E| -> f64 {
            self.pool.eval(e, &|v| match v {
                Var::Time => t,
                Var::State(i) => x.get(i as usize).copied().unwrap_or(f64::NAN),
                Var::Param(i) => self.params.get(i as usize).copied().unwrap_or(f64::NAN),
                Var::Input(_) => 0.0,
                Var::Unknown(_) | Var::Loop(_) => f64::NAN,
            })
        };
        let uses_loops = |e: E| self.pool.depends_on(e, |v| matches!(v, Var::Loop(_)));
        let _ = index;
        for d in &self.diag {
            if uses_loops(d.value) {
                continue;
            }
            let v = val(d.value);
            if v.is_finite() {
                continue;
            }
            let mut ins: Vec<String> = Vec::new();
            let mut all_finite = true;
            for (name, e) in &d.inputs {
                let iv = val(*e);
                all_finite &= iv.is_finite();
                ins.push(format!("{name} = {}", fmt_value(iv)));
            }
            if !all_finite {
                continue;
            }
            for &p in &d.params {
                let name = self
                    .param_names
                    .get(p as usize)
                    .cloned()
                    .unwrap_or_default();
                let pv = self.params.get(p as usize).copied().unwrap_or(f64::NAN);
                ins.push(format!("{name} = {}", fmt_value(pv)));
            }
            let how = if d.eliminated {
                " (in derivative causality: eliminated by solving the storage equations)"
            } else {
                ""
            };
            let from = if ins.is_empty() {
                String::new()
            } else {
                format!(" from {}", ins.join(", "))
            };
            return Some(format!(
                "the law of {}{how} gave {} = {}{from}",
                d.owner,
                d.name,
                fmt_value(v)
            ));
        }
        None
    }

    /// The state equations as text, one per line (`d(x)/dt = ...`), then the outputs.
    pub fn equations_text(&self) -> String {
        let mut s = String::new();
        for (i, f) in self.rhs.iter().enumerate() {
            s.push_str(&format!(
                "d({})/dt = {}\n",
                self.state_names[i],
                to_text(&self.pool, *f)
            ));
        }
        if !self.outputs.is_empty() {
            s.push('\n');
            for (name, e) in self.output_names.iter().zip(&self.outputs) {
                s.push_str(&format!("{name} = {}\n", to_text(&self.pool, *e)));
            }
        }
        s
    }

    /// The state equations as a LaTeX `align` environment.
    pub fn equations_latex(&self) -> String {
        let mut s = String::from("\\begin{align}\n");
        let n = self.rhs.len();
        for (i, f) in self.rhs.iter().enumerate() {
            let name = latex_name(&self.state_names[i]);
            s.push_str(&format!(
                "  \\frac{{d{}}}{{dt}} &= {}{}\n",
                name,
                to_latex(&self.pool, *f),
                if i + 1 < n { " \\\\" } else { "" }
            ));
        }
        s.push_str("\\end{align}\n");
        s
    }
}

/// A value for messages: shortest round-trip text, in exponent form when very large or
/// small.
fn fmt_value(v: f64) -> String {
    crate::solve::fmt_time(v)
}

fn latex_name(s: &str) -> String {
    let esc = s.replace('_', "\\_");
    format!("\\mathrm{{{esc}}}")
}

impl CausalReport {
    /// The report as `powerbond causality` prints it: a table of bonds (power direction,
    /// the end with the causal stroke, who sets the effort), the storage elements in
    /// integral and derivative causality, the resistors with a free choice and the
    /// algebraic loops; with `steps`, the assignment procedure step by step. Names are
    /// as written in the model (a terminal front-end escapes control characters).
    pub fn text(&self, steps: bool) -> String {
        let r = self;
        let mut s = String::new();
        let w1 = r
            .strokes
            .iter()
            .map(|x| x.bond.len())
            .max()
            .unwrap_or(4)
            .max(4);
        let w2 = r
            .strokes
            .iter()
            .map(|x| x.from.len() + x.to.len() + 4)
            .max()
            .unwrap_or(4)
            .max(4);
        s.push_str(&format!(
            "{:w1$}  {:w2$}  {}\n",
            "bond", "power", "causal stroke at (effort set by)"
        ));
        for x in &r.strokes {
            s.push_str(&format!(
                "{:w1$}  {:w2$}  {} (effort from {})\n",
                x.bond,
                format!("{} -> {}", x.from, x.to),
                x.stroke_at,
                x.effort_by
            ));
        }
        s.push('\n');
        s.push_str(&format!("integral causality: {}\n", list(&r.integral)));
        s.push_str(&format!("derivative causality: {}\n", list(&r.derivative)));
        s.push_str(&format!("R with a free choice: {}\n", list(&r.arbitrary)));
        let loops: Vec<String> = r
            .loops
            .iter()
            .map(|l| {
                format!(
                    "{} [{}; unknowns {}]",
                    l.elements.join(", "),
                    if l.derivative {
                        "derivative causality, eliminated"
                    } else if l.newton {
                        "nonlinear algebraic loop, solved by Newton"
                    } else {
                        "algebraic loop, solved exactly"
                    },
                    l.unknowns.join(", ")
                )
            })
            .collect();
        s.push_str(&format!("loops: {}\n", list(&loops)));
        if steps {
            s.push_str("\nprocedure:\n");
            for st in &r.steps {
                s.push_str(&format!("  {st}\n"));
            }
        }
        s
    }
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "none".into()
    } else {
        v.join(", ")
    }
}
