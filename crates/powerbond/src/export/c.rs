//! The C back end: a compiled [`System`] as portable C99 (libm only).
//!
//! [`generate`] writes a header `PREFIX.h` and a source `PREFIX.c` where `PREFIX` is the
//! model's name made a C identifier. The code has:
//! - a model struct `PREFIX_model` with the parameters `p` (SI values), the parameter-only
//!   sub-expressions `c` (computed once per parameter set by `PREFIX_update`, the
//!   *prologue*, which also computes the derived parameters, the initial state `x0` and the
//!   instants of time events), and the warm start `z` of the nonlinear loops;
//! - `PREFIX_rhs`, `PREFIX_outputs`, `PREFIX_roots` (switching functions), the exact
//!   Jacobian at its structural non-zeros `PREFIX_jacobian` (pattern `PREFIX_jac_row`,
//!   `PREFIX_jac_col`), dense `PREFIX_jacobian_dense` and the directional derivative
//!   `PREFIX_directional`; each solves the nonlinear algebraic loops first (damped Newton,
//!   the algorithm and tolerances of the native solver) and returns 0, or -1 when a loop
//!   did not converge (the results are then NaN);
//! - fixed-step integrators `PREFIX_step_rk4` and `PREFIX_step_euler_implicit` (linearly
//!   implicit Euler with the exact Jacobian), each advancing one step of `h` seconds.
//!
//! Every parameter-free sub-expression used more than once is a named temporary; states,
//! parameters and loop unknowns are local constants named after the model's names
//! (`x_C1_q`, `p_R`). The same system gives the same bytes.

use super::emit::{body, lit, Leaves};
use super::{c_comment, c_string, ExportError};
use crate::compile::System;
use crate::expr::{FxHashMap, FxHashSet, Node, Pool, Var, E};
use crate::graph::Model;
use std::fmt::Write as _;

/// The generated C code of one model.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CCode {
    /// The C identifier prefixing every public symbol (`PREFIX_rhs`, ...), from the model
    /// name.
    pub prefix: String,
    /// The header `PREFIX.h`.
    pub header: String,
    /// The source `PREFIX.c`.
    pub source: String,
    /// Sizes of the generated model.
    pub sizes: CSizes,
}

/// Sizes of a generated model (the `PREFIX_N_*` macros of the header).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CSizes {
    /// States.
    pub states: usize,
    /// Parameters.
    pub params: usize,
    /// Outputs.
    pub outputs: usize,
    /// Switching functions (event indicators).
    pub roots: usize,
    /// Structural non-zeros of the Jacobian.
    pub jac: usize,
    /// Unknowns of the nonlinear algebraic loops.
    pub loops: usize,
    /// Time events (source switching instants).
    pub time_events: usize,
}

