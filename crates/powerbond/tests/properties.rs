//! Property tests on random well-formed bond graphs of the linear elements
//! (Se, Sf, C, I, R, TF, GY, 0- and 1-junctions).
//!
//! A graph is described by a small shrinkable [`Desc`]: a tree of junctions (each link a
//! plain bond, a TF or a GY), one-port leaves hung on the junctions and, for the causality
//! property only, extra junction links that close loops. Every junction gets at least two
//! bonds (a padding leaf is added where needed), so the graphs are what a user would draw.
//!
//! The properties:
//! 1. causality: [`assign`] terminates; every bond gets exactly one stroke; every node's
//!    rule holds (checked here from the rules, not from the engine's own bookkeeping); it
//!    fails exactly when brute force over all stroke assignments finds none, and a model
//!    built from the same graph compiles past causality exactly when it succeeds;
//! 2. a conservative graph (C, I, TF, GY and junctions) keeps its stored energy, computed
//!    here from the storage states, over a tightly toleranced simulation;
//! 3. the symbolic Jacobian agrees with central finite differences of the right-hand side;
//! 4. power balance: the stored energy (computed here) changes by the energy the sources
//!    delivered minus the energy the R elements dissipated (the compiled quadratures).
//!
//! Graphs that the tool legitimately rejects (sources in causal conflict; derivative
//! causality it cannot eliminate; singular loops) are accepted only with that documented
//! error, after the conflict is confirmed by brute force; every test counts and prints how
//! many cases went which way, and asserts that most cases were real, compiled systems.

use std::cell::RefCell;

use powerbond::causality::{
    assign, CausalBond, CausalNode, CausalityError, NodeKind, StorageCausality,
};
use powerbond::compile::{compile, CompileError, CompileOptions, System};
use powerbond::model::{build, ModelSpec, Spanned};
use powerbond::sim::simulate;
use powerbond::solve::{Method, SolverOptions};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// A one-port element hung on a junction.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Leaf {
    Se,
    Sf,
    C,
    I,
    R,
}

/// How two junctions are joined.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Link {
    Bond,
    Tf,
    Gy,
}

/// A junction link: (parent pick, kind, ratio, power direction parent -> child).
type LinkDesc = (Index, Link, f64, bool);
/// A leaf: (junction pick, kind, parameter, initial value, power direction leaf -> junction).
type LeafDesc = (Index, Leaf, f64, f64, bool);
/// A loop-closing link: (junction pick, junction pick, kind, ratio, direction).
type ExtraDesc = (Index, Index, Link, f64, bool);

/// The shrinkable description of a graph.
#[derive(Clone, Debug)]
struct Desc {
    /// Junction kinds: true for a 0-junction.
    zero: Vec<bool>,
    /// Link `k` joins junction `k + 1` to an earlier one.
    links: Vec<LinkDesc>,
    leaves: Vec<LeafDesc>,
    extra: Vec<ExtraDesc>,
}

/// A node of the realised graph.
#[derive(Clone, Debug)]
struct Node {
    name: String,
    kind: NodeKind,
    /// C, I, R: the parameter; TF, GY: the ratio; Se, Sf: the amplitude.
    value: f64,
    /// C: q0, I: p0.
    initial: f64,
}

/// A bond of the realised graph: node indices and, for TF and GY ends, the port.
#[derive(Clone, Debug)]
struct Bond {
    from: usize,
    from_port: Option<&'static str>,
    to: usize,
    to_port: Option<&'static str>,
}

#[derive(Clone, Debug)]
struct Graph {
    nodes: Vec<Node>,
    bonds: Vec<Bond>,
}

fn leaf_kind(kinds: &'static [Leaf]) -> impl Strategy<Value = Leaf> {
    proptest::sample::select(kinds)
}

fn link_kind() -> impl Strategy<Value = Link> {
    prop_oneof![Just(Link::Bond), Just(Link::Tf), Just(Link::Gy)]
}

