//! Causality assignment: the Sequential Causality Assignment Procedure (SCAP).
//!
//! This module works on an abstract bond graph: a list of [`CausalNode`]s and
//! a list of [`CausalBond`]s between them. It knows nothing about files,
//! parameters or equations. [`assign`] decides, for every bond, which end
//! determines (outputs) the effort; the other end then determines the flow.
//! The causal stroke is drawn at the end that *receives* the effort.
//!
//! The procedure follows Karnopp and Rosenberg:
//!
//! 1. every source (Se, Sf), in node order, gets its required causality, which
//!    is then propagated through junctions, TF and GY elements;
//! 2. every storage element (C, I) not yet assigned, in node order, gets
//!    integral causality if that does not lead to a contradiction, derivative
//!    causality otherwise;
//! 3. every R not yet assigned, in node order, gets its preferred causality
//!    (see [`RPreference`]); these are recorded in
//!    [`CausalityResult::arbitrary`] (algebraic-loop candidates);
//! 4. every bond still unassigned, in bond order, gets an arbitrary
//!    causality, recorded in [`CausalityResult::arbitrary_bonds`].
//!
//! After each assignment the consequences are propagated with a worklist
//! (per-node counters, so one propagation costs time linear in what it
//! assigns). A preferred choice that leads to a contradiction is rolled back
//! and the alternative taken; if both alternatives of a choice contradict
//! (possible only on graphs with loops), earlier choices are revised by
//! chronological backtracking under a work budget linear in the size of the
//! graph. See `docs/causality.md` for the rules, the priorities and a worked
//! example.

mod decide;
mod engine;
#[cfg(test)]
mod tests;

use std::fmt;

use engine::{Engine, Origin, RawConflict, Site};

/// Kind of a node of the bond graph, as far as causality is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NodeKind {
    /// Effort source: sets the effort on its single bond.
    Se,
    /// Flow source: sets the flow on its single bond.
    Sf,
    /// Capacitive storage (one port); integral causality sets the effort.
    C,
    /// Inertial storage (one port); integral causality sets the flow.
    I,
    /// Resistive element (one port); either causality.
    R,
    /// Transformer (two ports): the effort comes from outside on exactly one bond.
    TF,
    /// Gyrator (two ports): the effort comes from outside on both bonds or on neither.
    GY,
    /// 0-junction (common effort): exactly one bond brings the effort in.
    Zero,
    /// 1-junction (common flow): exactly one bond brings the flow in.
    One,
}

impl NodeKind {
    /// Number of bonds a node of this kind must have.
    pub fn arity(self) -> Arity {
        match self {
            NodeKind::Se | NodeKind::Sf | NodeKind::C | NodeKind::I | NodeKind::R => {
                Arity::Exactly(1)
            }
            NodeKind::TF | NodeKind::GY => Arity::Exactly(2),
            NodeKind::Zero | NodeKind::One => Arity::AtLeast(1),
        }
    }

    /// True for Se and Sf.
    pub fn is_source(self) -> bool {
        matches!(self, NodeKind::Se | NodeKind::Sf)
    }

    /// True for C and I.
    pub fn is_storage(self) -> bool {
        matches!(self, NodeKind::C | NodeKind::I)
    }

    /// True for 0- and 1-junctions.
    pub fn is_junction(self) -> bool {
        matches!(self, NodeKind::Zero | NodeKind::One)
    }
}

impl fmt::Display for NodeKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NodeKind::Se => "Se",
            NodeKind::Sf => "Sf",
            NodeKind::C => "C",
            NodeKind::I => "I",
            NodeKind::R => "R",
            NodeKind::TF => "TF",
            NodeKind::GY => "GY",
            NodeKind::Zero => "0-junction",
            NodeKind::One => "1-junction",
        })
    }
}

/// How many bonds a node must have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Arity {
    /// Exactly this many bonds.
    Exactly(usize),
    /// At least this many bonds.
    AtLeast(usize),
}