/// A C identifier from a name: letters, digits and `_` kept, everything else `_`.
pub fn c_ident(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// Identifiers `prefix + c_ident(name)`, made unique by a numeric suffix.
fn idents(prefix: &str, names: &[String], taken: &mut FxHashSet<String>) -> Vec<String> {
    names
        .iter()
        .map(|n| {
            let base = format!("{prefix}{}", c_ident(n).trim_start_matches('_'));
            let mut id = base.clone();
            let mut k = 2;
            while !taken.insert(id.clone()) {
                id = format!("{base}_{k}");
                k += 1;
            }
            id
        })
        .collect()
}

/// One array length: C99 has no empty arrays.
fn len1(n: usize) -> usize {
    n.max(1)
}

/// Refuse what the C back end cannot export, naming the feature and the place.
fn check_exportable(model: &Model, sys: &System) -> Result<(), ExportError> {
    let v = sys.export_view();
    let place = format!("model '{}'", model.name);
    if v.energy {
        return Err(ExportError::Unsupported {
            feature: "energy columns (compile without energy)".into(),
            place,
        });
    }
    if v.inputs {
        return Err(ExportError::Unsupported {
            feature: "linearisation inputs".into(),
            place,
        });
    }
    let all: Vec<E> = v
        .rhs
        .iter()
        .chain(v.outputs)
        .chain(v.roots)
        .chain(v.loop_residuals)
        .chain(v.initial)
        .chain(v.time_events)
        .chain(v.derived.iter().flatten())
        .copied()
        .collect();
    for var in v.pool.vars_of(&all) {
        if let Var::Input(_) | Var::Unknown(_) = var {
            return Err(ExportError::Unsupported {
                feature: format!("the external input '{}'", v.pool.var_name(var)),
                place,
            });
        }
    }
    Ok(())
}

/// Generate the C code of a compiled system (compiled without energy columns).
pub fn generate(model: &Model, sys: &System) -> Result<CCode, ExportError> {
    check_exportable(model, sys)?;
    let v = sys.export_view();
    let mut pool: Pool = v.pool.clone();
    let n = v.state_names.len();
    let np = v.param_names.len();
    let m = v.loop_residuals.len();
    let prefix = {
        let p = c_ident(&model.name);
        if p.starts_with('_') {
            format!("model{p}")
        } else {
            p
        }
    };
    let pf = &prefix;

    // ---- the expressions: Jacobian entries over the pattern, loop derivatives
    let mut by_col: FxHashMap<usize, Vec<E>> = FxHashMap::default();
    let zero = pool.c(0.0);
    let mut jac = Vec::with_capacity(v.jac_pattern.len());
    for &(i, j) in v.jac_pattern {
        let col = by_col
            .entry(j)
            .or_insert_with(|| pool.diff_many(v.rhs, Var::State(j as u32)));
        jac.push(col[i]);
    }
    let mut res_z = Vec::with_capacity(m * m);
    let mut res_x_pat = Vec::new();
    let mut res_x = Vec::new();
    let mut rhs_z_pat = Vec::new();
    let mut rhs_z = Vec::new();
    if m > 0 {
        let by_z: Vec<Vec<E>> = (0..m)
            .map(|k| pool.diff_many(v.loop_residuals, Var::Loop(k as u32)))
            .collect();
        for i in 0..m {
            for col in &by_z {
                res_z.push(col[i]);
            }
        }
        for (i, &r) in v.loop_residuals.iter().enumerate() {
            for j in pool.state_deps(r) {
                let d = pool.diff(r, Var::State(j));
                if !pool.is_const(d, 0.0) {
                    res_x_pat.push((i, j as usize));
                    res_x.push(d);
                }
            }
        }
        for (i, &f) in v.rhs.iter().enumerate() {
            let ks: Vec<u32> = pool
                .vars_of(&[f])
                .into_iter()
                .filter_map(|w| match w {
                    Var::Loop(k) => Some(k),
                    _ => None,
                })
                .collect();
            for k in ks {
                let d = pool.diff(f, Var::Loop(k));
                if !pool.is_const(d, 0.0) {
                    rhs_z_pat.push((i, k as usize));
                    rhs_z.push(d);
                }
            }
        }
    }
    let _ = zero;

    // ---- names
    let mut taken: FxHashSet<String> = FxHashSet::default();
    for reserved in ["t", "x", "m", "z", "dx", "y", "g", "jac"] {
        taken.insert(reserved.into());
    }
    let state_id = idents("x_", v.state_names, &mut taken);
    let param_id = idents("p_", v.param_names, &mut taken);
    let loop_names: Vec<String> = (0..m).map(|k| pool.var_name(Var::Loop(k as u32))).collect();
    let loop_id = idents("z_", &loop_names, &mut taken);

    // ---- the cache: maximal parameter-only sub-expressions of the per-call functions
    let dynamic_roots: Vec<E> = v
        .rhs
        .iter()
        .chain(&jac)
        .chain(v.outputs)
        .chain(v.roots)
        .chain(v.loop_residuals)
        .chain(&res_z)
        .chain(&res_x)
        .chain(&rhs_z)
        .copied()
        .collect();
    let order = pool.reachable(&dynamic_roots);
    let mut is_static: FxHashMap<E, bool> = FxHashMap::default();
    for &e in &order {
        let s = match pool.node(e) {
            Node::Const(_) => true,
            Node::Var(Var::Param(_)) => true,
            Node::Var(_) => false,
            _ => pool.children(e).as_slice().iter().all(|c| is_static[c]),
        };
        is_static.insert(e, s);
    }
    let cacheable = |e: E| is_static[&e] && !matches!(pool.node(e), Node::Const(_) | Node::Var(_));
    let mut cached: Vec<E> = Vec::new();
    {
        let mut mark: FxHashSet<E> = FxHashSet::default();
        for &e in &order {
            if is_static[&e] {
                continue;
            }
            for &c in pool.children(e).as_slice() {
                if cacheable(c) && mark.insert(c) {
                    cached.push(c);
                }
            }
        }
        for &r in &dynamic_roots {
            if cacheable(r) && mark.insert(r) {
                cached.push(r);
            }
        }
    }
    cached.sort_unstable();
    let cache: FxHashMap<E, usize> = cached.iter().enumerate().map(|(k, &e)| (e, k)).collect();
    let no_cache: FxHashMap<E, usize> = FxHashMap::default();
    let lv = Leaves {
        state: &state_id,
        param: &param_id,
        loops: &loop_id,
        cache: &cache,
        params_live: false,
    };
    let mut tables: FxHashSet<u32> = FxHashSet::default();
    let mut gen = |roots: &[E], dest: &dyn Fn(usize) -> String, lv: &Leaves<'_>| -> String {
        let d: Vec<String> = (0..roots.len()).map(dest).collect();
        let b = body(&pool, lv, roots, &d);
        tables.extend(b.tables);
        b.text
    };

    // ---- prologue: derived parameters (dependency order), cache, x0, time events
    let mut derived_order: Vec<usize> = Vec::new();
    {
        let mut done = vec![false; np];
        for (i, d) in v.derived.iter().enumerate() {
            if d.is_none() {
                done[i] = true;
            }
        }
        for _ in 0..np {
            let mut progressed = false;
            for i in 0..np {
                if done[i] {
                    continue;
                }
                let Some(e) = v.derived[i] else { continue };
                let ready = pool.vars_of(&[e]).iter().all(|w| match *w {
                    Var::Param(j) => done[j as usize] || j as usize == i,
                    _ => true,
                });
                if ready {
                    done[i] = true;
                    derived_order.push(i);
                    progressed = true;
                }
            }
            if !progressed {
                break;
            }
        }
        // (the reader rejected cycles; anything left is computed last, in index order)
        derived_order.extend((0..np).filter(|&i| !done[i]));
    }
    let live = Leaves {
        state: &state_id,
        param: &param_id,
        loops: &loop_id,
        cache: &no_cache,
        params_live: true,
    };
    let mut prologue = String::new();
    for &i in &derived_order {
        let Some(e) = v.derived[i] else { continue };
        let _ = writeln!(
            prologue,
            "  if (!m->fixed[{i}]) {{ /* {} */",
            c_comment(&v.param_names[i])
        );
        let b = gen(&[e], &|_| format!("m->p[{i}]"), &live);
        for line in b.lines() {
            let _ = writeln!(prologue, "  {line}");
        }
        prologue.push_str("  }\n");
    }
    let pro_roots: Vec<E> = cached
        .iter()
        .chain(v.initial)
        .chain(v.time_events)
        .copied()
        .collect();
    let nc = cached.len();
    let ni = v.initial.len();
    let pro_dest = |k: usize| {
        if k < nc {
            format!("m->c[{k}]")
        } else if k < nc + ni {
            format!("m->x0[{}]", k - nc)
        } else {
            format!("m->time_events[{}]", k - nc - ni)
        }
    };
    let pro_leaves = Leaves {
        state: &state_id,
        param: &param_id,
        loops: &loop_id,
        cache: &no_cache,
        params_live: false,
    };
    let pro_body = gen(&pro_roots, &pro_dest, &pro_leaves);

    let rhs_body = gen(v.rhs, &|i| format!("dx[{i}]"), &lv);
    let out_body = gen(v.outputs, &|i| format!("y[{i}]"), &lv);
    let roots_body = gen(v.roots, &|i| format!("g[{i}]"), &lv);
    let jac_body = gen(&jac, &|i| format!("jac[{i}]"), &lv);
    let res_body = gen(v.loop_residuals, &|i| format!("r[{i}]"), &lv);
    let res_z_body = gen(&res_z, &|i| format!("a[{i}]"), &lv);
    let res_x_body = gen(&res_x, &|i| format!("a[{i}]"), &lv);
    let rhs_z_body = gen(&rhs_z, &|i| format!("a[{i}]"), &lv);

    let sizes = CSizes {
        states: n,
        params: np,
        outputs: v.outputs.len(),
        roots: v.roots.len(),
        jac: jac.len(),
        loops: m,
        time_events: v.time_events.len(),
    };
    let header = header_text(pf, model, sys, &sizes, nc);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "/* {pf}.c: the bond-graph model '{}' as C99 code, generated by powerbond {}.\n * Generated code: edit the model and export again. */",
        c_comment(&model.name),
        env!("CARGO_PKG_VERSION")
    );
    s.push_str(&format!(
        "#include \"{pf}.h\"\n#include <math.h>\n#include <string.h>\n\n"
    ));
    s.push_str(HELPERS);
    // tables
    let mut tabs: Vec<u32> = tables.into_iter().collect();
    tabs.sort_unstable();
    for t in tabs {
        let tab = pool.table(t);
        let k = tab.x.len().min(tab.y.len());
        let join = |v: &[f64]| {
            v[..k]
                .iter()
                .map(|&a| lit(a))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            s,
            "static const double tab{t}_x[{}] = {{{}}};\nstatic const double tab{t}_y[{}] = {{{}}};",
            len1(k),
            if k == 0 { "0.0".into() } else { join(&tab.x) },
            len1(k),
            if k == 0 { "0.0".into() } else { join(&tab.y) },
        );
    }
    s.push('\n');
    // names, defaults, pattern
    let strs = |v: &[String]| {
        if v.is_empty() {
            "\"\"".to_string()
        } else {
            v.iter()
                .map(|n| c_string(n))
                .collect::<Vec<_>>()
                .join(",\n  ")
        }
    };
    let ints = |v: &[usize]| {
        if v.is_empty() {
            "0".to_string()
        } else {
            v.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let _ = writeln!(
        s,
        "const char *const {pf}_state_names[{}] = {{\n  {}\n}};",
        len1(n),
        strs(v.state_names)
    );
    let _ = writeln!(
        s,
        "const char *const {pf}_param_names[{}] = {{\n  {}\n}};",
        len1(np),
        strs(v.param_names)
    );
    let _ = writeln!(
        s,
        "const char *const {pf}_output_names[{}] = {{\n  {}\n}};",
        len1(v.outputs.len()),
        strs(v.output_names)
    );
    let defaults: Vec<String> = v
        .params
        .iter()
        .zip(v.param_names)
        .map(|(&x, name)| format!("{} /* {} */", lit(x), c_comment(name)))
        .collect();
    let _ = writeln!(
        s,
        "const double {pf}_param_defaults[{}] = {{\n  {}\n}};",
        len1(np),
        if defaults.is_empty() {
            "0.0".into()
        } else {
            defaults.join(",\n  ")
        }
    );
    let derived_flags: Vec<usize> = v.derived.iter().map(|d| d.is_some() as usize).collect();
    let _ = writeln!(
        s,
        "const int {pf}_param_is_derived[{}] = {{{}}};",
        len1(np),
        ints(&derived_flags)
    );
    let rows: Vec<usize> = v.jac_pattern.iter().map(|&(i, _)| i).collect();
    let cols: Vec<usize> = v.jac_pattern.iter().map(|&(_, j)| j).collect();
    let _ = writeln!(
        s,
        "const int {pf}_jac_row[{}] = {{{}}};",
        len1(rows.len()),
        ints(&rows)
    );
    let _ = writeln!(
        s,
        "const int {pf}_jac_col[{}] = {{{}}};\n",
        len1(cols.len()),
        ints(&cols)
    );

    // prologue
    let _ = writeln!(
        s,
        "void {pf}_update({pf}_model *m)\n{{\n{prologue}  {{\n{}  }}\n}}\n",
        indent(&pro_body)
    );
    let _ = writeln!(
        s,
        "void {pf}_init({pf}_model *m)\n{{\n  memset(m, 0, sizeof *m);\n  memcpy(m->p, {pf}_param_defaults, sizeof m->p);\n  {pf}_update(m);\n}}\n"
    );
    let _ = writeln!(
        s,
        "int {pf}_set_param({pf}_model *m, int i, double value)\n{{\n  if (i < 0 || i >= {pf}_N_PARAMS) return -1;\n  m->p[i] = value;\n  m->fixed[i] = 1; /* an explicit value overrides a formula */\n  {pf}_update(m);\n  return 0;\n}}\n"
    );
    // internal evaluators
    let fun = |name: &str, args: &str, b: &str| -> String {
        let out = args.rsplit('*').next().unwrap_or("");
        format!(
            "static void {pf}_{name}(const {pf}_model *m, double t, const double *x, const double *z{args})\n{{\n  (void)m; (void)t; (void)x; (void)z; (void){out};\n{b}}}\n\n"
        )
    };
    s.push_str(&fun("eval_rhs", ", double *dx", &rhs_body));
    s.push_str(&fun("eval_outputs", ", double *y", &out_body));
    s.push_str(&fun("eval_roots", ", double *g", &roots_body));
    s.push_str(&fun("eval_jac", ", double *jac", &jac_body));
    if m > 0 {
        s.push_str(&fun("res", ", double *r", &res_body));
        s.push_str(&fun("res_z", ", double *a", &res_z_body));
        s.push_str(&fun("res_x", ", double *a", &res_x_body));
        s.push_str(&fun("rhs_z", ", double *a", &rhs_z_body));
        s.push_str(&newton_text(
            pf,
            m,
            &res_x_pat,
            &rhs_z_pat,
            v.jac_pattern,
            v.loop_elements,
        ));
    } else {
        let _ = writeln!(
            s,
            "int {pf}_solve_loops({pf}_model *m, double t, const double *x)\n{{\n  (void)m; (void)t; (void)x;\n  return 0;\n}}\n\nstatic void {pf}_chain_rule({pf}_model *m, double t, const double *x, double *jac)\n{{\n  (void)m; (void)t; (void)x; (void)jac;\n}}\n"
        );
    }
    s.push_str(&public_text(pf));
    s.push_str(&steppers_text(pf));
    Ok(CCode {
        prefix: prefix.clone(),
        header,
        source: s,
        sizes,
    })
}

fn indent(b: &str) -> String {
    b.lines().map(|l| format!("  {l}\n")).collect()
}

fn header_text(pf: &str, model: &Model, sys: &System, z: &CSizes, nc: usize) -> String {
    let up = pf.to_ascii_uppercase();
    let v = sys.export_view();
    let mut h = String::new();
    let _ = writeln!(
        h,
        "/* {pf}.h: the bond-graph model '{}' as C99 code, generated by powerbond {}.\n *\n * States (x, in this order):",
        c_comment(&model.name),
        env!("CARGO_PKG_VERSION")
    );
    for (i, s) in v.state_names.iter().enumerate() {
        let _ = writeln!(h, " *   x[{i}] {}", c_comment(s));
    }
    let _ = writeln!(h, " * Parameters (p, SI values):");
    for (i, p) in model.params.iter().enumerate() {
        let unit = p
            .unit
            .as_deref()
            .map(|u| format!(" [given in {u}]"))
            .unwrap_or_default();
        let _ = writeln!(
            h,
            " *   p[{i}] {} = {}{}{}{}",
            c_comment(&p.name),
            lit(v.params.get(i).copied().unwrap_or(p.value)),
            unit,
            if p.derived.is_some() {
                " (derived)"
            } else {
                ""
            },
            if p.description.is_empty() {
                String::new()
            } else {
                format!(": {}", c_comment(&p.description))
            }
        );
    }
    let _ = writeln!(h, " * Outputs (y):");
    for (i, o) in v.output_names.iter().enumerate() {
        let unit = sys
            .output_units()
            .get(i)
            .map(|u| u.symbol().to_string())
            .unwrap_or_default();
        let _ = writeln!(h, " *   y[{i}] {} ({})", c_comment(o), c_comment(&unit));
    }
    h.push_str(" */\n");
    let _ = writeln!(h, "#ifndef {up}_H\n#define {up}_H\n");
    for (k, val) in [
        ("STATES", z.states),
        ("PARAMS", z.params),
        ("OUTPUTS", z.outputs),
        ("ROOTS", z.roots),
        ("JAC", z.jac),
        ("LOOPS", z.loops),
        ("TIME_EVENTS", z.time_events),
    ] {
        let _ = writeln!(h, "#define {pf}_N_{k} {val}");
    }
    let _ = writeln!(
        h,
        "\n/* One instance of the model: its parameters and what the prologue computed. */\ntypedef struct {{\n  double p[{}];          /* parameters (SI) */\n  unsigned char fixed[{}]; /* 1: a derived parameter set explicitly */\n  double c[{}];          /* parameter-only sub-expressions ({pf}_update) */\n  double x0[{}];         /* initial state */\n  double time_events[{}]; /* instants where a source switches (s; may lie outside the run) */\n  double z[{}];          /* nonlinear-loop unknowns (warm start) */\n}} {pf}_model;\n",
        len1(z.params),
        len1(z.params),
        len1(nc),
        len1(z.states),
        len1(z.time_events),
        len1(z.loops)
    );
    let decls = format!(
        "extern const char *const {pf}_state_names[];
extern const char *const {pf}_param_names[];
extern const char *const {pf}_output_names[];
extern const double {pf}_param_defaults[];
extern const int {pf}_param_is_derived[];
/* Jacobian pattern: entry k is d dx[row[k]] / d x[col[k]] (sorted by column, then row) */
extern const int {pf}_jac_row[];
extern const int {pf}_jac_col[];

/* Default parameters, then the prologue. */
void {pf}_init({pf}_model *m);
/* Derived parameters, parameter-only sub-expressions, x0 and time events from m->p. */
void {pf}_update({pf}_model *m);
/* Set parameter i (SI) and run the prologue; -1 for a bad index. */
int {pf}_set_param({pf}_model *m, int i, double value);
/* The functions below return 0, or -1 when a nonlinear loop did not converge (NaN results). */
int {pf}_solve_loops({pf}_model *m, double t, const double *x);
int {pf}_rhs({pf}_model *m, double t, const double *x, double *dx);
int {pf}_outputs({pf}_model *m, double t, const double *x, double *y);
int {pf}_roots({pf}_model *m, double t, const double *x, double *g);
/* Jacobian values at the pattern's entries ({pf}_N_JAC values). */
int {pf}_jacobian({pf}_model *m, double t, const double *x, double *jac);
/* Dense Jacobian, row-major, N_STATES x N_STATES. */
int {pf}_jacobian_dense({pf}_model *m, double t, const double *x, double *J);
/* Directional derivative J v. */
int {pf}_directional({pf}_model *m, double t, const double *x, const double *v, double *jv);
/* One fixed step of h seconds from (t, x), x updated in place: classical RK4 and
 * linearly implicit Euler (I - h J) k = f, x += h k; -2 for a singular matrix. */
int {pf}_step_rk4({pf}_model *m, double t, double *x, double h);
int {pf}_step_euler_implicit({pf}_model *m, double t, double *x, double h);

#endif
"
    );
    h.push_str(&decls);
    h
}

const HELPERS: &str = "static inline double pb_sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }
static inline double pb_step(double x) { return x >= 0.0 ? 1.0 : 0.0; }
static inline double pb_clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }
static inline double pb_sroot(double a, double d) { return a == 0.0 ? 0.0 : a / sqrt(sqrt(a * a + d * d)); }
/* Piecewise-linear interpolation, constant beyond the end points. */
static inline double pb_table(const double *xs, const double *ys, int n, double v)
{
  int lo, hi;
  if (n == 0) return 0.0;
  if (v != v) return v;
  if (v <= xs[0]) return ys[0];
  if (v >= xs[n - 1]) return ys[n - 1];
  lo = 0; hi = n; /* first index with xs[k] > v */
  while (lo < hi) { int mid = lo + (hi - lo) / 2; if (xs[mid] <= v) lo = mid + 1; else hi = mid; }
  if (lo < 1) lo = 1;
  if (lo > n - 1) lo = n - 1;
  return ys[lo - 1] + (ys[lo] - ys[lo - 1]) * (v - xs[lo - 1]) / (xs[lo] - xs[lo - 1]);
}
/* LU with partial pivoting in place (row-major n x n); 0 when singular. */
static inline int pb_lu_factor(double *a, int *piv, int n)
{
  int i, j, k;
  for (k = 0; k < n; k++) {
    int p = k;
    double best = fabs(a[k * n + k]), d;
    for (i = k + 1; i < n; i++) if (fabs(a[i * n + k]) > best) { best = fabs(a[i * n + k]); p = i; }
    if (best == 0.0 || !(best - best == 0.0)) return 0;
    piv[k] = p;
    if (p != k) for (j = 0; j < n; j++) { double s = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = s; }
    d = a[k * n + k];
    for (i = k + 1; i < n; i++) {
      double f = a[i * n + k] / d;
      a[i * n + k] = f;
      for (j = k + 1; j < n; j++) a[i * n + j] -= f * a[k * n + j];
    }
  }
  return 1;
}
static inline void pb_lu_apply(const double *lu, const int *piv, double *b, int n)
{
  int i, j, k;
  for (k = 0; k < n; k++) { double s = b[k]; b[k] = b[piv[k]]; b[piv[k]] = s; }
  for (i = 0; i < n; i++) for (j = 0; j < i; j++) b[i] -= lu[i * n + j] * b[j];
  for (i = n - 1; i >= 0; i--) {
    for (j = i + 1; j < n; j++) b[i] -= lu[i * n + j] * b[j];
    b[i] /= lu[i * n + i];
  }
}
static inline int pb_finite(double v) { return v - v == 0.0; }