/// Initial values: magnitude 0.2 to 1, either sign, so every integral storage holds energy.
fn initial() -> impl Strategy<Value = f64> {
    (0.2f64..1.0, any::<bool>()).prop_map(|(v, neg)| if neg { -v } else { v })
}

fn desc(
    kinds: &'static [Leaf],
    max_junctions: usize,
    max_leaves: usize,
    max_extra: usize,
) -> impl Strategy<Value = Desc> {
    (1..=max_junctions).prop_flat_map(move |nj| {
        (
            proptest::collection::vec(any::<bool>(), nj),
            proptest::collection::vec(
                (any::<Index>(), link_kind(), 0.5f64..2.0, any::<bool>()),
                nj - 1,
            ),
            proptest::collection::vec(
                (
                    any::<Index>(),
                    leaf_kind(kinds),
                    0.5f64..2.0,
                    initial(),
                    any::<bool>(),
                ),
                1..=max_leaves,
            ),
            proptest::collection::vec(
                (
                    any::<Index>(),
                    any::<Index>(),
                    link_kind(),
                    0.5f64..2.0,
                    any::<bool>(),
                ),
                0..=max_extra,
            ),
        )
            .prop_map(|(zero, links, leaves, extra)| Desc {
                zero,
                links,
                leaves,
                extra,
            })
    })
}

fn kind_of(leaf: Leaf) -> NodeKind {
    match leaf {
        Leaf::Se => NodeKind::Se,
        Leaf::Sf => NodeKind::Sf,
        Leaf::C => NodeKind::C,
        Leaf::I => NodeKind::I,
        Leaf::R => NodeKind::R,
    }
}

/// Build the graph: junctions first, then TF and GY nodes, then leaves (padding leaves of
/// kind `pad` last), bonds in the same order.
fn realise(d: &Desc, pad: Leaf) -> Graph {
    let nj = d.zero.len();
    let mut g = Graph {
        nodes: Vec::new(),
        bonds: Vec::new(),
    };
    for (k, &z) in d.zero.iter().enumerate() {
        g.nodes.push(Node {
            name: format!("J{k}"),
            kind: if z { NodeKind::Zero } else { NodeKind::One },
            value: 0.0,
            initial: 0.0,
        });
    }
    let join = |g: &mut Graph, a: usize, b: usize, link: Link, ratio: f64, forward: bool| {
        let (a, b) = if forward { (a, b) } else { (b, a) };
        match link {
            Link::Bond => g.bonds.push(Bond {
                from: a,
                from_port: None,
                to: b,
                to_port: None,
            }),
            Link::Tf | Link::Gy => {
                let t = g.nodes.len();
                g.nodes.push(Node {
                    name: format!("{}{t}", if link == Link::Tf { "T" } else { "G" }),
                    kind: if link == Link::Tf {
                        NodeKind::TF
                    } else {
                        NodeKind::GY
                    },
                    value: ratio,
                    initial: 0.0,
                });
                g.bonds.push(Bond {
                    from: a,
                    from_port: None,
                    to: t,
                    to_port: Some("p1"),
                });
                g.bonds.push(Bond {
                    from: t,
                    from_port: Some("p2"),
                    to: b,
                    to_port: None,
                });
            }
        }
    };
    for (k, &(parent, link, ratio, fwd)) in d.links.iter().enumerate() {
        join(&mut g, parent.index(k + 1), k + 1, link, ratio, fwd);
    }
    for &(a, b, link, ratio, fwd) in &d.extra {
        let (a, b) = (a.index(nj), b.index(nj));
        if a != b {
            join(&mut g, a, b, link, ratio, fwd);
        }
    }
    let leaf = |g: &mut Graph, j: usize, kind: Leaf, value: f64, initial: f64, out: bool| {
        let n = g.nodes.len();
        let prefix = match kind {
            Leaf::Se => "Se",
            Leaf::Sf => "Sf",
            Leaf::C => "C",
            Leaf::I => "I",
            Leaf::R => "R",
        };
        g.nodes.push(Node {
            name: format!("{prefix}{n}"),
            kind: kind_of(kind),
            value,
            initial,
        });
        let (from, to) = if out { (n, j) } else { (j, n) };
        g.bonds.push(Bond {
            from,
            from_port: None,
            to,
            to_port: None,
        });
    };
    for &(j, kind, value, init, out) in &d.leaves {
        leaf(&mut g, j.index(nj), kind, value, init, out);
    }
    for j in 0..nj {
        let deg = g.bonds.iter().filter(|b| b.from == j || b.to == j).count();
        for _ in deg..2 {
            leaf(&mut g, j, pad, 1.0, 0.5, true);
        }
    }
    g
}

