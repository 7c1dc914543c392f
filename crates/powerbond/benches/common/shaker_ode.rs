//! The simplified shaker (spec `shaker.md`, sections 2-6) written as a plain, hand-coded
//! ODE straight from the spec, shared by `tests/shaker_reference.rs` (an independent
//! reference for the bond-graph model) and `benches/shaker.rs` (the cost of going through
//! the bond graph, and the same equations for the CVODE and scipy comparisons, which
//! `bench/cvode/shaker_cvode.c` and `bench/scipy/shaker_scipy.py` transcribe).
//!
//! States (nine, as in the bond-graph model): `i` (coil current), `x_v`, `x_v'` (spool),
//! `p_A`, `p_B`, `x`, `v`, `z_e` (error filter of the PID) and the PID integral.
#![allow(dead_code)]

use std::f64::consts::PI;
/// Number of states of the reference.
pub const N: usize = 9;
pub type State = [f64; N];

// State indices.
pub const I: usize = 0;
pub const XV: usize = 1;
pub const XVD: usize = 2;
pub const PA: usize = 3;
pub const PB: usize = 4;
pub const X: usize = 5;
pub const V: usize = 6;
pub const ZE: usize = 7;
pub const INT: usize = 8;

/// Every parameter of the simplified model (spec sections 1-6), SI units.
#[derive(Clone, Debug)]
pub struct Params {
    // fluid (section 1)
    pub beta: f64,
    pub mu: f64,
    pub p_vap: f64,
    // valve (section 2)
    pub q_n: f64,
    pub dp_n: f64,
    pub rho_v: f64,
    pub dp_lam: f64,
    pub r_c: f64,
    pub l_c: f64,
    pub i_rated: f64,
    pub zeta_v: f64,
    pub omega_v: f64,
    // cylinder and load (section 3)
    pub d_p: f64,
    pub d_r: f64,
    pub l_barrel: f64,
    pub l_piston: f64,
    pub v_a0: f64,
    pub v_b0: f64,
    pub c_r: f64,
    pub m_p: f64,
    pub m_l: f64,
    pub b: f64,
    pub k_stop: f64,
    pub c_stop: f64,
    pub p_knee: f64,
    /// floor of `p - p_vap` in `beta_e` (cylinder component default, see cylinder.rs)
    pub s_min: f64,
    // relief valves (section 4)
    pub p_crack: f64,
    pub k_rv: f64,
    // controller (section 5)
    pub k_p: f64,
    pub k_i: f64,
    pub k_d: f64,
    pub t_f: f64,
    pub k_v: f64,
    pub k_a: f64,
    // supply (section 6)
    pub p_s: f64,
    pub p_t: f64,
    // reference r = r_base + r_step H(t - t_step) + r_amp sin(2 pi f_ref t)
    pub r_base: f64,
    pub r_step: f64,
    pub t_step: f64,
    pub r_amp: f64,
    pub f_ref: f64,
}

impl Params {
    /// The spec's defaults (the reference of `simplified.toml` before any `[set]`).
    pub fn spec() -> Self {
        let rho = 867.0;
        let nu = 27e-6;
        Params {
            beta: 1.5e9,
            mu: rho * nu,
            p_vap: -1e5,
            q_n: 38e-3 / 60.0,
            dp_n: 7e6,
            rho_v: 1.0,
            dp_lam: 1e4,
            r_c: 40.0,
            l_c: 0.05,
            i_rated: 0.030,
            zeta_v: 0.48,
            omega_v: 205.6,
            d_p: 2.5 * 0.0254,
            d_r: 1.75 * 0.0254,
            l_barrel: 0.3,
            l_piston: 0.01,
            v_a0: 2e-5,
            v_b0: 2e-5,
            c_r: 10e-6,
            m_p: 2.5,
            m_l: 500.0,
            b: 2000.0,
            k_stop: 1e9,
            c_stop: 1e6,
            p_knee: 1e5,
            s_min: 1e-3,
            p_crack: 24e6,
            k_rv: 1e-9,
            k_p: 40.0,
            k_i: 0.0,
            k_d: 0.0,
            t_f: 0.002,
            k_v: 2.5,
            k_a: 0.0,
            p_s: 21e6,
            p_t: 0.0,
            r_base: 0.15,
            r_step: 0.05,
            t_step: 0.0,
            r_amp: 0.0,
            f_ref: 1.0,
        }
    }

    /// `step.toml`: r = 0.20 m from t = 0.
    pub fn step() -> Self {
        Params {
            r_base: 0.15,
            r_step: 0.05,
            t_step: 0.0,
            r_amp: 0.0,
            ..Params::spec()
        }
    }