";

/// The Newton iteration of the nonlinear loops and the chain rule of the Jacobian (the
/// algorithm and tolerances of `compile/newton.rs`).
fn newton_text(
    pf: &str,
    m: usize,
    res_x_pat: &[(usize, usize)],
    rhs_z_pat: &[(usize, usize)],
    jac_pattern: &[(usize, usize)],
    elements: &[String],
) -> String {
    let mut cols: Vec<usize> = res_x_pat.iter().map(|&(_, j)| j).collect();
    cols.sort_unstable();
    cols.dedup();
    let ncol = cols.len();
    let nrx = res_x_pat.len();
    let nfz = rhs_z_pat.len();
    let join = |v: Vec<String>| {
        if v.is_empty() {
            "0".to_string()
        } else {
            v.join(", ")
        }
    };
    // zx[i * ncol + c] = -rx[k] for res_x entry k = (i, cols[c])
    let rx_to_zx = join(
        res_x_pat
            .iter()
            .map(|&(i, j)| (i * ncol + cols.binary_search(&j).unwrap_or(0)).to_string())
            .collect(),
    );
    let fz_row = join(rhs_z_pat.iter().map(|&(i, _)| i.to_string()).collect());
    let fz_z = join(rhs_z_pat.iter().map(|&(_, k)| k.to_string()).collect());
    // position of (row, cols[c]) in the Jacobian values, per fz entry and column
    let mut pos = Vec::new();
    for &(i, _) in rhs_z_pat {
        for &j in &cols {
            let p = jac_pattern
                .binary_search_by_key(&(j, i), |&(r, c)| (c, r))
                .map(|p| p as i64)
                .unwrap_or(-1);
            pos.push(p.to_string());
        }
    }
    let pos = join(pos);
    format!(
        "/* Nonlinear algebraic loops through {els}: damped Newton with backtracking on the
 * residual norm from the last solution (at most 60 iterations, relative step 1e-12). */
static const int {pf}_rx_to_zx[{nrx1}] = {{{rx_to_zx}}};
static const int {pf}_fz_row[{nfz1}] = {{{fz_row}}};
static const int {pf}_fz_z[{nfz1}] = {{{fz_z}}};
static const int {pf}_chain_pos[{npos1}] = {{{pos}}};

int {pf}_solve_loops({pf}_model *m, double t, const double *x)
{{
  double z[{m}], r[{m}], jz[{mm}], dz[{m}], trial[{m}], rt[{m}];
  int piv[{m}], i, iter, ok = 0;
  for (i = 0; i < {m}; i++) z[i] = m->z[i];
  for (i = 0; i < {m}; i++) if (!pb_finite(z[i])) {{ for (i = 0; i < {m}; i++) z[i] = 0.0; break; }}
  for (iter = 0; iter < 60; iter++) {{
    double r0 = 0.0, lambda = 1.0, step = 0.0;
    int accepted = 0, bt, finite = 1, allzero = 1;
    {pf}_res(m, t, x, z, r);
    for (i = 0; i < {m}; i++) if (!pb_finite(r[i])) finite = 0;
    if (!finite) break;
    {pf}_res_z(m, t, x, z, jz);
    for (i = 0; i < {m}; i++) dz[i] = r[i];
    if (!pb_lu_factor(jz, piv, {m})) break;
    pb_lu_apply(jz, piv, dz, {m});
    for (i = 0; i < {m}; i++) r0 += r[i] * r[i];
    for (bt = 0; bt < 20; bt++) {{
      double r1 = 0.0;
      for (i = 0; i < {m}; i++) trial[i] = z[i] - lambda * dz[i];
      {pf}_res(m, t, x, trial, rt);
      for (i = 0; i < {m}; i++) r1 += rt[i] * rt[i];
      if (pb_finite(r1) && (r1 <= r0 * (1.0 - 1e-4 * lambda) || r1 == 0.0)) {{ accepted = 1; break; }}
      lambda *= 0.5;
    }}
    if (!accepted) {{
      /* the residual is as small as rounding allows? */
      ok = 1;
      for (i = 0; i < {m}; i++) if (!(fabs(r[i]) <= 1e-9 * (1.0 + fabs(z[i])))) ok = 0;
      break;
    }}
    for (i = 0; i < {m}; i++) {{
      double s = fabs(lambda * dz[i]) / (1e-300 + fmax(fabs(z[i]), fabs(trial[i])));
      step = fmax(step, s);
    }}
    for (i = 0; i < {m}; i++) {{ z[i] = trial[i]; if (rt[i] != 0.0) allzero = 0; }}
    if (step < 1e-12 || allzero) {{ ok = 1; break; }}
  }}
  for (i = 0; i < {m}; i++) m->z[i] = z[i];
  return ok ? 0 : -1;
}}

/* Adds F_z Z_x to the Jacobian values, Z_x = -R_z^-1 R_x (at the solved loop unknowns). */
static void {pf}_chain_rule({pf}_model *m, double t, const double *x, double *jac)
{{
  double rx[{nrx1}], jz[{mm}], zx[{nzx1}], col[{m}], fz[{nfz1}];
  int piv[{m}], i, k, c;
  {pf}_res_x(m, t, x, m->z, rx);
  {pf}_res_z(m, t, x, m->z, jz);
  for (i = 0; i < {nzx}; i++) zx[i] = 0.0;
  for (k = 0; k < {nrx}; k++) zx[{pf}_rx_to_zx[k]] = -rx[k];
  if (!pb_lu_factor(jz, piv, {m})) return;
  for (c = 0; c < {ncol}; c++) {{
    for (i = 0; i < {m}; i++) col[i] = zx[i * {ncol} + c];
    pb_lu_apply(jz, piv, col, {m});
    for (i = 0; i < {m}; i++) zx[i * {ncol} + c] = col[i];
  }}
  {pf}_rhs_z(m, t, x, m->z, fz);
  for (k = 0; k < {nfz}; k++)
    for (c = 0; c < {ncol}; c++) {{
      double v = fz[k] * zx[{pf}_fz_z[k] * {ncol} + c];
      int p = {pf}_chain_pos[k * {ncol} + c];
      if (v != 0.0 && p >= 0) jac[p] += v;
    }}
  (void){pf}_fz_row;
}}

",
        els = c_comment(&elements.join(", ")),
        nrx1 = len1(nrx),
        nfz1 = len1(nfz),
        npos1 = len1(nfz * ncol),
        mm = m * m,
        nzx = m * ncol,
        nzx1 = len1(m * ncol),
    )
}

