use super::*;
use std::time::{Duration, Instant};

use NodeKind::{One, Se, Sf, Zero, C, GY, I, R, TF};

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

// ---------------------------------------------------------------- errors

#[test]
fn conflict_two_se_on_zero_junction() {
    let mut g = G::default();
    let s1 = g.n("Se1", Se);
    let s2 = g.n("Se2", Se);
    let j = g.n("J0", Zero);
    let c = g.n("C", C);
    g.b(s1, j);
    g.b(s2, j);
    g.b(j, c);
    let e = g.err();
    assert_eq!(
        e,
        CausalityError::Conflict {
            site: ConflictSite::Node {
                name: "J0".into(),
                kind: Zero
            },
            problem: ConflictProblem::ImposeEffort,
            elements: vec!["Se1".into(), "Se2".into()],
        }
    );
    let msg = e.to_string();
    assert!(
        msg.starts_with("causal conflict at 0-junction J0: Se1 and Se2 both impose effort"),
        "{msg}"
    );
}

#[test]
fn conflict_two_sf_on_one_junction() {
    let mut g = G::default();
    let s1 = g.n("Sf1", Sf);
    let j = g.n("J1", One);
    let s2 = g.n("Sf2", Sf);
    let r = g.r("R", RPreference::None);
    g.b(s1, j);
    g.b(j, s2);
    g.b(j, r);
    let msg = g.err().to_string();
    assert!(
        msg.starts_with("causal conflict at 1-junction J1: Sf1 and Sf2 both impose flow"),
        "{msg}"
    );
}

#[test]
fn conflict_se_bonded_to_se() {
    let mut g = G::default();
    let s1 = g.n("Se1", Se);
    let s2 = g.n("Se2", Se);
    g.b(s1, s2);
    let e = g.err();
    assert!(matches!(
        &e,
        CausalityError::Conflict { site: ConflictSite::Bond { name }, elements, .. }
            if name == "Se1-Se2" && elements == &["Se1".to_string(), "Se2".to_string()]
    ));
    assert!(e
        .to_string()
        .starts_with("causal conflict at bond Se1-Se2: Se1 and Se2 both impose effort"));
}

#[test]
fn se_bonded_to_sf_is_fine() {
    let mut g = G::default();
    let s1 = g.n("Se1", Se);
    let s2 = g.n("Sf1", Sf);
    g.b(s2, s1);
    let res = g.run();
    g.expect(&res, &[("Sf1-Se1", "Se1")]);
}

#[test]
fn conflict_far_apart_names_both_sources() {
    // Se1-0(Z1)-TF-0(Z2, C)-Se2: Se1's effort reaches Z2 through Z1 and the
    // TF, where it meets Se2's.
    let mut g = G::default();
    let s1 = g.n("Se1", Se);
    let z1 = g.n("Z1", Zero);
    let t = g.n("T", TF);
    let z2 = g.n("Z2", Zero);
    let s2 = g.n("Se2", Se);
    let c = g.n("C", C);
    g.b(s1, z1);
    g.b(z1, t);
    g.b(t, z2);
    g.b(s2, z2);
    g.b(z2, c);
    let msg = g.err().to_string();
    assert!(msg.contains("Se1 and Se2 both impose effort"), "{msg}");
}

#[test]
fn conflict_at_gyrator() {
    // Se-GY-Sf: the GY needs the same on both sides.
    let mut g = G::default();
    let s1 = g.n("Se1", Se);
    let gy = g.n("G", GY);
    let s2 = g.n("Sf1", Sf);
    g.b(s1, gy);
    g.b(gy, s2);
    let msg = g.err().to_string();
    assert!(
        msg.starts_with(
            "causal conflict at GY G: Se1 imposes effort on one bond and Sf1 imposes flow"
        ),
        "{msg}"
    );
}

#[test]
fn arity_errors() {
    let mut g = G::default();
    let se = g.n("Se", Se);
    let j = g.n("J", One);
    let t = g.n("T1", TF);
    let a = g.n("A", One);
    let b = g.n("B", One);
    g.b(se, j);
    g.b(j, t);
    g.b(t, a);
    g.b(t, b);
    assert_eq!(
        g.err().to_string(),
        "TF T1 must have exactly 2 bonds, found 3"
    );

    let mut g = G::default();
    let se = g.n("Se", Se);
    let c = g.n("C1", C);
    let j = g.n("J", One);
    g.b(se, j);
    g.b(c, j);
    g.b(j, c);
    assert_eq!(
        g.err().to_string(),
        "C C1 must have exactly 1 bond, found 2"
    );

    let mut g = G::default();
    g.n("J0", Zero);
    assert_eq!(
        g.err().to_string(),
        "0-junction J0 must have at least 1 bond, found 0"
    );

    let mut g = G::default();
    g.n("R1", R);
    assert_eq!(
        g.err().to_string(),
        "R R1 must have exactly 1 bond, found 0"
    );
}

