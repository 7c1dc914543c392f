//! Tests of causality assignment: worked examples, errors, speed and random graphs.
use super::*;
use std::time::{Duration, Instant};

use NodeKind::{One, Se, Sf, Zero, C, GY, I, R, TF};

mod errors;
mod properties;

/// A small graph builder. Bonds are named "<from>-<to>".
#[derive(Default)]
struct G {
    nodes: Vec<CausalNode>,
    bonds: Vec<CausalBond>,
}

impl G {
    fn n(&mut self, name: &str, kind: NodeKind) -> usize {
        self.nodes.push(CausalNode::new(name, kind));
        self.nodes.len() - 1
    }
    fn r(&mut self, name: &str, pref: RPreference) -> usize {
        self.nodes.push(CausalNode::resistor(name, pref));
        self.nodes.len() - 1
    }
    fn b(&mut self, from: usize, to: usize) -> usize {
        let name = format!("{}-{}", self.nodes[from].name, self.nodes[to].name);
        self.bonds.push(CausalBond::new(name, from, to));
        self.bonds.len() - 1
    }
    fn idx(&self, name: &str) -> usize {
        self.nodes
            .iter()
            .position(|n| n.name == name)
            .unwrap_or_else(|| panic!("no node {name}"))
    }
    fn run(&self) -> CausalityResult {
        let res = assign(&self.nodes, &self.bonds).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            valid(&self.nodes, &self.bonds, &res.effort_setter),
            "invalid result"
        );
        check_result_fields(&self.nodes, &self.bonds, &res);
        res
    }
    fn err(&self) -> CausalityError {
        match assign(&self.nodes, &self.bonds) {
            Ok(r) => panic!("expected an error, got {:?}", r.effort_setter),
            Err(e) => e,
        }
    }
    /// Name of the node that sets the effort on the bond named `bond`.
    fn setter<'a>(&'a self, res: &CausalityResult, bond: &str) -> &'a str {
        let b = self
            .bonds
            .iter()
            .position(|x| x.name == bond)
            .unwrap_or_else(|| panic!("no bond {bond}"));
        &self.nodes[self.bonds[b].effort_setter_node(res.effort_setter[b])].name
    }
    /// Check the effort setter of every bond: (bond name, setter name).
    fn expect(&self, res: &CausalityResult, strokes: &[(&str, &str)]) {
        assert_eq!(strokes.len(), self.bonds.len(), "every bond must be listed");
        for (bond, who) in strokes {
            assert_eq!(self.setter(res, bond), *who, "effort setter of bond {bond}");
        }
    }
    fn storage(&self, res: &CausalityResult, name: &str) -> StorageCausality {
        res.storage[self.idx(name)].unwrap_or_else(|| panic!("{name} is not storage"))
    }
}

/// Independent check of every causal constraint.
fn valid(nodes: &[CausalNode], bonds: &[CausalBond], setters: &[EffortSetter]) -> bool {
    let mut sets = vec![0usize; nodes.len()];
    let mut recv = vec![0usize; nodes.len()];
    for (bond, &s) in bonds.iter().zip(setters) {
        let (a, b) = match s {
            EffortSetter::From => (bond.from, bond.to),
            EffortSetter::To => (bond.to, bond.from),
        };
        sets[a] += 1;
        recv[b] += 1;
    }
    nodes.iter().enumerate().all(|(v, n)| match n.kind {
        Se => sets[v] == 1 && recv[v] == 0,
        Sf => sets[v] == 0 && recv[v] == 1,
        C | I | R => sets[v] + recv[v] == 1,
        Zero => recv[v] == 1,
        One => sets[v] == 1,
        TF => sets[v] == 1 && recv[v] == 1,
        GY => sets[v] + recv[v] == 2 && (sets[v] == 2 || recv[v] == 2),
    })
}

