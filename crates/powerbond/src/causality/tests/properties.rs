//! Random graphs against brute force, backtracking, the worked example's log.

use super::*;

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