#[test]
fn bad_bond_ends() {
    let nodes = vec![CausalNode::new("J", One)];
    let bonds = vec![CausalBond::new("b1", 0, 3)];
    assert_eq!(
        assign(&nodes, &bonds),
        Err(CausalityError::BadBondEnd {
            bond: "b1".into(),
            index: 3,
            node_count: 1
        })
    );
    let bonds = vec![CausalBond::new("b1", 0, 0)];
    assert_eq!(
        assign(&nodes, &bonds).map_err(|e| e.to_string()),
        Err("bond b1 connects J to itself".to_string())
    );
}

#[test]
fn empty_graph() {
    let res = assign(&[], &[]).unwrap_or_else(|e| panic!("{e}"));
    assert!(res.effort_setter.is_empty() && res.steps.is_empty());
}

// ---------------------------------------------------------------- performance

#[test]
fn long_chain_of_junctions_is_fast() {
    // Se-1(I)-0(C)-1(I)-0(C)-... with 10_000 junctions.
    let n = 10_000;
    let mut g = G::default();
    let se = g.n("Se", Se);
    let mut prev = se;
    for k in 0..n {
        let (jk, sk) = if k % 2 == 0 { (One, I) } else { (Zero, C) };
        let j = g.n(&format!("J{k}"), jk);
        let s = g.n(&format!("S{k}"), sk);
        g.b(prev, j);
        g.b(j, s);
        prev = j;
    }
    let start = Instant::now();
    let res = assign(&g.nodes, &g.bonds).unwrap_or_else(|e| panic!("{e}"));
    let took = start.elapsed();
    assert!(took < Duration::from_secs(5), "took {took:?}");
    assert!(valid(&g.nodes, &g.bonds, &res.effort_setter));
    assert!(all_integral(&res));
    assert_eq!(res.storage.iter().flatten().count(), n);
}

#[test]
fn large_star_is_fast() {
    // One 0-junction with 20_000 capacitors and one Sf: one integral, the rest
    // derivative; and a 1-junction with 20_000 masses.
    for (jk, sk, src) in [(Zero, C, Sf), (One, I, Se)] {
        let n = 20_000;
        let mut g = G::default();
        let j = g.n("J", jk);
        let s = g.n("src", src);
        g.b(s, j);
        for k in 0..n {
            let e = g.n(&format!("S{k}"), sk);
            g.b(j, e);
        }
        let start = Instant::now();
        let res = assign(&g.nodes, &g.bonds).unwrap_or_else(|e| panic!("{e}"));
        let took = start.elapsed();
        assert!(took < Duration::from_secs(5), "took {took:?}");
        assert!(valid(&g.nodes, &g.bonds, &res.effort_setter));
        let integral = res
            .storage
            .iter()
            .flatten()
            .filter(|&&s| s == StorageCausality::Integral)
            .count();
        assert_eq!(integral, 1);
        assert_eq!(res.storage[2], Some(StorageCausality::Integral));
    }
}

// ---------------------------------------------------------------- properties

/// xorshift64*: deterministic, no dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, num: usize, den: usize) -> bool {
        self.below(den) < num
    }
}

/// A random bond graph: a tree of junctions (with TF/GY on some edges),
/// optionally extra junction-junction bonds (loops), and one-ports.
fn random_graph(rng: &mut Rng, loops: bool, sources: bool) -> G {
    let mut g = G::default();
    let nj = 1 + rng.below(5);
    let mut junctions = Vec::new();
    let link = |g: &mut G, rng: &mut Rng, a: usize, b: usize| {
        let (a, b) = if rng.chance(1, 2) { (a, b) } else { (b, a) };
        match rng.below(6) {
            0 => {
                let t = g.n(&format!("TF{}", g.nodes.len()), TF);
                g.b(a, t);
                g.b(t, b);
            }
            1 => {
                let t = g.n(&format!("GY{}", g.nodes.len()), GY);
                g.b(a, t);
                g.b(t, b);
            }
            _ => {
                g.b(a, b);
            }
        }
    };
    for k in 0..nj {
        let kind = if rng.chance(1, 2) { Zero } else { One };
        let j = g.n(&format!("J{k}"), kind);
        if k > 0 {
            let parent = junctions[rng.below(k)];
            link(&mut g, rng, parent, j);
        }
        junctions.push(j);
    }
    if loops && nj > 1 {
        for _ in 0..rng.below(3) {
            let a = junctions[rng.below(nj)];
            let b = junctions[rng.below(nj)];
            if a != b {
                link(&mut g, rng, a, b);
            }
        }
    }
    for &j in &junctions {
        let count = rng.below(3);
        let has_bond = g.bonds.iter().any(|b| b.from == j || b.to == j);
        let count = if has_bond { count } else { count.max(1) };
        for _ in 0..count {
            let pick = if sources {
                rng.below(7)
            } else {
                2 + rng.below(5)
            };
            let name = format!("E{}", g.nodes.len());
            let e = match pick {
                0 => g.n(&name, Se),
                1 => g.n(&name, Sf),
                2 | 3 => g.n(&name, C),
                4 | 5 => g.n(&name, I),
                _ => {
                    let pref = match rng.below(3) {
                        0 => RPreference::None,
                        1 => RPreference::SetsEffort,
                        _ => RPreference::SetsFlow,
                    };
                    g.r(&name, pref)
                }
            };
            if rng.chance(1, 2) {
                g.b(j, e);
            } else {
                g.b(e, j);
            }
        }
    }
    g
}