fn check_result_fields(nodes: &[CausalNode], bonds: &[CausalBond], res: &CausalityResult) {
    assert_eq!(res.effort_setter.len(), bonds.len());
    assert_eq!(res.storage.len(), nodes.len());
    assert_eq!(res.resistor.len(), nodes.len());
    for (v, n) in nodes.iter().enumerate() {
        let b = bonds
            .iter()
            .position(|x| x.from == v || x.to == v)
            .unwrap_or(usize::MAX);
        let v_sets = b != usize::MAX && bonds[b].effort_setter_node(res.effort_setter[b]) == v;
        match n.kind {
            C => assert_eq!(res.storage[v], Some(storage_causality(v_sets))),
            I => assert_eq!(res.storage[v], Some(storage_causality(!v_sets))),
            R => assert_eq!(res.resistor[v], Some(r_causality(v_sets))),
            _ => {
                assert_eq!(res.storage[v], None);
                assert_eq!(res.resistor[v], None);
            }
        }
    }
    for &v in res.arbitrary.iter().chain(&res.r_against_preference) {
        assert_eq!(nodes[v].kind, R);
    }
    for &v in &res.r_against_preference {
        let rc = res.resistor[v];
        assert!(matches!(
            (nodes[v].r_preference, rc),
            (RPreference::SetsEffort, Some(RCausality::SetsFlow))
                | (RPreference::SetsFlow, Some(RCausality::SetsEffort))
        ));
    }
    for &b in &res.arbitrary_bonds {
        for end in [bonds[b].from, bonds[b].to] {
            assert!(matches!(nodes[end].kind, Zero | One | TF | GY));
        }
    }
}

fn all_integral(res: &CausalityResult) -> bool {
    res.storage
        .iter()
        .flatten()
        .all(|&s| s == StorageCausality::Integral)
}

// ---------------------------------------------------------------- examples

#[test]
fn rc_with_se_on_one_junction() {
    let mut g = G::default();
    let se = g.n("Se", Se);
    let j = g.n("J", One);
    let r = g.r("R", RPreference::None);
    let c = g.n("C", C);
    g.b(se, j);
    g.b(j, r);
    g.b(j, c);
    let res = g.run();
    g.expect(&res, &[("Se-J", "Se"), ("J-R", "J"), ("J-C", "C")]);
    assert_eq!(res.resistor[r], Some(RCausality::SetsFlow));
    assert_eq!(g.storage(&res, "C"), StorageCausality::Integral);
    assert!(res.arbitrary.is_empty() && res.arbitrary_bonds.is_empty());
    assert_eq!(res.steps[0], "Se sets effort on bond Se-J");
}

#[test]
fn series_rlc_all_integral() {
    let mut g = G::default();
    let se = g.n("Se", Se);
    let j = g.n("J", One);
    let r = g.r("R", RPreference::None);
    let i = g.n("L", I);
    let c = g.n("C", C);
    g.b(se, j);
    g.b(j, r);
    g.b(j, i);
    g.b(j, c);
    let res = g.run();
    g.expect(
        &res,
        &[("Se-J", "Se"), ("J-R", "R"), ("J-L", "J"), ("J-C", "C")],
    );
    assert!(all_integral(&res));
    assert!(res.arbitrary.is_empty());
    assert!(res.steps.iter().any(|s| s == "L integral"));
    assert!(res.steps.iter().any(|s| s == "C integral (forced by L)"));
}

#[test]
fn parallel_rlc_on_zero_junction_with_sf() {
    let mut g = G::default();
    let sf = g.n("Sf", Sf);
    let j = g.n("J", Zero);
    let r = g.r("R", RPreference::None);
    let i = g.n("L", I);
    let c = g.n("C", C);
    g.b(sf, j);
    g.b(j, r);
    g.b(j, i);
    g.b(j, c);
    let res = g.run();
    g.expect(
        &res,
        &[("Sf-J", "J"), ("J-R", "J"), ("J-L", "J"), ("J-C", "C")],
    );
    assert!(all_integral(&res));
    assert_eq!(res.resistor[g.idx("R")], Some(RCausality::SetsFlow));
}

