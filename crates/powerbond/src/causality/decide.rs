//! Steps 2 to 4 of SCAP: the free choices (storage, R, leftover bonds), in
//! priority order, each propagated before the next.
//!
//! Each choice has a preferred and a fallback alternative. When the
//! preferred one leads to a contradiction it is rolled back and the fallback
//! is taken (the classic procedure). When both lead to a contradiction, the
//! classic procedure gives up; here the search instead revises the most
//! recent earlier choice that still has an untried alternative (chronological
//! backtracking), within a work budget linear in the size of the graph. On
//! graphs where the classic procedure succeeds the result is identical.

use super::engine::{Engine, Mark, Origin};
use super::{
    against_pref, r_causality, rc_text, CausalBond, CausalNode, CausalityError, EffortSetter,
    NodeKind, RCausality, RPreference,
};

/// A free choice to be made.
#[derive(Debug, Clone, Copy)]
enum Item {
    /// A C or I node.
    Storage(usize),
    /// An R node.
    Resistor(usize),
    /// A bond.
    Bond(usize),
}

#[derive(Debug)]
struct Frame {
    item: usize,
    mark: Mark,
    choices: [EffortSetter; 2],
    tried: usize,
    note: Option<String>,
}

/// What the free choices were.
pub(super) struct Decided {
    pub arbitrary: Vec<usize>,
    pub arbitrary_bonds: Vec<usize>,
}

pub(super) fn decide(
    eng: &mut Engine<'_>,
    nodes: &[CausalNode],
    bonds: &[CausalBond],
) -> Result<Decided, CausalityError> {
    let mut items: Vec<Item> = Vec::new();
    items.extend(
        (0..nodes.len())
            .filter(|&v| nodes[v].kind.is_storage())
            .map(Item::Storage),
    );
    items.extend(
        (0..nodes.len())
            .filter(|&v| nodes[v].kind == NodeKind::R)
            .map(Item::Resistor),
    );
    items.extend((0..bonds.len()).map(Item::Bond));

    let budget = eng.work() + 100_000 + 32 * (nodes.len() + bonds.len());
    let item_name = |it: Item| match it {
        Item::Storage(v) | Item::Resistor(v) => nodes[v].name.clone(),
        Item::Bond(b) => format!("bond {}", bonds[b].name),
    };

    let mut stack: Vec<Frame> = Vec::new();
    let mut next = 0;
    let mut first_failure: Option<CausalityError> = None;
    'outer: loop {
        // Skip (and log) what propagation has already decided.
        while next < items.len() {
            let it = items[next];
            let b = bond_of(eng, it);
            if eng.setter[b].is_none() {
                break;
            }
            if let Some(line) = forced_line(eng, nodes, it, b) {
                eng.log(line);
            }
            next += 1;
        }
        if next == items.len() {
            break;
        }
        let it = items[next];
        let b = bond_of(eng, it);
        let choices = preferred_order(eng, nodes, it, b);
        stack.push(Frame {
            item: next,
            mark: eng.mark(),
            choices,
            tried: 0,
            note: None,
        });
        loop {
            let Some(top) = stack.last_mut() else {
                return Err(give_up(first_failure));
            };
            let it = items[top.item];
            let b = bond_of(eng, it);
            let s = top.choices[top.tried];
            let line = decision_line(eng, nodes, bonds, it, b, s, top.note.take());
            eng.assign(b, s, origin_of(it));
            eng.log(line);
            let raw = match eng.propagate() {
                Ok(()) => {
                    next = top.item + 1;
                    continue 'outer;
                }
                Err(raw) => raw,
            };
            eng.undo(top.mark);
            if top.tried == 0 {
                top.tried = 1;
                top.note = Some(format!(
                    "the other choice would lead to a {}",
                    eng.conflict_error(raw)
                ));
                continue;
            }
            // Both alternatives of this item fail: backtrack.
            let failed = item_name(it);
            if first_failure.is_none() {
                first_failure = Some(eng.unassignable(failed.clone(), raw));
            }
            if eng.work() > budget {
                return Err(give_up(first_failure));
            }
            stack.pop();
            while stack.last().is_some_and(|f| f.tried == 1) {
                stack.pop();
            }
            match stack.last_mut() {
                None => return Err(give_up(first_failure)),
                Some(f) => {
                    eng.undo(f.mark);
                    f.tried = 1;
                    f.note = Some(format!(
                        "revised: the other choice left no causality for {failed}"
                    ));
                }
            }
        }
    }

    let mut arbitrary = Vec::new();
    let mut arbitrary_bonds = Vec::new();
    for f in &stack {
        match items[f.item] {
            Item::Resistor(v) => arbitrary.push(v),
            Item::Bond(b) => arbitrary_bonds.push(b),
            Item::Storage(_) => {}
        }
    }
    Ok(Decided {
        arbitrary,
        arbitrary_bonds,
    })
}