    /// `sine.toml`: r = 0.15 + 0.02 sin(2 pi 1 Hz t).
    pub fn sine() -> Self {
        Params {
            r_base: 0.15,
            r_step: 0.0,
            r_amp: 0.02,
            f_ref: 1.0,
            ..Params::spec()
        }
    }

    pub fn a_a(&self) -> f64 {
        PI / 4.0 * self.d_p * self.d_p
    }
    pub fn a_b(&self) -> f64 {
        self.a_a() - PI / 4.0 * self.d_r * self.d_r
    }
    pub fn stroke(&self) -> f64 {
        self.l_barrel - self.l_piston
    }
    pub fn mass(&self) -> f64 {
        self.m_p + self.m_l
    }
    pub fn g_leak(&self) -> f64 {
        PI * self.d_p * self.c_r.powi(3) / (12.0 * self.mu * self.l_piston)
    }
    pub fn k_vpl(&self) -> f64 {
        self.q_n / self.dp_n.sqrt() * (1.0 + self.rho_v * self.rho_v).sqrt()
    }
    pub fn k_vrl(&self) -> f64 {
        self.k_vpl() / self.rho_v
    }

    /// Reference, its exact first and second derivatives.
    pub fn reference(&self, t: f64) -> (f64, f64, f64) {
        let w = 2.0 * PI * self.f_ref;
        let h = if t >= self.t_step { 1.0 } else { 0.0 };
        (
            self.r_base + self.r_step * h + self.r_amp * (w * t).sin(),
            self.r_amp * w * (w * t).cos(),
            -self.r_amp * w * w * (w * t).sin(),
        )
    }

    /// Spec section 6 initial state.
    pub fn initial(&self) -> State {
        let (a_a, a_b) = (self.a_a(), self.a_b());
        let mut s = [0.0; N];
        s[X] = 0.15;
        s[V] = 0.0;
        s[PA] = self.p_s * a_b / (a_a + a_b);
        s[PB] = self.p_s * a_a / (a_a + a_b);
        // Spec: "coil current, spool and controller states zero". (The pid component
        // starts its error filter at z_e(0) = r0 - y0, which is 0.05 m in the step
        // scenario; with K_d = 0 the filter does not reach u, so this does not matter.)
        s
    }

    pub fn sroot(&self, dp: f64) -> f64 {
        dp / (dp * dp + self.dp_lam * self.dp_lam).powf(0.25)
    }

    pub fn beta_e(&self, p: f64) -> f64 {
        let s = (p - self.p_vap).max(self.s_min);
        self.beta * s / (s + self.p_knee)
    }

    /// Controller (spec section 5): (u, u_raw, e).
    pub fn control(&self, t: f64, s: &State) -> (f64, f64, f64) {
        let (r, r_dot, r_ddot) = self.reference(t);
        let e = r - s[X];
        let e_dot_f = (e - s[ZE]) / self.t_f;
        let u_raw = self.k_p * e
            + self.k_i * s[INT]
            + self.k_d * e_dot_f
            + self.k_v * r_dot
            + self.k_a * r_ddot;
        (u_raw.clamp(-1.0, 1.0), u_raw, e)
    }

    /// Valve flows into lines A and B (spec section 2).
    pub fn valve(&self, x_v: f64, p_a: f64, p_b: f64) -> (f64, f64) {
        let y = x_v.clamp(-1.0, 1.0);
        let (kpl, krl) = (self.k_vpl(), self.k_vrl());
        if y >= 0.0 {
            let q_pa = kpl * y * self.sroot(self.p_s - p_a);
            let q_bt = krl * y * self.sroot(p_b - self.p_t);
            (q_pa, -q_bt)
        } else {
            let q_pb = kpl * (-y) * self.sroot(self.p_s - p_b);
            let q_at = krl * (-y) * self.sroot(p_a - self.p_t);
            (-q_at, q_pb)
        }
        // The internal leakage q_ST = G_ST (P_S - P_T) flows S -> T between two ideal
        // sources and does not touch the chambers.
    }

    pub fn relief(&self, p: f64) -> f64 {
        self.k_rv * (p - self.p_t - self.p_crack).max(0.0)
    }

