//! The references: the hand-written ODE, the external CVODE and scipy runs, and the solver sweep.

use super::*;

/// The hand-written simplified shaker behind powerbond's `OdeSystem` trait.
pub(crate) struct HandOde {
    pub(crate) p: Params,
    pub(crate) pattern: Vec<(usize, usize)>,
}

impl HandOde {
    pub(crate) fn new(p: Params) -> Self {
        HandOde {
            p,
            pattern: shaker_ode::jacobian_pattern(),
        }
    }
}

pub(crate) fn state(x: &[f64]) -> [f64; N] {
    let mut s = [0.0; N];
    s.copy_from_slice(&x[..N]);
    s
}

impl OdeSystem for HandOde {
    fn n_states(&self) -> usize {
        N
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(&self.p.rhs(t, &state(x)));
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.pattern.clone()
    }
    fn jacobian(&self, t: f64, x: &[f64], values: &mut [f64]) {
        let j = self.p.jacobian(t, &state(x));
        for (v, &(r, c)) in values.iter_mut().zip(&self.pattern) {
            *v = j[r][c];
        }
    }
}

/// Largest relative difference between the analytic Jacobian and forward differences
/// along a few states of a trajectory (a check of the transcription). Forward, because
/// the analytic Jacobian is one-sided at the kinks (the valve at `x_v = 0`, where the
/// trajectory starts).
pub(crate) fn jacobian_check(p: &Params, states: &[Vec<f64>]) -> (f64, String) {
    let mut worst: (f64, String) = (0.0, String::new());
    let pat = shaker_ode::jacobian_pattern();
    for (k, x) in states.iter().enumerate().step_by(states.len().max(10) / 10) {
        let t = k as f64 * 1e-3 + 1e-4;
        let s = state(x);
        let j = p.jacobian(t, &s);
        for c in 0..N {
            let h = 1e-7 * s[c].abs().max(1e-6);
            let mut sp = s;
            sp[c] += h;
            let (fp, f0) = (p.rhs(t, &sp), p.rhs(t, &s));
            for r in 0..N {
                let fd = (fp[r] - f0[r]) / h;
                let scale = fd.abs().max(j[r][c].abs()).max(1e-3);
                let d = (fd - j[r][c]).abs() / scale;
                if d > 1e-8 && !pat.contains(&(r, c)) {
                    return (f64::INFINITY, format!("({r}, {c}) outside the pattern"));
                }
                if d > worst.0 {
                    worst = (
                        d,
                        format!(
                            "at ({r}, {c}), t = {t}: analytic {:e}, differences {fd:e}",
                            j[r][c]
                        ),
                    );
                }
            }
        }
    }
    worst
}

/// What the external harnesses print: `key value` lines.
pub(crate) struct External {
    pub(crate) seconds: f64,
    pub(crate) fields: Vec<(String, String)>,
}

impl External {
    pub(crate) fn get(&self, k: &str) -> Option<&str> {
        self.fields
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    pub(crate) fn num(&self, k: &str) -> Option<f64> {
        self.get(k).and_then(|v| v.parse().ok())
    }
}

pub(crate) fn run_external(cmd: &mut Command) -> Result<External, String> {
    let out = cmd
        .output()
        .map_err(|e| format!("cannot start {cmd:?}: {e} (run bench/setup.sh)"))?;
    if !out.status.success() {
        return Err(format!(
            "{cmd:?} failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let fields: Vec<(String, String)> = text
        .lines()
        .filter_map(|l| l.split_once(' '))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect();
    let ext = External {
        seconds: 0.0,
        fields,
    };
    let seconds = ext
        .num("median_seconds")
        .ok_or_else(|| format!("{cmd:?}: no median_seconds in its output:\n{text}"))?;
    Ok(External { seconds, ..ext })
}

/// Final (x, v, p_A, p_B, x_v) from an external harness.
pub(crate) fn ext_final(e: &External) -> Option<[f64; 5]> {
    Some([
        e.num("final_x")?,
        e.num("final_v")?,
        e.num("final_pA")?,
        e.num("final_pB")?,
        e.num("final_xv")?,
    ])
}

/// Final (x, v, p_A, p_B, x_v) of a powerbond run.
pub(crate) fn sim_final(r: &SimResult) -> Option<[f64; 5]> {
    Some([
        r.last("x")?,
        r.last("v")?,
        r.last("p_A")?,
        r.last("p_B")?,
        r.last("x_v")?,
    ])
}

pub(crate) fn diff_text(a: &[f64; 5], b: &[f64; 5]) -> (String, bool) {
    let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| (a - b).abs()).collect();
    // bounds of tests/shaker_reference.rs: 0.05 mm, 0.1 mm/s, 0.05 MPa, 1e-4
    let ok = d[0] < 0.05e-3 && d[1] < 1e-4 && d[2] < 0.05e6 && d[3] < 0.05e6 && d[4] < 1e-4;
    (
        format!(
            "|dx| {:.1e} m, |dv| {:.1e} m/s, |dp_A| {:.1e} Pa, |dp_B| {:.1e} Pa, |dx_v| {:.1e}",
            d[0], d[1], d[2], d[3], d[4]
        ),
        ok,
    )
}

pub(crate) fn hand_final(sol: &powerbond::solve::Solution) -> Option<[f64; 5]> {
    let x = sol.x.last()?;
    Some([x[X], x[V], x[PA], x[PB], x[XV]])
}

pub(crate) const SOLVERS: [(&str, Method); 5] = [
    ("auto", Method::Auto),
    ("bdf", Method::Bdf),
    ("esdirk34", Method::Esdirk),
    ("trbdf2", Method::TrBdf2),
    ("tsit45", Method::Explicit),
];

/// What one run of a benchmark gives the solver sweep: its error, its work, the method used.
pub(crate) type RunOutcome = (Option<String>, SolverStats, Method);

/// Median time of each solver on one benchmark (None: failed or over the time limit).
pub(crate) fn solver_sweep(
    name: &str,
    reps: usize,
    limit: Duration,
    run: &dyn Fn(&SolverOptions) -> RunOutcome,
    base: &SolverOptions,
    table: &mut Table,
) {
    let mut times: Vec<(&str, Option<f64>)> = Vec::new();
    let mut auto_pick = String::new();
    for (sname, m) in SOLVERS {
        let opts = SolverOptions {
            method: m,
            wall_clock_limit: Some(limit),
            ..base.clone()
        };
        // one run first: a failing or very slow solver is not repeated
        let (first, (err, stats, used)) = timed(1, || run(&opts));
        let t = if err.is_some() {
            None
        } else if first > 2.0 {
            Some(first)
        } else {
            Some(timed(reps, || run(&opts)).0)
        };
        if m == Method::Auto {
            auto_pick = used.to_string();
        }
        println!(
            "    {name} --solver {sname}: {} ({}){}",
            t.map_or("-".into(), ms),
            stats,
            err.map_or(String::new(), |e| format!(" FAILED: {e}"))
        );
        times.push((sname, t));
    }
    let best = times
        .iter()
        .skip(1)
        .filter_map(|(n, t)| t.map(|t| (*n, t)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let auto = times[0].1;
    match (auto, best) {
        (Some(a), Some((bn, b))) => {
            let r = a / b;
            table.add(
                &format!("auto / best solver: {name}"),
                format!("{r:.2} (auto = {auto_pick} {}, best {bn} {})", ms(a), ms(b)),
                "<= 1.5",
                pass(r <= 1.5),
            );
        }
        _ => table.add(
            &format!("auto / best solver: {name}"),
            "auto or every solver failed".into(),
            "<= 1.5",
            "FAIL",
        ),
    }
}