fn public_text(pf: &str) -> String {
    format!(
        "static void {pf}_fill_nan(double *v, int n) {{ int i; for (i = 0; i < n; i++) v[i] = NAN; }}

int {pf}_rhs({pf}_model *m, double t, const double *x, double *dx)
{{
  if ({pf}_solve_loops(m, t, x) != 0) {{ {pf}_fill_nan(dx, {pf}_N_STATES); return -1; }}
  {pf}_eval_rhs(m, t, x, m->z, dx);
  return 0;
}}

int {pf}_outputs({pf}_model *m, double t, const double *x, double *y)
{{
  if ({pf}_solve_loops(m, t, x) != 0) {{ {pf}_fill_nan(y, {pf}_N_OUTPUTS); return -1; }}
  {pf}_eval_outputs(m, t, x, m->z, y);
  return 0;
}}

int {pf}_roots({pf}_model *m, double t, const double *x, double *g)
{{
  if ({pf}_solve_loops(m, t, x) != 0) {{ {pf}_fill_nan(g, {pf}_N_ROOTS); return -1; }}
  {pf}_eval_roots(m, t, x, m->z, g);
  return 0;
}}

int {pf}_jacobian({pf}_model *m, double t, const double *x, double *jac)
{{
  if ({pf}_solve_loops(m, t, x) != 0) {{ {pf}_fill_nan(jac, {pf}_N_JAC); return -1; }}
  {pf}_eval_jac(m, t, x, m->z, jac);
  {pf}_chain_rule(m, t, x, jac);
  return 0;
}}

int {pf}_jacobian_dense({pf}_model *m, double t, const double *x, double *J)
{{
  double v[{pf}_N_JAC > 0 ? {pf}_N_JAC : 1];
  int k, rc;
  for (k = 0; k < {pf}_N_STATES * {pf}_N_STATES; k++) J[k] = 0.0;
  rc = {pf}_jacobian(m, t, x, v);
  for (k = 0; k < {pf}_N_JAC; k++) J[{pf}_jac_row[k] * {pf}_N_STATES + {pf}_jac_col[k]] = v[k];
  return rc;
}}

int {pf}_directional({pf}_model *m, double t, const double *x, const double *v, double *jv)
{{
  double j[{pf}_N_JAC > 0 ? {pf}_N_JAC : 1];
  int k, rc;
  for (k = 0; k < {pf}_N_STATES; k++) jv[k] = 0.0;
  rc = {pf}_jacobian(m, t, x, j);
  for (k = 0; k < {pf}_N_JAC; k++) jv[{pf}_jac_row[k]] += j[k] * v[{pf}_jac_col[k]];
  return rc;
}}

"
    )
}

