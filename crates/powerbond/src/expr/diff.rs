//! Symbolic differentiation of [`Pool`] expressions: partial derivatives of whole DAGs at
//! once (every node's derivative computed once, in id order, without recursion).

use super::{fx_map, Func1, Func2, FxHashMap, LookupTable, Node, Pool, Var, E};

impl Pool {
    /// Symbolic partial derivative d e / d v.
    ///
    /// Non-smooth primitives get their one-sided (almost everywhere) derivative:
    /// d|x| = sign(x) dx, d max(a, b) = (a > b ? da : db), and so on; steps and signs
    /// have derivative 0.
    pub fn diff(&mut self, e: E, v: Var) -> E {
        self.diff_many(&[e], v)[0]
    }

    /// Partial derivatives of several expressions with respect to one variable, sharing work.
    pub fn diff_many(&mut self, roots: &[E], v: Var) -> Vec<E> {
        let order = self.reachable(roots);
        let mut d: FxHashMap<E, E> = fx_map(order.len());
        let zero = self.c(0.0);
        let one = self.c(1.0);
        for e in order {
            let n = self.node(e);
            let dd = |x: E| d[&x];
            let r = match n {
                Node::Const(_) => zero,
                Node::Var(w) => {
                    if w == v {
                        one
                    } else {
                        zero
                    }
                }
                Node::Add(a, b) => {
                    let (da, db) = (dd(a), dd(b));
                    self.add(da, db)
                }
                Node::Mul(a, b) => {
                    let (da, db) = (dd(a), dd(b));
                    let t1 = self.mul(da, b);
                    let t2 = self.mul(a, db);
                    self.add(t1, t2)
                }
                Node::Div(a, b) => {
                    // (a/b)' = (a' - (a/b) b') / b
                    let (da, db) = (dd(a), dd(b));
                    if self.is_const(db, 0.0) {
                        self.div(da, b)
                    } else {
                        let t = self.mul(e, db);
                        let num = self.sub(da, t);
                        self.div(num, b)
                    }
                }
                Node::Pow(a, b) => {
                    let (da, db) = (dd(a), dd(b));
                    if self.is_const(db, 0.0) {
                        // b a^(b-1) a'
                        let bm1 = match self.as_const(b) {
                            Some(bv) => self.c(bv - 1.0),
                            None => {
                                let one = self.c(1.0);
                                self.sub(b, one)
                            }
                        };
                        let p = self.pow(a, bm1);
                        let t = self.mul(b, p);
                        self.mul(t, da)
                    } else {
                        // a^b (b' ln a + b a'/a)
                        let la = self.f1(Func1::Ln, a);
                        let t1 = self.mul(db, la);
                        let q = self.div(da, a);
                        let t2 = self.mul(b, q);
                        let s = self.add(t1, t2);
                        self.mul(e, s)
                    }
                }
                Node::F1(f, a) => {
                    let da = dd(a);
                    if self.is_const(da, 0.0) {
                        zero
                    } else {
                        let g = self.d_f1(f, a, e);
                        self.mul(g, da)
                    }
                }
                Node::F2(f, a, b) => {
                    let (da, db) = (dd(a), dd(b));
                    match f {
                        Func2::Max => {
                            let c = self.sub(a, b);
                            self.if_pos(c, da, db)
                        }
                        Func2::Min => {
                            let c = self.sub(b, a);
                            self.if_pos(c, da, db)
                        }
                        Func2::Atan2 => {
                            // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2)
                            let t1 = self.mul(b, da);
                            let t2 = self.mul(a, db);
                            let num = self.sub(t1, t2);
                            let aa = self.mul(a, a);
                            let bb = self.mul(b, b);
                            let den = self.add(aa, bb);
                            self.div(num, den)
                        }
                        Func2::Sroot => {
                            // s = x (x^2 + d^2)^(-1/4)
                            // ds/dx = (x^2/2 + d^2) (x^2 + d^2)^(-5/4)
                            // ds/dd = -x d / 2 (x^2 + d^2)^(-5/4)
                            let xx = self.mul(a, a);
                            let d2 = self.mul(b, b);
                            let w = self.add(xx, d2);
                            let w54 = self.powf(w, -1.25);
                            let half = self.c(0.5);
                            let hx = self.mul(half, xx);
                            let gx0 = self.add(hx, d2);
                            let gx = self.mul(gx0, w54);
                            let mut r = self.mul(gx, da);
                            if !self.is_const(db, 0.0) {
                                let xd = self.mul(a, b);
                                let mh = self.c(-0.5);
                                let t = self.mul(mh, xd);
                                let gd = self.mul(t, w54);
                                let t2 = self.mul(gd, db);
                                r = self.add(r, t2);
                            }
                            r
                        }
                    }
                }
                Node::Clamp(x, lo, hi) => {
                    let (dx, dlo, dhi) = (dd(x), dd(lo), dd(hi));
                    // x < lo -> dlo; x > hi -> dhi; else dx
                    let above = self.sub(x, hi);
                    let inner = self.if_pos(above, dhi, dx);
                    let below = self.sub(lo, x);
                    self.if_pos(below, dlo, inner)
                }
                Node::IfPos(c, a, b) => {
                    let (da, db) = (dd(a), dd(b));
                    self.if_pos(c, da, db)
                }
                Node::Table(t, a) => {
                    let da = dd(a);
                    if self.is_const(da, 0.0) {
                        zero
                    } else {
                        let st = self.slope_table(t);
                        let s = self.table_lookup(st, a);
                        self.mul(s, da)
                    }
                }
            };
            d.insert(e, r);
        }
        roots.iter().map(|r| d[r]).collect()
    }