fn causal_nodes(g: &Graph) -> (Vec<CausalNode>, Vec<CausalBond>) {
    let nodes = g
        .nodes
        .iter()
        .map(|n| CausalNode::new(n.name.clone(), n.kind))
        .collect();
    let bonds = g
        .bonds
        .iter()
        .enumerate()
        .map(|(k, b)| CausalBond::new(format!("b{k}"), b.from, b.to))
        .collect();
    (nodes, bonds)
}

/// The causality rules, checked for one assignment: `sets[b]` is the node that sets the
/// effort of bond `b`. Returns the first rule broken.
fn rules_hold(g: &Graph, sets: &[usize]) -> Result<(), String> {
    for (i, n) in g.nodes.iter().enumerate() {
        let mine: Vec<usize> = (0..g.bonds.len())
            .filter(|&b| g.bonds[b].from == i || g.bonds[b].to == i)
            .collect();
        // bonds on which the effort comes from outside (the stroke is at this node)
        let inward = mine.iter().filter(|&&b| sets[b] != i).count();
        let ok = match n.kind {
            NodeKind::Se => inward == 0,
            NodeKind::Sf => inward == 1,
            NodeKind::C | NodeKind::I | NodeKind::R => mine.len() == 1,
            NodeKind::TF => mine.len() == 2 && inward == 1,
            NodeKind::GY => mine.len() == 2 && inward != 1,
            NodeKind::Zero => inward == 1,
            NodeKind::One => inward == mine.len() - 1,
        };
        if !ok {
            return Err(format!(
                "{:?} {} has {inward} of {} bonds with effort from outside",
                n.kind,
                n.name,
                mine.len()
            ));
        }
    }
    Ok(())
}

/// Whether any stroke assignment satisfies every rule (brute force).
fn any_valid(g: &Graph) -> bool {
    let nb = g.bonds.len();
    assert!(nb <= 22, "graph too large for brute force: {nb} bonds");
    (0u32..1 << nb).any(|mask| {
        let sets: Vec<usize> = (0..nb)
            .map(|b| {
                if mask & (1 << b) != 0 {
                    g.bonds[b].from
                } else {
                    g.bonds[b].to
                }
            })
            .collect();
        rules_hold(g, &sets).is_ok()
    })
}

/// The model of a graph: plain SI numbers, no domains; sources are `a * sin(1.3 t)`.
/// Outputs `<X>_s` hold each storage element's energy variable (q or p).
fn model_of(g: &Graph) -> Result<powerbond::graph::Model, String> {
    let mut s = ModelSpec::new("prop");
    let num = |v: f64| Spanned::from(v);
    for n in &g.nodes {
        let src = format!("{} * sin(1.3[Hz] * t)", n.value);
        match n.kind {
            NodeKind::Se => s.element(&n.name, "Se", &[("effort", Spanned::from(&*src))]),
            NodeKind::Sf => s.element(&n.name, "Sf", &[("flow", Spanned::from(&*src))]),
            NodeKind::C => s.element(&n.name, "C", &[("C", num(n.value)), ("q0", num(n.initial))]),
            NodeKind::I => s.element(&n.name, "I", &[("I", num(n.value)), ("p0", num(n.initial))]),
            NodeKind::R => s.element(&n.name, "R", &[("R", num(n.value))]),
            NodeKind::TF => s.element(&n.name, "TF", &[("ratio", num(n.value))]),
            NodeKind::GY => s.element(&n.name, "GY", &[("ratio", num(n.value))]),
            NodeKind::Zero => s.element(&n.name, "0", &[]),
            NodeKind::One => s.element(&n.name, "1", &[]),
        };
        match n.kind {
            NodeKind::C => s.output(&format!("{}_s", n.name), &format!("{}.q", n.name)),
            NodeKind::I => s.output(&format!("{}_s", n.name), &format!("{}.p", n.name)),
            _ => &mut s,
        };
    }
    let end = |n: usize, port: Option<&str>| match port {
        Some(p) => format!("{}.{p}", g.nodes[n].name),
        None => g.nodes[n].name.clone(),
    };
    for b in &g.bonds {
        s.bond(&end(b.from, b.from_port), &end(b.to, b.to_port));
    }
    build(&s).map_err(|e| format!("the generated model does not validate: {e}"))
}