#[test]
fn mass_spring_damper() {
    let mut g = G::default();
    let f = g.n("F", Se);
    let j = g.n("v", One);
    let m = g.n("m", I);
    let k = g.n("k", C);
    let b = g.r("b", RPreference::SetsEffort);
    g.b(f, j);
    g.b(j, m);
    g.b(j, k);
    g.b(j, b);
    let res = g.run();
    g.expect(
        &res,
        &[("F-v", "F"), ("v-m", "v"), ("v-k", "k"), ("v-b", "b")],
    );
    assert!(all_integral(&res));
    assert!(res.r_against_preference.is_empty());
}

#[test]
fn two_masses_on_one_junction_one_derivative() {
    let mut g = G::default();
    let f = g.n("F", Se);
    let j = g.n("v", One);
    let m1 = g.n("m1", I);
    let m2 = g.n("m2", I);
    let b = g.r("b", RPreference::None);
    g.b(f, j);
    g.b(j, m1);
    g.b(j, m2);
    g.b(j, b);
    let res = g.run();
    g.expect(
        &res,
        &[("F-v", "F"), ("v-m1", "v"), ("v-m2", "m2"), ("v-b", "b")],
    );
    assert_eq!(g.storage(&res, "m1"), StorageCausality::Integral);
    assert_eq!(g.storage(&res, "m2"), StorageCausality::Derivative);
    let derivs = res
        .storage
        .iter()
        .flatten()
        .filter(|&&s| s == StorageCausality::Derivative)
        .count();
    assert_eq!(derivs, 1);
    assert!(res
        .steps
        .iter()
        .any(|s| s == "m2 derivative (forced by m1)"));
    assert!(res.arbitrary.is_empty());
}

#[test]
fn gear_train_second_inertia_derivative() {
    let mut g = G::default();
    let se = g.n("T", Se);
    let j1 = g.n("w1", One);
    let i1 = g.n("J1", I);
    let tf = g.n("N", TF);
    let j2 = g.n("w2", One);
    let i2 = g.n("J2", I);
    let r = g.r("b", RPreference::None);
    g.b(se, j1);
    g.b(j1, i1);
    g.b(j1, tf);
    g.b(tf, j2);
    g.b(j2, i2);
    g.b(j2, r);
    let res = g.run();
    g.expect(
        &res,
        &[
            ("T-w1", "T"),
            ("w1-J1", "w1"),
            ("w1-N", "N"),
            ("N-w2", "w2"),
            ("w2-J2", "J2"),
            ("w2-b", "b"),
        ],
    );
    assert_eq!(g.storage(&res, "J1"), StorageCausality::Integral);
    assert_eq!(g.storage(&res, "J2"), StorageCausality::Derivative);
}

#[test]
fn dc_motor_all_integral() {
    let mut g = G::default();
    let u = g.n("U", Se);
    let je = g.n("i", One);
    let l = g.n("L", I);
    let ra = g.r("Ra", RPreference::None);
    let gy = g.n("K", GY);
    let jm = g.n("w", One);
    let jj = g.n("J", I);
    let b = g.r("b", RPreference::None);
    g.b(u, je);
    g.b(je, l);
    g.b(je, ra);
    g.b(je, gy);
    g.b(gy, jm);
    g.b(jm, jj);
    g.b(jm, b);
    let res = g.run();
    g.expect(
        &res,
        &[
            ("U-i", "U"),
            ("i-L", "i"),
            ("i-Ra", "Ra"),
            ("i-K", "K"),
            ("K-w", "K"),
            ("w-J", "w"),
            ("w-b", "b"),
        ],
    );
    assert!(all_integral(&res));
    assert!(res.arbitrary.is_empty() && res.arbitrary_bonds.is_empty());
}

