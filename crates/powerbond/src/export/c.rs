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

use super::c_text::{header_text, newton_text, public_text, steppers_text, HELPERS};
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
pub(super) fn len1(n: usize) -> usize {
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
    // the outputs by the states (over their structural non-zeros) and by the loop unknowns
    let mut oj_pat = Vec::new();
    let mut oj = Vec::new();
    let mut oz_pat = Vec::new();
    let mut oz = Vec::new();
    for (i, &y) in v.outputs.iter().enumerate() {
        for w in pool.vars_of(&[y]) {
            let (d, is_loop, k) = match w {
                Var::State(j) => (pool.diff(y, Var::State(j)), false, j as usize),
                Var::Loop(k) => (pool.diff(y, Var::Loop(k)), true, k as usize),
                _ => continue,
            };
            if pool.is_const(d, 0.0) {
                continue;
            }
            if is_loop {
                oz_pat.push((i, k));
                oz.push(d);
            } else {
                oj_pat.push((i, k));
                oj.push(d);
            }
        }
    }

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
        .chain(&oj)
        .chain(&oz)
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
    let oj_body = gen(&oj, &|i| format!("a[{i}]"), &lv);
    let oz_body = gen(&oz, &|i| format!("a[{i}]"), &lv);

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
    s.push_str(&fun("eval_out_jac", ", double *a", &oj_body));
    if m > 0 && !oz_pat.is_empty() {
        s.push_str(&fun("eval_out_z", ", double *a", &oz_body));
    }
    s.push_str(&output_directional_text(pf, &oj_pat, &oz_pat, m));
    s.push_str(&steppers_text(pf));
    Ok(CCode {
        prefix: prefix.clone(),
        header,
        source: s,
        sizes,
    })
}

/// `PREFIX_output_directional`: (dy/dx) v = Y_x v + Y_z (Z_x v).
fn output_directional_text(
    pf: &str,
    oj_pat: &[(usize, usize)],
    oz_pat: &[(usize, usize)],
    m: usize,
) -> String {
    let list = |v: Vec<usize>| {
        if v.is_empty() {
            "0".to_string()
        } else {
            v.iter()
                .map(|a| a.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        }
    };
    let (noj, noz) = (oj_pat.len(), oz_pat.len());
    let mut s = format!(
        "static const int {pf}_oj_row[{}] = {{{}}};\nstatic const int {pf}_oj_col[{}] = {{{}}};\n",
        len1(noj),
        list(oj_pat.iter().map(|p| p.0).collect()),
        len1(noj),
        list(oj_pat.iter().map(|p| p.1).collect()),
    );
    let loops = if m > 0 && noz > 0 {
        let _ = write!(
            s,
            "static const int {pf}_oz_row[{}] = {{{}}};\nstatic const int {pf}_oz_z[{}] = {{{}}};\n",
            len1(noz),
            list(oz_pat.iter().map(|p| p.0).collect()),
            len1(noz),
            list(oz_pat.iter().map(|p| p.1).collect()),
        );
        format!(
            "  {{\n    double zv[{m}], b[{noz}];\n    if ({pf}_loop_dir(m, t, x, v, zv) != 0) {{ {pf}_fill_nan(yv, {pf}_N_OUTPUTS); return -1; }}\n    {pf}_eval_out_z(m, t, x, m->z, b);\n    for (k = 0; k < {noz}; k++) yv[{pf}_oz_row[k]] += b[k] * zv[{pf}_oz_z[k]];\n  }}\n"
        )
    } else if m > 0 {
        format!("  (void){pf}_loop_dir;\n")
    } else {
        String::new()
    };
    let _ = write!(
        s,
        "\nint {pf}_output_directional({pf}_model *m, double t, const double *x, const double *v, double *yv)\n{{\n  double a[{}];\n  int k;\n  for (k = 0; k < {pf}_N_OUTPUTS; k++) yv[k] = 0.0;\n  if ({pf}_solve_loops(m, t, x) != 0) {{ {pf}_fill_nan(yv, {pf}_N_OUTPUTS); return -1; }}\n  {pf}_eval_out_jac(m, t, x, m->z, a);\n  for (k = 0; k < {noj}; k++) yv[{pf}_oj_row[k]] += a[k] * v[{pf}_oj_col[k]];\n{loops}  return 0;\n}}\n\n",
        len1(noj)
    );
    s
}

fn indent(b: &str) -> String {
    b.lines().map(|l| format!("  {l}\n")).collect()
}