/// Stored energy computed here from the storage outputs of one row.
fn energy_of(g: &Graph, sys: &System, row: &[f64]) -> f64 {
    g.nodes
        .iter()
        .filter(|n| matches!(n.kind, NodeKind::C | NodeKind::I))
        .map(|n| {
            let col = sys
                .output_names()
                .iter()
                .position(|c| *c == format!("{}_s", n.name))
                .unwrap_or_else(|| panic!("no output for {}", n.name));
            row[col] * row[col] / (2.0 * n.value)
        })
        .sum()
}

/// How the cases of one property went.
#[derive(Default, Debug)]
struct Tally {
    /// Compiled and checked.
    checked: usize,
    /// Rejected with a causal conflict that brute force confirmed.
    conflict: usize,
    /// Rejected as a singular algebraic loop.
    singular: usize,
    /// Storage elements in derivative causality, over the checked cases.
    derivative: usize,
}

/// Compile, accepting only the documented rejections (counted in `tally`).
fn compile_or_count(
    g: &Graph,
    energy: bool,
    tally: &RefCell<Tally>,
) -> Result<Option<System>, TestCaseError> {
    let model = model_of(g).map_err(TestCaseError::fail)?;
    let opts = CompileOptions {
        energy,
        ..Default::default()
    };
    match compile(&model, &opts) {
        Ok(sys) => {
            tally.borrow_mut().checked += 1;
            tally.borrow_mut().derivative += sys.report.derivative.len();
            Ok(Some(sys))
        }
        Err(CompileError::Causality { error, .. })
            if matches!(*error, CausalityError::Conflict { .. }) =>
        {
            prop_assert!(
                !any_valid(g),
                "a conflict was reported but a valid causality exists"
            );
            tally.borrow_mut().conflict += 1;
            Ok(None)
        }
        Err(CompileError::SingularLoop { .. }) => {
            tally.borrow_mut().singular += 1;
            Ok(None)
        }
        Err(e) => Err(TestCaseError::fail(format!("unexpected error: {e}"))),
    }
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    })
}

const ALL: &[Leaf] = &[Leaf::Se, Leaf::Sf, Leaf::C, Leaf::I, Leaf::R];
const CONSERVATIVE: &[Leaf] = &[Leaf::C, Leaf::I];

