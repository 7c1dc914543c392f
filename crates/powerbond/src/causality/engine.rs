//! The propagation engine behind [`super::assign`]: per-bond assignments with
//! per-node counters, a worklist of nodes to re-check, and an undo trail for
//! tentative assignments.
//!
//! Invariant between calls: the assignment is a fixpoint of the forcing
//! rules (every node has been checked since its last change), so rolling
//! back to a mark needs no re-check.

use std::collections::{HashSet, VecDeque};

use super::{
    CausalBond, CausalNode, CausalityError, ConflictProblem, ConflictSite, EffortSetter, NodeKind,
    RPreference,
};

/// What caused a bond's assignment: a decision at a node or an arbitrary
/// choice on a bond.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Origin {
    /// A source, storage or R element (or a junction forced on its own).
    Node(usize),
    /// An arbitrary choice on this bond (step 4).
    Bond(usize),
}

/// Where a conflict was detected, by index.
#[derive(Debug, Clone, Copy)]
pub(super) enum Site {
    Node(usize),
    Bond(usize),
}

/// A conflict before names are attached.
#[derive(Debug)]
pub(super) struct RawConflict {
    pub site: Site,
    pub problem: ConflictProblem,
    pub origins: Vec<Origin>,
}

/// A point to roll back to.
#[derive(Debug, Clone, Copy)]
pub(super) struct Mark {
    trail: usize,
    steps: usize,
}

pub(super) struct Engine<'a> {
    nodes: &'a [CausalNode],
    bonds: &'a [CausalBond],
    adj: Vec<Vec<usize>>,
    /// Per bond: who sets the effort, once decided.
    pub setter: Vec<Option<EffortSetter>>,
    origin: Vec<Option<Origin>>,
    /// Per bond: position in the trail when assigned.
    stamp: Vec<usize>,
    /// Per node: number of its bonds on which it sets the effort.
    sets: Vec<usize>,
    /// Per node: number of its bonds on which it receives the effort.
    recv: Vec<usize>,
    trail: Vec<usize>,
    queue: VecDeque<usize>,
    queued: Vec<bool>,
    steps: Vec<String>,
    /// Total number of assignments made, including undone ones.
    work: usize,
}

impl<'a> Engine<'a> {
    pub fn new(nodes: &'a [CausalNode], bonds: &'a [CausalBond], adj: Vec<Vec<usize>>) -> Self {
        Engine {
            nodes,
            bonds,
            adj,
            setter: vec![None; bonds.len()],
            origin: vec![None; bonds.len()],
            stamp: vec![0; bonds.len()],
            sets: vec![0; nodes.len()],
            recv: vec![0; nodes.len()],
            trail: Vec::with_capacity(bonds.len()),
            queue: VecDeque::new(),
            queued: vec![false; nodes.len()],
            steps: Vec::new(),
            work: 0,
        }
    }

    /// The single bond of a one-port (arity has been checked by the caller).
    pub fn only_bond(&self, v: usize) -> usize {
        self.adj[v][0]
    }

    /// The end of bond `b` at which node `v` sits.
    pub fn side(&self, b: usize, v: usize) -> EffortSetter {
        if self.bonds[b].from == v {
            EffortSetter::From
        } else {
            EffortSetter::To
        }
    }

    /// Total number of assignments made so far, including undone ones.
    pub fn work(&self) -> usize {
        self.work
    }

    pub fn log(&mut self, line: String) {
        self.steps.push(line);
    }

    pub fn take_steps(&mut self) -> Vec<String> {
        std::mem::take(&mut self.steps)
    }

    pub fn origin_of(&self, b: usize) -> Option<Origin> {
        self.origin[b]
    }

    fn name_of(&self, o: Origin) -> String {
        match o {
            Origin::Node(v) => self.nodes[v].name.clone(),
            Origin::Bond(b) => format!("bond {}", self.bonds[b].name),
        }
    }

    pub fn origin_name(&self, b: usize) -> String {
        self.origin[b]
            .map(|o| self.name_of(o))
            .unwrap_or_else(|| "?".to_string())
    }

    fn enqueue(&mut self, v: usize) {
        if !self.queued[v] {
            self.queued[v] = true;
            self.queue.push_back(v);
        }
    }

    pub fn enqueue_all(&mut self) {
        for v in 0..self.nodes.len() {
            self.enqueue(v);
        }
    }

    fn clear_queue(&mut self) {
        for v in self.queue.drain(..) {
            self.queued[v] = false;
        }
    }