impl Arity {
    /// Whether `n` bonds satisfy this arity.
    pub fn accepts(self, n: usize) -> bool {
        match self {
            Arity::Exactly(k) => n == k,
            Arity::AtLeast(k) => n >= k,
        }
    }
}

impl fmt::Display for Arity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (word, k) = match self {
            Arity::Exactly(k) => ("exactly", *k),
            Arity::AtLeast(k) => ("at least", *k),
        };
        let s = if k == 1 { "" } else { "s" };
        write!(f, "{word} {k} bond{s}")
    }
}

/// Which causality an R element would rather have (its law is explicit in one form).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RPreference {
    /// No preference (e.g. a linear resistor). Step 3 then picks the
    /// causality that forces the fewest other R elements against their
    /// preference; on a tie, "R sets flow".
    #[default]
    None,
    /// The law is `e = f(flow)`: the R would rather receive the flow and set the effort.
    SetsEffort,
    /// The law is `f = g(effort)`: the R would rather receive the effort and set the flow.
    SetsFlow,
    /// Both forms of the law are explicit (a linear resistor), but only one stays regular
    /// over the run: [`RCausality::SetsEffort`] (`e = R f`) when `R` can reach 0,
    /// [`RCausality::SetsFlow`] (`f = e / R`) when it can grow without bound. Step 3 treats
    /// it like `None` (the fewest other R forced against their preference), and a tie
    /// goes to this causality instead of "R sets flow". An R that ends in the other form
    /// is not "against its preference" (its law need not be inverted).
    Regular(RCausality),
}

/// The causality an R element ended up with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RCausality {
    /// The R sets the effort on its bond (receives the flow): `e = f(flow)`.
    SetsEffort,
    /// The R sets the flow on its bond (receives the effort): `f = g(effort)`.
    SetsFlow,
}

/// A node of the bond graph.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CausalNode {
    /// Name used in the log and in error messages.
    pub name: String,
    /// Kind of the node.
    pub kind: NodeKind,
    /// Preferred causality; ignored unless `kind` is [`NodeKind::R`].
    pub r_preference: RPreference,
}

impl CausalNode {
    /// A node without R preference.
    pub fn new(name: impl Into<String>, kind: NodeKind) -> Self {
        CausalNode {
            name: name.into(),
            kind,
            r_preference: RPreference::None,
        }
    }

    /// An R node with the given preference.
    pub fn resistor(name: impl Into<String>, preference: RPreference) -> Self {
        CausalNode {
            name: name.into(),
            kind: NodeKind::R,
            r_preference: preference,
        }
    }
}

/// A bond, power positive from `from` to `to` (node indices).
///
/// The power direction does not influence causality; it is only used to name
/// the ends of the bond in [`EffortSetter`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CausalBond {
    /// Name used in the log and in error messages.
    pub name: String,
    /// Index of the node at the tail (power leaves it).
    pub from: usize,
    /// Index of the node at the head (power enters it).
    pub to: usize,
}

impl CausalBond {
    /// A bond from node `from` to node `to`.
    pub fn new(name: impl Into<String>, from: usize, to: usize) -> Self {
        CausalBond {
            name: name.into(),
            from,
            to,
        }
    }

    /// Index of the node that sets the effort on this bond, given its setter.
    pub fn effort_setter_node(&self, setter: EffortSetter) -> usize {
        match setter {
            EffortSetter::From => self.from,
            EffortSetter::To => self.to,
        }
    }

    /// Index of the node that receives the effort (where the causal stroke is
    /// drawn); it sets the flow.
    pub fn stroke_node(&self, setter: EffortSetter) -> usize {
        self.effort_setter_node(setter.other())
    }
}

/// Which end of a bond determines (outputs) the bond's effort; the other end
/// determines its flow.
///
/// The causal stroke is drawn at the end that RECEIVES the effort.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EffortSetter {
    /// The `from` node sets the effort (stroke at the `to` end).
    From,
    /// The `to` node sets the effort (stroke at the `from` end).
    To,
}