#[test]
fn dc_motor_with_shaft_compliance_on_zero_junction() {
    // Se-1(L,Ra)-GY-0(C)-1(J,b)
    let mut g = G::default();
    let u = g.n("U", Se);
    let je = g.n("i", One);
    let l = g.n("L", I);
    let ra = g.r("Ra", RPreference::None);
    let gy = g.n("K", GY);
    let z = g.n("T", Zero);
    let c = g.n("Cs", C);
    let jm = g.n("w", One);
    let jj = g.n("J", I);
    let b = g.r("b", RPreference::None);
    g.b(u, je);
    g.b(je, l);
    g.b(je, ra);
    g.b(je, gy);
    g.b(gy, z);
    g.b(z, c);
    g.b(z, jm);
    g.b(jm, jj);
    g.b(jm, b);
    let res = g.run();
    g.expect(
        &res,
        &[
            ("U-i", "U"),
            ("i-L", "i"),
            ("i-Ra", "Ra"),
            ("i-K", "K"),
            ("K-T", "K"),
            ("T-Cs", "T"),
            ("T-w", "T"),
            ("w-J", "w"),
            ("w-b", "b"),
        ],
    );
    assert_eq!(g.storage(&res, "L"), StorageCausality::Integral);
    assert_eq!(g.storage(&res, "Cs"), StorageCausality::Derivative);
    assert_eq!(g.storage(&res, "J"), StorageCausality::Integral);
    assert!(res.steps.iter().any(|s| s == "Cs derivative (forced by L)"));
}

#[test]
fn r_r_loop_all_integral_one_r_arbitrary() {
    // Se-1(I m)-0(R b1)-1(R b2)-0(C)-Sf
    let mut g = G::default();
    let se = g.n("Se", Se);
    let j1 = g.n("J1", One);
    let m = g.n("m", I);
    let j2 = g.n("J2", Zero);
    let b1 = g.r("b1", RPreference::None);
    let j3 = g.n("J3", One);
    let b2 = g.r("b2", RPreference::None);
    let j4 = g.n("J4", Zero);
    let c = g.n("C", C);
    let sf = g.n("Sf", Sf);
    g.b(se, j1);
    g.b(j1, m);
    g.b(j1, j2);
    g.b(j2, b1);
    g.b(j2, j3);
    g.b(j3, b2);
    g.b(j3, j4);
    g.b(j4, c);
    g.b(sf, j4);
    let res = g.run();
    g.expect(
        &res,
        &[
            ("Se-J1", "Se"),
            ("J1-m", "J1"),
            ("J1-J2", "J2"),
            ("J2-b1", "J2"),
            ("J2-J3", "J3"),
            ("J3-b2", "b2"),
            ("J3-J4", "J4"),
            ("J4-C", "C"),
            ("Sf-J4", "J4"),
        ],
    );
    assert!(all_integral(&res));
    assert_eq!(res.arbitrary, vec![b1]);
    assert!(res.arbitrary_bonds.is_empty());
    assert_eq!(res.resistor[b1], Some(RCausality::SetsFlow));
    assert_eq!(res.resistor[b2], Some(RCausality::SetsEffort));
    assert!(res
        .steps
        .iter()
        .any(|s| s == "b2 sets effort (forced by b1)"));
}

#[test]
fn r_preference_is_honoured_in_a_loop() {
    // Same loop, b1 prefers to set effort: then b2 is forced to set flow.
    let mut g = G::default();
    let se = g.n("Se", Se);
    let j1 = g.n("J1", One);
    let m = g.n("m", I);
    let j2 = g.n("J2", Zero);
    let b1 = g.r("b1", RPreference::SetsEffort);
    let j3 = g.n("J3", One);
    let b2 = g.r("b2", RPreference::SetsEffort);
    let j4 = g.n("J4", Zero);
    let c = g.n("C", C);
    let sf = g.n("Sf", Sf);
    g.b(se, j1);
    g.b(j1, m);
    g.b(j1, j2);
    g.b(j2, b1);
    g.b(j2, j3);
    g.b(j3, b2);
    g.b(j3, j4);
    g.b(j4, c);
    g.b(sf, j4);
    let res = g.run();
    assert_eq!(res.arbitrary, vec![b1]);
    assert_eq!(res.resistor[b1], Some(RCausality::SetsEffort));
    assert_eq!(res.resistor[b2], Some(RCausality::SetsFlow));
    assert_eq!(res.r_against_preference, vec![b2]);
}