/// Whether any causal assignment satisfies every constraint (brute force).
fn feasible(g: &G) -> bool {
    let nb = g.bonds.len();
    (0u64..(1 << nb)).any(|mask| {
        let setters: Vec<EffortSetter> = (0..nb)
            .map(|b| {
                if mask >> b & 1 == 1 {
                    EffortSetter::From
                } else {
                    EffortSetter::To
                }
            })
            .collect();
        valid(&g.nodes, &g.bonds, &setters)
    })
}

#[test]
fn random_graphs_satisfy_every_rule() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let mut ok = 0;
    let mut conflicts = 0;
    let mut unassignable = 0;
    for case in 0..1500 {
        let loops = case % 3 == 2;
        let sources = case % 2 == 0;
        let g = random_graph(&mut rng, loops, sources);
        let small = g.bonds.len() <= 14;
        match assign(&g.nodes, &g.bonds) {
            Ok(res) => {
                ok += 1;
                assert!(
                    valid(&g.nodes, &g.bonds, &res.effort_setter),
                    "case {case}: invalid result"
                );
                check_result_fields(&g.nodes, &g.bonds, &res);
                // Determinism.
                assert_eq!(assign(&g.nodes, &g.bonds), Ok(res));
            }
            Err(e @ CausalityError::Conflict { .. }) => {
                conflicts += 1;
                // Conflicts come from forced propagation: truly infeasible.
                if small {
                    assert!(!feasible(&g), "case {case}: {e} but a solution exists");
                }
            }
            Err(e @ CausalityError::Unassignable { .. }) => {
                unassignable += 1;
                // Propagation is incomplete only when there are loops.
                assert!(loops, "case {case}: {e} in a tree");
                // The search behind the free choices is complete on small
                // graphs: it gives up only when nothing works.
                if small {
                    assert!(!feasible(&g), "case {case}: {e} but a solution exists");
                }
            }
            Err(e) => panic!("case {case}: unexpected error {e}"),
        }
        // SCAP succeeds whenever a solution exists.
        if small {
            assert_eq!(
                assign(&g.nodes, &g.bonds).is_ok(),
                feasible(&g),
                "case {case}"
            );
        }
    }
    assert!(ok > 300, "only {ok} successful cases");
    assert!(conflicts > 50, "only {conflicts} conflicts");
    assert!(unassignable > 5, "only {unassignable} unassignable");
}

#[test]
fn backtracks_when_an_integral_choice_leaves_no_causality() {
    // J1(1) carries Se and C and is joined to J0(1) directly and through a
    // GY. Integral C propagates without contradiction, but then the loop
    // J1-J0-GY-J1 has no valid causality: the search revises C to derivative.
    let mut g = G::default();
    let j0 = g.n("J0", One);
    let j1 = g.n("J1", One);
    let gy = g.n("G", GY);
    let c = g.n("C", C);
    let se = g.n("Se", Se);
    g.b(j1, j0);
    g.b(j0, gy);
    g.b(gy, j1);
    g.b(j1, c);
    g.b(se, j1);
    let res = g.run();
    assert_eq!(g.storage(&res, "C"), StorageCausality::Derivative);
    g.expect(
        &res,
        &[
            ("J1-J0", "J0"),
            ("J0-G", "G"),
            ("G-J1", "G"),
            ("J1-C", "J1"),
            ("Se-J1", "Se"),
        ],
    );
    assert!(
        res.steps
            .iter()
            .any(|s| s.starts_with("C derivative (revised: the other choice left no causality")),
        "{:#?}",
        res.steps
    );
}

#[test]
fn structurally_inconsistent_loop_is_unassignable() {
    // A GY whose two bonds are the only bonds of one 1-junction: the
    // junction would set the effort on both or on neither. Nothing is forced
    // by propagation, the search finds that no choice works.
    let mut g = G::default();
    let j = g.n("J", One);
    let gy = g.n("G", GY);
    g.b(j, gy);
    g.b(gy, j);
    let e = g.err();
    assert!(matches!(e, CausalityError::Unassignable { .. }), "{e}");
    assert!(
        e.to_string()
            .starts_with("no causality can be assigned to "),
        "{e}"
    );
}

#[test]
fn worked_example_log() {
    // The example of docs/causality.md.
    let mut g = G::default();
    let f = g.n("F", Se);
    let j = g.n("v", One);
    let m1 = g.n("m1", I);
    let m2 = g.n("m2", I);
    let b = g.r("b", RPreference::SetsEffort);
    g.b(f, j);
    g.b(j, m1);
    g.b(j, m2);
    g.b(j, b);
    let res = g.run();
    assert_eq!(
        res.steps,
        vec![
            "F sets effort on bond F-v",
            "m1 integral",
            "propagated through 1-junction v: m2 sets effort on bond v-m2",
            "propagated through 1-junction v: b sets effort on bond v-b",
            "m2 derivative (forced by m1)",
            "b sets effort (forced by m1)",
        ]
    );
}