fn give_up(first_failure: Option<CausalityError>) -> CausalityError {
    first_failure.unwrap_or_else(|| CausalityError::Unassignable {
        element: "?".to_string(),
        site: super::ConflictSite::Bond {
            name: "?".to_string(),
        },
        problem: super::ConflictProblem::ImposeEffort,
        elements: Vec::new(),
    })
}

fn bond_of(eng: &Engine<'_>, it: Item) -> usize {
    match it {
        Item::Storage(v) | Item::Resistor(v) => eng.only_bond(v),
        Item::Bond(b) => b,
    }
}

fn origin_of(it: Item) -> Origin {
    match it {
        Item::Storage(v) | Item::Resistor(v) => Origin::Node(v),
        Item::Bond(b) => Origin::Bond(b),
    }
}

/// The setter that means "v sets the effort on its bond b".
fn v_sets(eng: &Engine<'_>, v: usize, b: usize) -> EffortSetter {
    eng.side(b, v)
}

fn preferred_order(
    eng: &mut Engine<'_>,
    nodes: &[CausalNode],
    it: Item,
    b: usize,
) -> [EffortSetter; 2] {
    match it {
        Item::Storage(v) => {
            let integral = if nodes[v].kind == NodeKind::C {
                v_sets(eng, v, b)
            } else {
                v_sets(eng, v, b).other()
            };
            [integral, integral.other()]
        }
        Item::Resistor(v) => {
            let effort = v_sets(eng, v, b);
            let flow = effort.other();
            match nodes[v].r_preference {
                RPreference::SetsEffort => [effort, flow],
                RPreference::SetsFlow => [flow, effort],
                pref @ (RPreference::None | RPreference::Regular(_)) => {
                    let tie_effort = pref == RPreference::Regular(RCausality::SetsEffort);
                    match (eng.try_cost(b, flow, v), eng.try_cost(b, effort, v)) {
                        (Some(cf), Some(ce)) if ce < cf || (ce == cf && tie_effort) => {
                            [effort, flow]
                        }
                        (None, Some(_)) => [effort, flow],
                        _ => [flow, effort],
                    }
                }
            }
        }
        Item::Bond(_) => [EffortSetter::From, EffortSetter::To],
    }
}

fn forced_line(eng: &Engine<'_>, nodes: &[CausalNode], it: Item, b: usize) -> Option<String> {
    let s = eng.setter[b]?;
    let by = eng.origin_name(b);
    match it {
        Item::Storage(v) => {
            let sets = s == v_sets(eng, v, b);
            let integral = sets == (nodes[v].kind == NodeKind::C);
            let c = if integral { "integral" } else { "derivative" };
            Some(format!("{} {c} (forced by {by})", nodes[v].name))
        }
        Item::Resistor(v) => {
            let rc = r_causality(s == v_sets(eng, v, b));
            let note = if against_pref(nodes[v].r_preference, rc) {
                "; against its preference, its law must be inverted"
            } else {
                ""
            };
            Some(format!(
                "{} {} (forced by {by}{note})",
                nodes[v].name,
                rc_text(rc)
            ))
        }
        Item::Bond(_) => None,
    }
}

fn decision_line(
    eng: &Engine<'_>,
    nodes: &[CausalNode],
    bonds: &[CausalBond],
    it: Item,
    b: usize,
    s: EffortSetter,
    note: Option<String>,
) -> String {
    let suffix = |extra: &str| match (&note, extra.is_empty()) {
        (None, true) => String::new(),
        (None, false) => format!(" ({extra})"),
        (Some(n), true) => format!(" ({n})"),
        (Some(n), false) => format!(" ({extra}; {n})"),
    };
    match it {
        Item::Storage(v) => {
            let sets = s == v_sets(eng, v, b);
            let integral = sets == (nodes[v].kind == NodeKind::C);
            let c = if integral { "integral" } else { "derivative" };
            format!("{} {c}{}", nodes[v].name, suffix(""))
        }
        Item::Resistor(v) => {
            let rc = r_causality(s == v_sets(eng, v, b));
            let pref = nodes[v].r_preference;
            let how = if pref == RPreference::None {
                "free choice, no preference"
            } else if let RPreference::Regular(r) = pref {
                if r == rc {
                    "free choice, the form that stays regular"
                } else {
                    "free choice, the other form would stay regular"
                }
            } else if against_pref(pref, rc) {
                "free choice, against its preference"
            } else {
                "free choice, its preference"
            };
            format!("{} {}{}", nodes[v].name, rc_text(rc), suffix(how))
        }
        Item::Bond(_) => {
            let bond = &bonds[b];
            let from = &nodes[bond.from].name;
            let to = &nodes[bond.to].name;
            let setter = &nodes[bond.effort_setter_node(s)].name;
            format!(
                "bond {} ({from} to {to}): arbitrary, {setter} sets effort{}",
                bond.name,
                suffix("")
            )
        }
    }
}