impl EffortSetter {
    /// The opposite end.
    pub fn other(self) -> EffortSetter {
        match self {
            EffortSetter::From => EffortSetter::To,
            EffortSetter::To => EffortSetter::From,
        }
    }
}

/// Causality of a storage element.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StorageCausality {
    /// The element integrates its input (C receives flow, I receives effort):
    /// it contributes a state variable.
    Integral,
    /// The element differentiates its input: it contributes no independent state.
    Derivative,
}

/// Outcome of [`assign`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CausalityResult {
    /// Per bond (same indices as the input): which end sets the effort.
    pub effort_setter: Vec<EffortSetter>,
    /// Per node: `Some` for C and I elements, `None` otherwise.
    pub storage: Vec<Option<StorageCausality>>,
    /// Per node: `Some` for R elements, `None` otherwise.
    pub resistor: Vec<Option<RCausality>>,
    /// Node indices (ascending) of R elements whose causality was a free
    /// choice in step 3: candidates for algebraic loops. R elements whose
    /// causality was then forced by such a choice are not listed here.
    pub arbitrary: Vec<usize>,
    /// Bond indices (ascending) whose causality was a free choice in step 4
    /// (bonds between junctions, TF and GY that nothing else determined).
    pub arbitrary_bonds: Vec<usize>,
    /// Node indices (ascending) of R elements with a preference that ended
    /// in the other causality: their law must be inverted (numerically if
    /// it is nonlinear).
    pub r_against_preference: Vec<usize>,
    /// A readable log of the procedure, in order.
    pub steps: Vec<String>,
}

/// Where a causal conflict was detected.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ConflictSite {
    /// At a node (a junction, TF, GY or source).
    Node {
        /// Node name.
        name: String,
        /// Node kind.
        kind: NodeKind,
    },
    /// On a bond between two sources.
    Bond {
        /// Bond name.
        name: String,
    },
}

impl fmt::Display for ConflictSite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ConflictSite::Node { name, kind } => write!(f, "{kind} {name}"),
            ConflictSite::Bond { name } => write!(f, "bond {name}"),
        }
    }
}

/// What went wrong in a causal conflict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConflictProblem {
    /// The listed elements impose effort where fewer efforts may come from outside.
    ImposeEffort,
    /// The listed elements impose flow where fewer flows may come from outside.
    ImposeFlow,
    /// At a GY: the first listed element imposes effort on one bond, the
    /// second imposes flow on the other.
    Mixed,
}

/// Errors of [`assign`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CausalityError {
    /// The causal constraints contradict each other. When raised by step 1
    /// the constraints imposed by the sources are inconsistent, whatever the
    /// other choices. `elements` names the elements whose assignments
    /// (directly or through propagation) meet at `site`.
    #[error("causal conflict at {site}: {}", describe(site, *problem, elements))]
    Conflict {
        /// Where the conflict was detected.
        site: ConflictSite,
        /// What kind of conflict.
        problem: ConflictProblem,
        /// Elements whose assignments clash (deduplicated, except for `Mixed`).
        elements: Vec<String>,
    },
    /// A node has the wrong number of bonds.
    #[error("{kind} {node} must have {expected}, found {found}")]
    BadArity {
        /// Node name.
        node: String,
        /// Node kind.
        kind: NodeKind,
        /// Required number of bonds.
        expected: Arity,
        /// Actual number of bonds.
        found: usize,
    },
    /// A bond refers to a node index that does not exist.
    #[error("bond {bond} refers to node index {index}, but there are only {node_count} nodes")]
    BadBondEnd {
        /// Bond name.
        bond: String,
        /// The offending index.
        index: usize,
        /// Number of nodes given.
        node_count: usize,
    },
    /// A bond connects a node to itself.
    #[error("bond {bond} connects {node} to itself")]
    SelfLoop {
        /// Bond name.
        bond: String,
        /// Node name.
        node: String,
    },
    /// The free choices (steps 2 to 4) could not be completed: both
    /// causalities of `element` lead to a conflict, and revising earlier
    /// choices did not help (unless the search budget ran out, this means the
    /// graph has no valid causality at all). `element` is the first element
    /// found in that situation; the conflict is the one of its last attempt.
    #[error(
        "no causality can be assigned to {element}: both choices lead to a causal conflict, \
         the last at {site}: {}",
        describe(site, *problem, elements)
    )]
    Unassignable {
        /// The element (or `bond <name>`) whose causality could not be chosen.
        element: String,
        /// Where the last attempt failed.
        site: ConflictSite,
        /// What kind of conflict.
        problem: ConflictProblem,
        /// Elements whose assignments clash.
        elements: Vec<String>,
    },
}