/// Causality: strokes obey every rule; failure exactly when no assignment exists.
#[test]
fn causality_assignment_obeys_the_rules() {
    let mut run = runner(256);
    let counts = RefCell::new((0usize, 0usize, 0usize)); // (assigned, no causality, loops)
    let result = run.run(&desc(ALL, 4, 7, 2), |d| {
        let g = realise(&d, Leaf::R);
        let (nodes, bonds) = causal_nodes(&g);
        let valid = any_valid(&g);
        let has_loops = g.bonds.len() >= g.nodes.len();
        match assign(&nodes, &bonds) {
            Ok(r) => {
                prop_assert_eq!(r.effort_setter.len(), g.bonds.len(), "one stroke per bond");
                let sets: Vec<usize> = bonds
                    .iter()
                    .zip(&r.effort_setter)
                    .map(|(b, &s)| b.effort_setter_node(s))
                    .collect();
                if let Err(broken) = rules_hold(&g, &sets) {
                    return Err(TestCaseError::fail(broken));
                }
                for (i, n) in g.nodes.iter().enumerate() {
                    let b = (0..bonds.len())
                        .find(|&b| bonds[b].from == i || bonds[b].to == i)
                        .unwrap_or(usize::MAX);
                    let expect = match n.kind {
                        NodeKind::C | NodeKind::I => {
                            let sets_e = sets[b] == i;
                            let integral = sets_e == (n.kind == NodeKind::C);
                            Some(if integral {
                                StorageCausality::Integral
                            } else {
                                StorageCausality::Derivative
                            })
                        }
                        _ => None,
                    };
                    prop_assert_eq!(r.storage[i], expect, "storage causality of {}", n.name);
                }
                let mut c = counts.borrow_mut();
                c.0 += 1;
                c.2 += has_loops as usize;
            }
            Err(CausalityError::Conflict { .. }) | Err(CausalityError::Unassignable { .. }) => {
                prop_assert!(!valid, "assign failed but a valid causality exists");
                counts.borrow_mut().1 += 1;
            }
            Err(e) => return Err(TestCaseError::fail(format!("unexpected error: {e}"))),
        }
        // The model of the same graph gets past causality exactly when assign succeeds.
        let model = model_of(&g).map_err(TestCaseError::fail)?;
        let compiled = compile(&model, &CompileOptions::default());
        prop_assert_eq!(
            matches!(compiled, Err(CompileError::Causality { .. })),
            !valid,
            "compile and brute force disagree: {:?}",
            compiled.err()
        );
        Ok(())
    });
    let (ok, none, loops) = *counts.borrow();
    eprintln!("causality: {ok} assigned ({loops} with loops), {none} without any valid causality");
    if let Err(e) = result {
        panic!("{e}");
    }
    assert!(ok >= 64, "too few graphs had a causality: {ok}");
}

/// A conservative graph keeps its stored energy (computed from the states).
#[test]
fn conservative_graphs_keep_their_energy() {
    let mut run = runner(64);
    let tally = RefCell::new(Tally::default());
    let result = run.run(&desc(CONSERVATIVE, 4, 6, 0), |d| {
        let g = realise(&d, Leaf::C);
        let Some(sys) = compile_or_count(&g, false, &tally)? else {
            return Ok(());
        };
        let opts = SolverOptions {
            method: Method::Explicit,
            rtol: 1e-11,
            atol: vec![1e-13],
            t_end: 5.0,
            dt_out: 0.25,
            ..Default::default()
        };
        let res = simulate(&sys, &opts);
        prop_assert!(res.error.is_none(), "solver failed: {:?}", res.error);
        let e0 = energy_of(&g, &sys, &res.rows[0]);
        prop_assert!(e0 > 1e-3, "no stored energy at the start: {e0}");
        for (t, row) in res.t.iter().zip(&res.rows) {
            let e = energy_of(&g, &sys, row);
            prop_assert!(
                ((e - e0) / e0).abs() < 1e-6,
                "stored energy drifted from {e0} to {e} at t = {t}"
            );
        }
        Ok(())
    });
    report("conservation", &tally, result);
}