    /// The right-hand side of the reference ODE.
    pub fn rhs(&self, t: f64, s: &State) -> State {
        let (a_a, a_b, stroke) = (self.a_a(), self.a_b(), self.stroke());
        let (u, u_raw, e) = self.control(t, s);

        // torque motor: L_c di/dt = u R_c i_rated - R_c i
        let di = (u * self.r_c * self.i_rated - self.r_c * s[I]) / self.l_c;
        // spool: x_v'' + 2 zeta omega x_v' + omega^2 x_v = omega^2 i_n
        let i_n = s[I] / self.i_rated;
        let w = self.omega_v;
        let dxvd = w * w * (i_n - s[XV]) - 2.0 * self.zeta_v * w * s[XVD];

        // chambers
        let (p_a, p_b, x, v) = (s[PA], s[PB], s[X], s[V]);
        let (q_a, q_b) = self.valve(s[XV], p_a, p_b);
        let q_leak = self.g_leak() * (p_a - p_b);
        let v_a = (self.v_a0 + a_a * x).max(0.01 * self.v_a0);
        let v_b = (self.v_b0 + a_b * (stroke - x)).max(0.01 * self.v_b0);
        let dpa = self.beta_e(p_a) / v_a * (q_a - a_a * v - q_leak - self.relief(p_a));
        let dpb = self.beta_e(p_b) / v_b * (q_b + a_b * v + q_leak - self.relief(p_b));

        // mechanics with the end stops (active only beyond [0, stroke])
        let outside = x < 0.0 || x > stroke;
        let f_stop = -self.k_stop * ((x - stroke).max(0.0) + x.min(0.0))
            - if outside { self.c_stop * v } else { 0.0 };
        let dv = (p_a * a_a - p_b * a_b - self.b * v + f_stop) / self.mass();

        // PID: error filter and integral with conditional integration
        let dze = (e - s[ZE]) / self.t_f;
        let dint = if u_raw > 1.0 {
            e.min(0.0)
        } else if u_raw < -1.0 {
            e.max(0.0)
        } else {
            e
        };

        let mut d = [0.0; N];
        d[I] = di;
        d[XV] = s[XVD];
        d[XVD] = dxvd;
        d[PA] = dpa;
        d[PB] = dpb;
        d[X] = v;
        d[V] = dv;
        d[ZE] = dze;
        d[INT] = dint;
        d
    }

    /// Derivative of [`Params::sroot`].
    pub fn sroot_d(&self, dp: f64) -> f64 {
        let l2 = self.dp_lam * self.dp_lam;
        (0.5 * dp * dp + l2) / (dp * dp + l2).powf(1.25)
    }

    /// Derivative of [`Params::beta_e`].
    pub fn beta_e_d(&self, p: f64) -> f64 {
        let s = p - self.p_vap;
        if s > self.s_min {
            self.beta * self.p_knee / ((s + self.p_knee) * (s + self.p_knee))
        } else {
            0.0
        }
    }