#[test]
fn r_without_preference_avoids_forcing_others_against_theirs() {
    // As the loop above, but only b2 has a preference (sets flow): the free
    // choice for b1 must then be "sets effort" so that b2 gets what it wants.
    let mut g = G::default();
    let se = g.n("Se", Se);
    let j1 = g.n("J1", One);
    let m = g.n("m", I);
    let j2 = g.n("J2", Zero);
    let b1 = g.r("b1", RPreference::None);
    let j3 = g.n("J3", One);
    let b2 = g.r("b2", RPreference::SetsFlow);
    let j4 = g.n("J4", Zero);
    let c = g.n("C", C);
    let sf = g.n("Sf", Sf);
    g.b(se, j1);
    g.b(j1, m);
    g.b(j1, j2);
    g.b(j2, b1);
    g.b(j2, j3);
    g.b(j3, b2);
    g.b(j3, j4);
    g.b(j4, c);
    g.b(sf, j4);
    let res = g.run();
    assert_eq!(res.resistor[b1], Some(RCausality::SetsEffort));
    assert_eq!(res.resistor[b2], Some(RCausality::SetsFlow));
    assert!(res.r_against_preference.is_empty());
}

#[test]
fn hydraulic_cylinder() {
    // Sf-0(C)-TF-1(I,R)
    let mut g = G::default();
    let q = g.n("Q", Sf);
    let p = g.n("p", Zero);
    let c = g.n("Coil", C);
    let a = g.n("A", TF);
    let v = g.n("v", One);
    let m = g.n("m", I);
    let r = g.r("b", RPreference::None);
    g.b(q, p);
    g.b(p, c);
    g.b(p, a);
    g.b(a, v);
    g.b(v, m);
    g.b(v, r);
    let res = g.run();
    g.expect(
        &res,
        &[
            ("Q-p", "p"),
            ("p-Coil", "Coil"),
            ("p-A", "p"),
            ("A-v", "A"),
            ("v-m", "v"),
            ("v-b", "b"),
        ],
    );
    assert!(all_integral(&res));
}

#[test]
fn junction_only_loop_gets_arbitrary_bond() {
    // Se-1a; 1a and 0b joined by two parallel bonds; 0b has a C.
    // Step 2 settles C; 1a then needs exactly one of the two parallel bonds
    // to carry its effort: a free choice on a junction-junction bond.
    let mut g = G::default();
    let se = g.n("Se", Se);
    let a = g.n("A", One);
    let z = g.n("Z", Zero);
    let c = g.n("C", C);
    g.b(se, a);
    g.b(a, z);
    g.bonds.push(CausalBond::new("A-Z'", a, z));
    g.b(z, c);
    let res = g.run();
    // Integral C would give Z's effort to both parallel bonds, so A would
    // receive effort on all three of its bonds: rolled back to derivative.
    assert_eq!(g.storage(&res, "C"), StorageCausality::Derivative);
    assert!(res.steps.iter().any(|s| s.starts_with(
        "C derivative (the other choice would lead to a causal conflict at 1-junction A"
    )));
    assert_eq!(res.arbitrary_bonds, vec![1]);
    g.expect(
        &res,
        &[("Se-A", "Se"), ("A-Z", "A"), ("A-Z'", "Z"), ("Z-C", "Z")],
    );
}