/// The symbolic Jacobian agrees with central differences of the right-hand side.
#[test]
fn jacobian_matches_finite_differences() {
    let mut run = runner(64);
    let tally = RefCell::new(Tally::default());
    let strategy = (
        desc(ALL, 4, 7, 0),
        proptest::collection::vec(-1.0f64..1.0, 16),
    );
    let result = run.run(&strategy, |(d, shift)| {
        let g = realise(&d, Leaf::R);
        let Some(sys) = compile_or_count(&g, false, &tally)? else {
            return Ok(());
        };
        let n = sys.n_states();
        let t = 0.7;
        let x: Vec<f64> = (0..n)
            .map(|i| sys.x0()[i] + shift[i % shift.len()])
            .collect();
        let mut dense = vec![vec![0.0; n]; n];
        let pattern = sys.jacobian_pattern();
        let mut values = vec![0.0; pattern.len()];
        sys.jacobian(t, &x, &mut values);
        for (&(r, c), &v) in pattern.iter().zip(&values) {
            dense[r][c] = v;
        }
        let scale = values.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let (mut up, mut down) = (vec![0.0; n], vec![0.0; n]);
        for c in 0..n {
            let h = 1e-6 * x[c].abs().max(1.0);
            let mut xp = x.clone();
            xp[c] += h;
            sys.rhs(t, &xp, &mut up);
            xp[c] = x[c] - h;
            sys.rhs(t, &xp, &mut down);
            for r in 0..n {
                let fd = (up[r] - down[r]) / (2.0 * h);
                prop_assert!(
                    (fd - dense[r][c]).abs() <= 1e-6 * scale,
                    "d rhs[{}] / d {}: Jacobian {} but finite differences {}",
                    r,
                    sys.state_names()[c],
                    dense[r][c],
                    fd
                );
            }
        }
        Ok(())
    });
    report("jacobian", &tally, result);
}

/// Stored energy change = energy in - energy dissipated, to the solver tolerance.
#[test]
fn power_balance_closes() {
    let mut run = runner(64);
    let tally = RefCell::new(Tally::default());
    let result = run.run(&desc(ALL, 4, 7, 0), |d| {
        let g = realise(&d, Leaf::R);
        let Some(sys) = compile_or_count(&g, true, &tally)? else {
            return Ok(());
        };
        let Some(ec) = sys.energy.clone() else {
            return Err(TestCaseError::fail(
                "compiled with energy but no energy columns",
            ));
        };
        let opts = SolverOptions {
            method: Method::Bdf,
            rtol: 1e-10,
            atol: vec![1e-12],
            t_end: 3.0,
            dt_out: 0.25,
            ..Default::default()
        };
        let res = simulate(&sys, &opts);
        prop_assert!(res.error.is_none(), "solver failed: {:?}", res.error);
        let e0 = energy_of(&g, &sys, &res.rows[0]);
        let mut scale = 1e-3f64;
        for row in &res.rows {
            scale = scale.max(energy_of(&g, &sys, row).abs());
            scale = scale.max(row[ec.e_in].abs()).max(row[ec.e_diss].abs());
        }
        for (t, row) in res.t.iter().zip(&res.rows) {
            let e = energy_of(&g, &sys, row);
            prop_assert!(
                (row[ec.stored] - e).abs() <= 1e-9 * scale,
                "E_stored column {} but the states give {e} at t = {t}",
                row[ec.stored]
            );
            prop_assert!(
                row[ec.e_diss] >= -1e-9 * scale,
                "negative dissipation at t = {t}"
            );
            let residual = e - e0 - row[ec.e_in] + row[ec.e_diss];
            prop_assert!(
                residual.abs() <= 1e-6 * scale,
                "balance off by {residual} at t = {t}: dE = {}, E_in = {}, E_diss = {}",
                e - e0,
                row[ec.e_in],
                row[ec.e_diss]
            );
        }
        Ok(())
    });
    report("power balance", &tally, result);
}

fn report(
    what: &str,
    tally: &RefCell<Tally>,
    result: Result<(), proptest::test_runner::TestError<impl std::fmt::Debug>>,
) {
    let t = tally.borrow();
    eprintln!(
        "{what}: {} compiled and checked ({} storage elements in derivative causality), \
         {} rejected with a confirmed causal conflict, {} as singular loops",
        t.checked, t.derivative, t.conflict, t.singular
    );
    if let Err(e) = result {
        panic!("{e}");
    }
    assert!(
        t.checked >= 32,
        "{what}: too few cases compiled to mean anything: {t:?}"
    );
}