fn join_names(names: &[String]) -> String {
    match names {
        [] => "nothing".to_string(),
        [a] => a.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

fn describe(site: &ConflictSite, problem: ConflictProblem, elements: &[String]) -> String {
    let rule = match site {
        ConflictSite::Node { kind, .. } => match kind {
            NodeKind::Zero => "a 0-junction needs exactly one bond whose effort comes from outside",
            NodeKind::One => "a 1-junction needs exactly one bond whose flow comes from outside",
            NodeKind::TF => "a TF needs the effort from outside on exactly one of its two bonds",
            NodeKind::GY => "a GY needs the effort from outside on both bonds or on neither",
            NodeKind::Se => "an effort source must set the effort on its bond",
            NodeKind::Sf => "a flow source must set the flow on its bond",
            _ => "",
        },
        ConflictSite::Bond { .. } => "only one end of a bond can set its effort",
    };
    let text = match problem {
        ConflictProblem::Mixed => {
            let a = elements.first().map(String::as_str).unwrap_or("?");
            let b = elements.get(1).map(String::as_str).unwrap_or("?");
            format!("{a} imposes effort on one bond and {b} imposes flow on the other")
        }
        ConflictProblem::ImposeEffort | ConflictProblem::ImposeFlow => {
            let what = if problem == ConflictProblem::ImposeEffort {
                "effort"
            } else {
                "flow"
            };
            let verb = match elements.len() {
                0 | 1 => "imposes",
                2 => "both impose",
                _ => "all impose",
            };
            format!("{} {verb} {what}", join_names(elements))
        }
    };
    if rule.is_empty() {
        text
    } else {
        format!("{text}; {rule}")
    }
}

/// Run the Sequential Causality Assignment Procedure on a bond graph.
///
/// `bonds[i].from` and `bonds[i].to` are indices into `nodes`. Arity is
/// checked first (one-ports exactly one bond, TF and GY exactly two,
/// junctions at least one). The result is deterministic: it depends only on
/// the order of `nodes` and `bonds`.
///
/// Never panics on any input; every problem is a [`CausalityError`].
pub fn assign(
    nodes: &[CausalNode],
    bonds: &[CausalBond],
) -> Result<CausalityResult, CausalityError> {
    let adj = build_adjacency(nodes, bonds)?;
    let mut eng = Engine::new(nodes, bonds, adj);

    // Step 1: sources, then propagate all their consequences.
    for (v, node) in nodes.iter().enumerate() {
        if !node.kind.is_source() {
            continue;
        }
        let b = eng.only_bond(v);
        let want = if node.kind == NodeKind::Se {
            eng.side(b, v)
        } else {
            eng.side(b, v).other()
        };
        match eng.setter[b] {
            None => {
                eng.assign(b, want, Origin::Node(v));
                let what = if node.kind == NodeKind::Se {
                    "effort"
                } else {
                    "flow"
                };
                eng.log(format!(
                    "{} sets {what} on bond {}",
                    node.name, bonds[b].name
                ));
            }
            Some(s) if s == want => {}
            Some(_) => {
                let other = eng.origin_of(b);
                let problem = if node.kind == NodeKind::Se {
                    ConflictProblem::ImposeEffort
                } else {
                    ConflictProblem::ImposeFlow
                };
                let raw = RawConflict {
                    site: Site::Bond(b),
                    problem,
                    origins: other.into_iter().chain([Origin::Node(v)]).collect(),
                };
                return Err(eng.conflict_error(raw));
            }
        }
    }
    eng.enqueue_all();
    if let Err(raw) = eng.propagate() {
        return Err(eng.conflict_error(raw));
    }

    // Steps 2-4: storage, then R, then leftover bonds.
    let decided = decide::decide(&mut eng, nodes, bonds)?;

    // Final check of every constraint (cheap; guards the invariants).
    if let Err(raw) = eng.verify_all() {
        return Err(eng.conflict_error(raw));
    }

    let mut effort_setter = Vec::with_capacity(bonds.len());
    for (b, bond) in bonds.iter().enumerate() {
        match eng.setter[b] {
            Some(s) => effort_setter.push(s),
            None => {
                return Err(CausalityError::Unassignable {
                    element: format!("bond {}", bond.name),
                    site: ConflictSite::Bond {
                        name: bond.name.clone(),
                    },
                    problem: ConflictProblem::ImposeEffort,
                    elements: Vec::new(),
                })
            }
        }
    }
    let mut storage = vec![None; nodes.len()];
    let mut resistor = vec![None; nodes.len()];
    for (v, node) in nodes.iter().enumerate() {
        if !matches!(node.kind, NodeKind::C | NodeKind::I | NodeKind::R) {
            continue;
        }
        let b = eng.only_bond(v);
        let v_sets = effort_setter
            .get(b)
            .is_some_and(|&s| bonds[b].effort_setter_node(s) == v);
        match node.kind {
            NodeKind::C => storage[v] = Some(storage_causality(v_sets)),
            NodeKind::I => storage[v] = Some(storage_causality(!v_sets)),
            _ => resistor[v] = Some(r_causality(v_sets)),
        }
    }
    let r_against_preference = nodes
        .iter()
        .enumerate()
        .filter(|&(v, n)| resistor[v].is_some_and(|rc| against_pref(n.r_preference, rc)))
        .map(|(v, _)| v)
        .collect();
    Ok(CausalityResult {
        effort_setter,
        storage,
        resistor,
        arbitrary: decided.arbitrary,
        arbitrary_bonds: decided.arbitrary_bonds,
        r_against_preference,
        steps: eng.take_steps(),
    })
}

fn storage_causality(integral: bool) -> StorageCausality {
    if integral {
        StorageCausality::Integral
    } else {
        StorageCausality::Derivative
    }
}

fn r_causality(sets_effort: bool) -> RCausality {
    if sets_effort {
        RCausality::SetsEffort
    } else {
        RCausality::SetsFlow
    }
}

fn rc_text(rc: RCausality) -> &'static str {
    match rc {
        RCausality::SetsEffort => "sets effort",
        RCausality::SetsFlow => "sets flow",
    }
}

fn against_pref(pref: RPreference, rc: RCausality) -> bool {
    matches!(
        (pref, rc),
        (RPreference::SetsEffort, RCausality::SetsFlow)
            | (RPreference::SetsFlow, RCausality::SetsEffort)
    )
}

fn build_adjacency(
    nodes: &[CausalNode],
    bonds: &[CausalBond],
) -> Result<Vec<Vec<usize>>, CausalityError> {
    let mut adj = vec![Vec::new(); nodes.len()];
    for (b, bond) in bonds.iter().enumerate() {
        for index in [bond.from, bond.to] {
            if index >= nodes.len() {
                return Err(CausalityError::BadBondEnd {
                    bond: bond.name.clone(),
                    index,
                    node_count: nodes.len(),
                });
            }
        }
        if bond.from == bond.to {
            return Err(CausalityError::SelfLoop {
                bond: bond.name.clone(),
                node: nodes[bond.from].name.clone(),
            });
        }
        adj[bond.from].push(b);
        adj[bond.to].push(b);
    }
    for (node, list) in nodes.iter().zip(&adj) {
        let expected = node.kind.arity();
        if !expected.accepts(list.len()) {
            return Err(CausalityError::BadArity {
                node: node.name.clone(),
                kind: node.kind,
                expected,
                found: list.len(),
            });
        }
    }
    Ok(adj)
}