fn steppers_text(pf: &str) -> String {
    format!(
        "#define {pf}_NX ({pf}_N_STATES > 0 ? {pf}_N_STATES : 1)

int {pf}_step_rk4({pf}_model *m, double t, double *x, double h)
{{
  double k1[{pf}_NX], k2[{pf}_NX], k3[{pf}_NX], k4[{pf}_NX], tmp[{pf}_NX];
  int i, rc = 0;
  rc |= {pf}_rhs(m, t, x, k1);
  for (i = 0; i < {pf}_N_STATES; i++) tmp[i] = x[i] + 0.5 * h * k1[i];
  rc |= {pf}_rhs(m, t + 0.5 * h, tmp, k2);
  for (i = 0; i < {pf}_N_STATES; i++) tmp[i] = x[i] + 0.5 * h * k2[i];
  rc |= {pf}_rhs(m, t + 0.5 * h, tmp, k3);
  for (i = 0; i < {pf}_N_STATES; i++) tmp[i] = x[i] + h * k3[i];
  rc |= {pf}_rhs(m, t + h, tmp, k4);
  for (i = 0; i < {pf}_N_STATES; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  return rc ? -1 : 0;
}}

int {pf}_step_euler_implicit({pf}_model *m, double t, double *x, double h)
{{
  double f[{pf}_NX], a[{pf}_NX * {pf}_NX];
  int piv[{pf}_NX], i, rc = 0;
  rc |= {pf}_rhs(m, t, x, f);
  rc |= {pf}_jacobian_dense(m, t, x, a);
  if (rc) return -1;
  for (i = 0; i < {pf}_N_STATES * {pf}_N_STATES; i++) a[i] = -h * a[i];
  for (i = 0; i < {pf}_N_STATES; i++) a[i * {pf}_N_STATES + i] += 1.0;
  if (!pb_lu_factor(a, piv, {pf}_N_STATES)) return -2;
  pb_lu_apply(a, piv, f, {pf}_N_STATES);
  for (i = 0; i < {pf}_N_STATES; i++) x[i] += h * f[i];
  return 0;
}}
"
    )
}