    pub fn assign(&mut self, b: usize, s: EffortSetter, origin: Origin) {
        if self.setter[b].is_some() {
            return;
        }
        self.setter[b] = Some(s);
        self.work += 1;
        self.origin[b] = Some(origin);
        self.stamp[b] = self.trail.len();
        self.trail.push(b);
        let bond = &self.bonds[b];
        let (setter_node, receiver) = (bond.effort_setter_node(s), bond.stroke_node(s));
        self.sets[setter_node] += 1;
        self.recv[receiver] += 1;
        self.enqueue(setter_node);
        self.enqueue(receiver);
    }

    fn unassign(&mut self, b: usize) {
        if let Some(s) = self.setter[b].take() {
            let bond = &self.bonds[b];
            self.sets[bond.effort_setter_node(s)] -= 1;
            self.recv[bond.stroke_node(s)] -= 1;
            self.origin[b] = None;
        }
    }

    pub fn mark(&self) -> Mark {
        Mark {
            trail: self.trail.len(),
            steps: self.steps.len(),
        }
    }

    pub fn undo(&mut self, m: Mark) {
        while self.trail.len() > m.trail {
            if let Some(b) = self.trail.pop() {
                self.unassign(b);
            }
        }
        self.steps.truncate(m.steps);
        self.clear_queue();
    }

    /// Tentatively assign `b` for R node `v`, propagate, and return how many
    /// other R elements with a preference were forced against it (`None` on
    /// conflict). Everything is rolled back.
    pub fn try_cost(&mut self, b: usize, s: EffortSetter, v: usize) -> Option<usize> {
        let mark = self.mark();
        self.assign(b, s, Origin::Node(v));
        let result = self.propagate();
        let cost = result.ok().map(|()| {
            self.trail[mark.trail..]
                .iter()
                .filter(|&&b2| self.forces_r_against_preference(b2, v))
                .count()
        });
        self.undo(mark);
        cost
    }

    fn forces_r_against_preference(&self, b: usize, except: usize) -> bool {
        let Some(s) = self.setter[b] else {
            return false;
        };
        let bond = &self.bonds[b];
        [bond.from, bond.to].into_iter().any(|w| {
            if w == except || self.nodes[w].kind != NodeKind::R {
                return false;
            }
            let w_sets = bond.effort_setter_node(s) == w;
            match self.nodes[w].r_preference {
                RPreference::None | RPreference::Regular(_) => false,
                RPreference::SetsEffort => !w_sets,
                RPreference::SetsFlow => w_sets,
            }
        })
    }

    /// Process the worklist until the fixpoint or a conflict (the worklist is
    /// then cleared; the caller decides whether to undo).
    pub fn propagate(&mut self) -> Result<(), RawConflict> {
        while let Some(v) = self.queue.pop_front() {
            self.queued[v] = false;
            if let Err(c) = self.check(v) {
                self.clear_queue();
                return Err(c);
            }
        }
        Ok(())
    }

    /// Re-check every node (all bonds should be assigned by now).
    pub fn verify_all(&mut self) -> Result<(), RawConflict> {
        self.enqueue_all();
        self.propagate()
    }

    /// Bonds of `v` on which `v` sets the effort (`want_sets`) or receives it.
    fn origins_where(&self, v: usize, want_sets: Option<bool>) -> Vec<Origin> {
        let mut out: Vec<Origin> = Vec::new();
        let mut seen = HashSet::new();
        for &b in &self.adj[v] {
            let Some(s) = self.setter[b] else { continue };
            let v_sets = self.bonds[b].effort_setter_node(s) == v;
            if want_sets.is_none_or(|w| w == v_sets) {
                if let Some(o) = self.origin[b] {
                    if seen.insert(o) {
                        out.push(o);
                    }
                }
            }
        }
        out
    }

    fn first_assigned(&self, v: usize, want_sets: bool) -> Option<usize> {
        self.adj[v].iter().copied().find(|&b| {
            self.setter[b].is_some_and(|s| (self.bonds[b].effort_setter_node(s) == v) == want_sets)
        })
    }

    fn latest_origin(&self, v: usize) -> Origin {
        self.adj[v]
            .iter()
            .filter(|&&b| self.setter[b].is_some())
            .max_by_key(|&&b| self.stamp[b])
            .and_then(|&b| self.origin[b])
            .unwrap_or(Origin::Node(v))
    }

    /// Assign every unassigned bond of `v` so that `v` sets the effort on it
    /// (`v_sets`) or receives it.
    fn force_rest(&mut self, v: usize, v_sets: bool, origin: Origin) {
        for i in 0..self.adj[v].len() {
            let b = self.adj[v][i];
            if self.setter[b].is_some() {
                continue;
            }
            let side = self.side(b, v);
            let s = if v_sets { side } else { side.other() };
            self.assign(b, s, origin);
            let setter = &self.nodes[self.bonds[b].effort_setter_node(s)].name;
            let line = format!(
                "propagated through {} {}: {setter} sets effort on bond {}",
                self.nodes[v].kind, self.nodes[v].name, self.bonds[b].name
            );
            self.steps.push(line);
        }
    }

