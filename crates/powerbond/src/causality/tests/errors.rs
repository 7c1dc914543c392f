//! Errors (conflicts, arity, bond ends) and the speed on large graphs.

use super::*;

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