    /// A step table holding the slopes of table `t` (its derivative).
    fn slope_table(&mut self, t: u32) -> u32 {
        if let Some(&s) = self.slope_tables.get(&t) {
            return s;
        }
        let tab = self.tables[t as usize].clone();
        // Represent the piecewise-constant slope as a fine piecewise-linear table:
        // two points per segment, just inside its ends.
        let mut x = Vec::new();
        let mut y = Vec::new();
        for k in 1..tab.x.len() {
            let (x0, x1) = (tab.x[k - 1], tab.x[k]);
            let s = (tab.y[k] - tab.y[k - 1]) / (x1 - x0);
            let eps = (x1 - x0) * 1e-9;
            x.push(x0 + eps);
            y.push(s);
            x.push(x1 - eps);
            y.push(s);
        }
        let idx = self.add_table(LookupTable { x, y });
        self.slope_tables.insert(t, idx);
        idx
    }

    /// d f(a) / d a, given the node `e = f(a)` for reuse.
    fn d_f1(&mut self, f: Func1, a: E, e: E) -> E {
        match f {
            Func1::Neg => self.c(-1.0),
            Func1::Sin => self.f1(Func1::Cos, a),
            Func1::Cos => {
                let s = self.f1(Func1::Sin, a);
                self.neg(s)
            }
            Func1::Tan => {
                // 1 + tan^2
                let one = self.c(1.0);
                let t2 = self.mul(e, e);
                self.add(one, t2)
            }
            Func1::Exp => e,
            Func1::Ln => {
                let one = self.c(1.0);
                self.div(one, a)
            }
            Func1::Sqrt => {
                let two = self.c(2.0);
                let den = self.mul(two, e);
                let one = self.c(1.0);
                self.div(one, den)
            }
            Func1::Abs => self.f1(Func1::Sign, a),
            Func1::Sign | Func1::Step => self.c(0.0),
            Func1::Tanh => {
                let one = self.c(1.0);
                let t2 = self.mul(e, e);
                self.sub(one, t2)
            }
            Func1::Atan => {
                let one = self.c(1.0);
                let a2 = self.mul(a, a);
                let den = self.add(one, a2);
                self.div(one, den)
            }
            Func1::Asin | Func1::Acos => {
                let one = self.c(1.0);
                let a2 = self.mul(a, a);
                let r = self.sub(one, a2);
                let s = self.f1(Func1::Sqrt, r);
                let q = self.div(one, s);
                if f == Func1::Asin {
                    q
                } else {
                    self.neg(q)
                }
            }
            Func1::Sinh => self.f1(Func1::Cosh, a),
            Func1::Cosh => self.f1(Func1::Sinh, a),
        }
    }
}