    fn check(&mut self, v: usize) -> Result<(), RawConflict> {
        let deg = self.adj[v].len();
        let s = self.sets[v];
        let r = self.recv[v];
        let u = deg - s - r;
        match self.nodes[v].kind {
            // Exactly one bond on which v receives the effort.
            NodeKind::Zero => self.exactly_one(v, false, r, u),
            // Exactly one bond on which v sets the effort.
            NodeKind::One | NodeKind::TF => self.exactly_one(v, true, s, u),
            NodeKind::GY => {
                if s > 0 && r > 0 {
                    let mut origins = Vec::new();
                    origins.extend(self.first_assigned(v, false).and_then(|b| self.origin[b]));
                    origins.extend(self.first_assigned(v, true).and_then(|b| self.origin[b]));
                    return Err(RawConflict {
                        site: Site::Node(v),
                        problem: ConflictProblem::Mixed,
                        origins,
                    });
                }
                if u > 0 && s + r > 0 {
                    let origin = self.latest_origin(v);
                    self.force_rest(v, s > 0, origin);
                }
                Ok(())
            }
            NodeKind::Se if r > 0 => {
                let mut origins = vec![Origin::Node(v)];
                origins.extend(self.origins_where(v, Some(false)));
                Err(RawConflict {
                    site: Site::Node(v),
                    problem: ConflictProblem::ImposeEffort,
                    origins,
                })
            }
            NodeKind::Sf if s > 0 => {
                let mut origins = vec![Origin::Node(v)];
                origins.extend(self.origins_where(v, Some(true)));
                Err(RawConflict {
                    site: Site::Node(v),
                    problem: ConflictProblem::ImposeFlow,
                    origins,
                })
            }
            _ => Ok(()),
        }
    }

    /// The "exactly one special bond" rule: special means v sets the effort
    /// (`special_is_set`, 1-junction and TF) or v receives it (0-junction);
    /// `k` is the number of special bonds so far, `u` of unassigned ones.
    fn exactly_one(
        &mut self,
        v: usize,
        special_is_set: bool,
        k: usize,
        u: usize,
    ) -> Result<(), RawConflict> {
        // Where v sets the effort, the neighbour imposes flow, and vice versa.
        let (special_problem, other_problem) = if special_is_set {
            (ConflictProblem::ImposeFlow, ConflictProblem::ImposeEffort)
        } else {
            (ConflictProblem::ImposeEffort, ConflictProblem::ImposeFlow)
        };
        if k > 1 {
            return Err(RawConflict {
                site: Site::Node(v),
                problem: special_problem,
                origins: self.origins_where(v, Some(special_is_set)),
            });
        }
        if k == 0 && u == 0 {
            return Err(RawConflict {
                site: Site::Node(v),
                problem: other_problem,
                origins: self.origins_where(v, None),
            });
        }
        if k == 1 && u > 0 {
            let origin = self
                .first_assigned(v, special_is_set)
                .and_then(|b| self.origin[b])
                .unwrap_or(Origin::Node(v));
            self.force_rest(v, !special_is_set, origin);
        } else if k == 0 && u == 1 {
            let origin = self.latest_origin(v);
            self.force_rest(v, special_is_set, origin);
        }
        Ok(())
    }

    fn site(&self, site: Site) -> ConflictSite {
        match site {
            Site::Node(v) => ConflictSite::Node {
                name: self.nodes[v].name.clone(),
                kind: self.nodes[v].kind,
            },
            Site::Bond(b) => ConflictSite::Bond {
                name: self.bonds[b].name.clone(),
            },
        }
    }

    fn names(&self, raw: &RawConflict) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        let mut seen = HashSet::new();
        for &o in &raw.origins {
            let n = self.name_of(o);
            if raw.problem == ConflictProblem::Mixed || seen.insert(n.clone()) {
                out.push(n);
            }
        }
        out
    }

    pub fn conflict_error(&self, raw: RawConflict) -> CausalityError {
        CausalityError::Conflict {
            site: self.site(raw.site),
            problem: raw.problem,
            elements: self.names(&raw),
        }
    }

    pub fn unassignable(&self, element: String, raw: RawConflict) -> CausalityError {
        CausalityError::Unassignable {
            element,
            site: self.site(raw.site),
            problem: raw.problem,
            elements: self.names(&raw),
        }
    }
}