    /// The analytic Jacobian `df/ds` of [`Params::rhs`], `j[row][col]` (one-sided at the
    /// kinks of the clamps and maxima). `bench/cvode/shaker_cvode.c` and
    /// `bench/scipy/shaker_scipy.py` transcribe it.
    pub fn jacobian(&self, t: f64, s: &State) -> [[f64; N]; N] {
        let mut j = [[0.0; N]; N];
        let (a_a, a_b, stroke) = (self.a_a(), self.a_b(), self.stroke());
        let (_, u_raw, e) = self.control(t, s);
        // u = clamp(u_raw): d(u_raw)/d(x, z_e, int)
        if (-1.0..=1.0).contains(&u_raw) {
            let c = self.r_c * self.i_rated / self.l_c;
            j[I][X] = -c * (self.k_p + self.k_d / self.t_f);
            j[I][ZE] = -c * self.k_d / self.t_f;
            j[I][INT] = c * self.k_i;
        }
        j[I][I] = -self.r_c / self.l_c;
        j[XV][XVD] = 1.0;
        let w = self.omega_v;
        j[XVD][I] = w * w / self.i_rated;
        j[XVD][XV] = -w * w;
        j[XVD][XVD] = -2.0 * self.zeta_v * w;

        let (p_a, p_b, x, v) = (s[PA], s[PB], s[X], s[V]);
        let y = s[XV].clamp(-1.0, 1.0);
        let dy = if (-1.0..=1.0).contains(&s[XV]) {
            1.0
        } else {
            0.0
        };
        let (kpl, krl) = (self.k_vpl(), self.k_vrl());
        // (q_a, dq_a/dp_a, dq_a/dy, q_b, dq_b/dp_b, dq_b/dy)
        let (q_a, qa_pa, qa_y, q_b, qb_pb, qb_y) = if y >= 0.0 {
            (
                kpl * y * self.sroot(self.p_s - p_a),
                -kpl * y * self.sroot_d(self.p_s - p_a),
                kpl * self.sroot(self.p_s - p_a),
                -krl * y * self.sroot(p_b - self.p_t),
                -krl * y * self.sroot_d(p_b - self.p_t),
                -krl * self.sroot(p_b - self.p_t),
            )
        } else {
            (
                krl * y * self.sroot(p_a - self.p_t),
                krl * y * self.sroot_d(p_a - self.p_t),
                krl * self.sroot(p_a - self.p_t),
                -kpl * y * self.sroot(self.p_s - p_b),
                kpl * y * self.sroot_d(self.p_s - p_b),
                -kpl * self.sroot(self.p_s - p_b),
            )
        };
        let gl = self.g_leak();
        let q_leak = gl * (p_a - p_b);
        let rv_d = |p: f64| {
            if p - self.p_t - self.p_crack > 0.0 {
                self.k_rv
            } else {
                0.0
            }
        };
        let va_raw = self.v_a0 + a_a * x;
        let vb_raw = self.v_b0 + a_b * (stroke - x);
        let v_a = va_raw.max(0.01 * self.v_a0);
        let v_b = vb_raw.max(0.01 * self.v_b0);
        let dva = if va_raw > 0.01 * self.v_a0 { a_a } else { 0.0 };
        let dvb = if vb_raw > 0.01 * self.v_b0 { -a_b } else { 0.0 };
        let (be_a, be_b) = (self.beta_e(p_a), self.beta_e(p_b));
        let g = q_a - a_a * v - q_leak - self.relief(p_a);
        let h = q_b + a_b * v + q_leak - self.relief(p_b);
        j[PA][PA] = self.beta_e_d(p_a) / v_a * g + be_a / v_a * (qa_pa - gl - rv_d(p_a));
        j[PA][PB] = be_a / v_a * gl;
        j[PA][XV] = be_a / v_a * qa_y * dy;
        j[PA][V] = -be_a / v_a * a_a;
        j[PA][X] = -be_a * g / (v_a * v_a) * dva;
        j[PB][PB] = self.beta_e_d(p_b) / v_b * h + be_b / v_b * (qb_pb - gl - rv_d(p_b));
        j[PB][PA] = be_b / v_b * gl;
        j[PB][XV] = be_b / v_b * qb_y * dy;
        j[PB][V] = be_b / v_b * a_b;
        j[PB][X] = -be_b * h / (v_b * v_b) * dvb;

        j[X][V] = 1.0;
        let m = self.mass();
        let outside = x < 0.0 || x > stroke;
        j[V][PA] = a_a / m;
        j[V][PB] = -a_b / m;
        j[V][V] = -(self.b + if outside { self.c_stop } else { 0.0 }) / m;
        j[V][X] = if outside { -self.k_stop / m } else { 0.0 };

        j[ZE][X] = -1.0 / self.t_f;
        j[ZE][ZE] = -1.0 / self.t_f;
        let passes = if u_raw > 1.0 {
            e < 0.0
        } else if u_raw < -1.0 {
            e > 0.0
        } else {
            true
        };
        j[INT][X] = if passes { -1.0 } else { 0.0 };
        j
    }

    /// Fastest local chamber rate `max(|d(dp_A/dt)/dp_A|, |d(dp_B/dt)/dp_B|)` (1/s),
    /// by central differences.
    pub fn chamber_rate(&self, t: f64, s: &State) -> f64 {
        let mut worst: f64 = 0.0;
        for k in [PA, PB] {
            let h = 1.0 + 1e-6 * s[k].abs();
            let (mut sp, mut sm) = (*s, *s);
            sp[k] += h;
            sm[k] -= h;
            let rate = (self.rhs(t, &sp)[k] - self.rhs(t, &sm)[k]) / (2.0 * h);
            worst = worst.max(rate.abs());
        }
        worst
    }
}

/// The structural non-zeros of [`Params::jacobian`] as (row, col), sorted by column then
/// row (the order `powerbond::solve::OdeSystem::jacobian_pattern` asks for).
pub fn jacobian_pattern() -> Vec<(usize, usize)> {
    let rows: [&[usize]; N] = [
        &[I, X, ZE, INT],    // i
        &[XVD],              // x_v
        &[I, XV, XVD],       // x_v'
        &[XV, PA, PB, X, V], // p_A
        &[XV, PA, PB, X, V], // p_B
        &[V],                // x
        &[PA, PB, X, V],     // v
        &[X, ZE],            // z_e
        &[X],                // integral
    ];
    let mut p: Vec<(usize, usize)> = rows
        .iter()
        .enumerate()
        .flat_map(|(r, cols)| cols.iter().map(move |&c| (r, c)))
        .collect();
    p.sort_by_key(|&(r, c)| (c, r));
    p
}
