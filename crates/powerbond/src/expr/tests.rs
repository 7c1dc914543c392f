use super::*;

fn fd(pool: &Pool, e: E, v: Var, at: &dyn Fn(Var) -> f64) -> f64 {
    let h = 1e-6 * at(v).abs().max(1.0);
    let plus = |w: Var| if w == v { at(w) + h } else { at(w) };
    let minus = |w: Var| if w == v { at(w) - h } else { at(w) };
    (pool.eval(e, &plus) - pool.eval(e, &minus)) / (2.0 * h)
}

#[test]
fn hash_consing_shares_nodes() {
    let mut p = Pool::new();
    let x = p.var(Var::State(0));
    let y = p.var(Var::State(1));
    let a = p.add(x, y);
    let b = p.add(y, x);
    assert_eq!(a, b);
    let n = p.len();
    let _ = p.mul(a, b);
    let _ = p.mul(b, a);
    assert_eq!(p.len(), n + 1);
}

#[test]
fn simplification_rules() {
    let mut p = Pool::new();
    let x = p.var(Var::State(0));
    let zero = p.c(0.0);
    let one = p.c(1.0);
    assert_eq!(p.add(x, zero), x);
    assert_eq!(p.mul(x, one), x);
    let m0 = p.mul(x, zero);
    assert!(p.is_const(m0, 0.0));
    let s0 = p.sub(x, x);
    assert!(p.is_const(s0, 0.0));
    let nx = p.neg(x);
    assert_eq!(p.neg(nx), x);
    let two = p.c(2.0);
    let three = p.c(3.0);
    let m6 = p.mul(two, three);
    assert!(p.is_const(m6, 6.0));
    let p8 = p.pow(two, three);
    assert!(p.is_const(p8, 8.0));
    let c = p.if_pos(one, x, two);
    assert_eq!(c, x);
}

#[test]
fn derivatives_match_finite_differences() {
    let mut p = Pool::new();
    let x = p.var(Var::State(0));
    let y = p.var(Var::State(1));
    let d = p.c(1e4);
    let xy = p.mul(x, y);
    let s = p.f1(Func1::Sin, xy);
    let ex = p.f1(Func1::Exp, y);
    let q = p.div(s, ex);
    let sq = p.f2(Func2::Sroot, x, d);
    let tot = p.add(q, sq);
    let pw = p.pow(x, y);
    let tot = p.add(tot, pw);
    let at2 = p.f2(Func2::Atan2, y, x);
    let tot = p.add(tot, at2);
    let th = p.f1(Func1::Tanh, x);
    let tot = p.mul(tot, th);
    let at = |v: Var| match v {
        Var::State(0) => 1.3,
        Var::State(1) => 0.7,
        _ => 0.0,
    };
    for v in [Var::State(0), Var::State(1)] {
        let de = p.diff(tot, v);
        let exact = p.eval(de, &at);
        let approx = fd(&p, tot, v, &at);
        assert!(
            (exact - approx).abs() < 1e-6 * (1.0 + exact.abs()),
            "{v:?}: {exact} vs {approx}"
        );
    }
}

#[test]
fn sroot_is_smooth_and_finite_at_zero() {
    let mut p = Pool::new();
    let x = p.var(Var::State(0));
    let d = p.c(1e4);
    let s = p.f2(Func2::Sroot, x, d);
    let ds = p.diff(s, Var::State(0));
    let at0 = |_: Var| 0.0;
    let slope = p.eval(ds, &at0);
    assert!((slope - 1.0 / 100.0).abs() < 1e-15);
    // far from zero it tends to the square root
    let at = |_: Var| 7e6;
    let v = p.eval(s, &at);
    assert!((v / 7e6f64.sqrt() - 1.0).abs() < 1e-6);
    for xv in [-1e5, -1e4, -1.0, 1.0, 1e4, 1e5] {
        let at = move |_: Var| xv;
        let ex = p.eval(ds, &at);
        let fdv = fd(&p, s, Var::State(0), &at);
        assert!((ex - fdv).abs() < 1e-6 * ex.abs(), "{xv}: {ex} {fdv}");
    }
}

#[test]
fn nonsmooth_derivatives() {
    let mut p = Pool::new();
    let x = p.var(Var::State(0));
    let lo = p.c(-1.0);
    let hi = p.c(1.0);
    let c = p.clamp(x, lo, hi);
    let dc = p.diff(c, Var::State(0));
    for (xv, want) in [(-2.0, 0.0), (0.3, 1.0), (2.0, 0.0)] {
        assert_eq!(p.eval(dc, &|_| xv), want);
    }
    let zero = p.c(0.0);
    let m = p.max(x, zero);
    let dm = p.diff(m, Var::State(0));
    assert_eq!(p.eval(dm, &|_| 2.0), 1.0);
    assert_eq!(p.eval(dm, &|_| -2.0), 0.0);
    let sw = p.switching_functions(&[c, m]);
    assert_eq!(sw.len(), 3);
}

#[test]
fn tables_interpolate_and_differentiate() {
    let mut p = Pool::new();
    let t = p.add_table(LookupTable {
        x: vec![0.0, 1.0, 3.0],
        y: vec![0.0, 2.0, 0.0],
    });
    let x = p.var(Var::Time);
    let e = p.table_lookup(t, x);
    assert_eq!(p.eval(e, &|_| 0.5), 1.0);
    assert_eq!(p.eval(e, &|_| 2.0), 1.0);
    assert_eq!(p.eval(e, &|_| 5.0), 0.0);
    let d = p.diff(e, Var::Time);
    assert!((p.eval(d, &|_| 0.5) - 2.0).abs() < 1e-12);
    assert!((p.eval(d, &|_| 2.0) + 1.0).abs() < 1e-12);
}

#[test]
fn substitution_rebuilds_shared_nodes() {
    let mut p = Pool::new();
    let x = p.var(Var::Unknown(0));
    let y = p.var(Var::State(0));
    let a = p.mul(x, y);
    let b = p.add(a, a);
    let three = p.c(3.0);
    let r = p.replace(b, Var::Unknown(0), three);
    assert!(!p.depends_on(r, |v| matches!(v, Var::Unknown(_))));
    assert_eq!(p.eval(r, &|_| 2.0), 12.0);
}

#[test]
fn deep_chains_need_no_recursion() {
    let mut p = Pool::new();
    let x = p.var(Var::State(0));
    let mut e = x;
    let k = p.c(1.000001);
    for _ in 0..200_000 {
        e = p.mul(e, k);
        e = p.add(e, x);
    }
    let d = p.diff(e, Var::State(0));
    let v = p.eval(d, &|_| 1.0);
    assert!(v.is_finite() && v > 200_000.0);
}
