//! The inverse of a valve-controlled cylinder: the valve command that makes the piston
//! follow a reference, from the model's parameters and the measured chamber pressures.
//! The `servo_feedforward` component (docs/components.md) writes the same law into a
//! model as signal expressions; [`ServoInverse::command`] evaluates it in Rust (tests,
//! design calculations).
//!
//! ```text
//! V_A = V_A0 + A_A x,  V_B = V_B0 + A_B (stroke - x)
//! k_h = beta (A_A^2 / V_A + A_B^2 / V_B)                 hydraulic stiffness (N/m)
//! v_q = v + (M j + b a) / k_h                            valve-side velocity (m/s)
//! w   = v_q + c1 v_q' + c2 v_q'' + c3 v_q'''              spool/coil inverse (m/s)
//!       c1 = 2 zeta / omega + tau, c2 = 1 / omega^2 + 2 zeta tau / omega, c3 = tau / omega^2
//! u   = (A_A + A_B) w / (K_PL sqrt(P_S - p_A) + K_RL sqrt(p_B - P_T))   for w >= 0
//!       (A_A + A_B) w / (K_RL sqrt(p_A - P_T) + K_PL sqrt(P_S - p_B))   for w < 0
//! ```
//!
//! The last line is the valve law `q_A = K_PL y sqrt(P_S - p_A)`,
//! `-q_B = K_RL y sqrt(p_B - P_T)` with `q_A = A_A w`, `-q_B = A_B w` added and solved
//! for the spool position `y` (each drop floored at `dp_min`), then clamped to
//! `[-u_max, u_max]`. `K_PL = K_V sqrt(1 + rho_V^2)`, `K_RL = K_PL / rho_V`,
//! `K_V = Q_N / sqrt(dP_N)`.

/// The parameters of the inverse (SI units), normally read from the model's valve,
/// cylinder and fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoInverse {
    /// Cap-side piston area (m^2).
    pub a_a: f64,
    /// Rod-side piston area (m^2).
    pub a_b: f64,
    /// Dead volume of chamber A (m^3).
    pub v_a0: f64,
    /// Dead volume of chamber B (m^3).
    pub v_b0: f64,
    /// Stroke (m).
    pub stroke: f64,
    /// Moving mass (kg).
    pub mass: f64,
    /// Viscous friction (N s/m).
    pub damping: f64,
    /// Bulk modulus of the oil (Pa).
    pub beta: f64,
    /// Rated valve flow (m^3/s) at the rated total drop `dp_n`.
    pub q_n: f64,
    /// Rated total valve drop (Pa).
    pub dp_n: f64,
    /// Valve ratio (1).
    pub rho_v: f64,
    /// Supply pressure (Pa).
    pub p_s: f64,
    /// Tank pressure (Pa).
    pub p_t: f64,
    /// Spool natural frequency (rad/s).
    pub omega_v: f64,
    /// Spool damping ratio (1).
    pub zeta_v: f64,
    /// Coil time constant L_c / R_c (s).
    pub tau_c: f64,
    /// Floor of each land's pressure drop (Pa).
    pub dp_min: f64,
    /// Command limit (1).
    pub u_max: f64,
}

impl ServoInverse {
    /// The hydraulic stiffness `beta (A_A^2/V_A + A_B^2/V_B)` at piston position `x` (N/m).
    pub fn stiffness(&self, x: f64) -> f64 {
        let va = self.v_a0 + self.a_a * x;
        let vb = self.v_b0 + self.a_b * (self.stroke - x);
        self.beta * (self.a_a * self.a_a / va + self.a_b * self.a_b / vb)
    }

    /// The valve-side velocity and its first three derivatives (m/s, m/s^2, m/s^3, m/s^4)
    /// for the reference derivatives `d = [v, a, j, d4, d5, d6]` (m/s ... m/s^6) at the
    /// piston position `x` (m).
    pub fn valve_velocity(&self, x: f64, d: [f64; 6]) -> [f64; 4] {
        let k = self.stiffness(x);
        let (m, b) = (self.mass, self.damping);
        [
            d[0] + (m * d[2] + b * d[1]) / k,
            d[1] + (m * d[3] + b * d[2]) / k,
            d[2] + (m * d[4] + b * d[3]) / k,
            d[3] + (m * d[5] + b * d[4]) / k,
        ]
    }

    /// The spool/coil lead coefficients `(c1, c2, c3)` (s, s^2, s^3).
    pub fn lead(&self) -> (f64, f64, f64) {
        let (w, z, t) = (self.omega_v, self.zeta_v, self.tau_c);
        (
            2.0 * z / w + t,
            1.0 / (w * w) + 2.0 * z * t / w,
            t / (w * w),
        )
    }

    /// The spool position (1, before the clamp) that passes the flows `A_A w` into A and
    /// `A_B w` out of B at the chamber pressures `p_a`, `p_b` (Pa).
    pub fn flow_inverse(&self, w: f64, p_a: f64, p_b: f64) -> f64 {
        let kpl = (1.0 + self.rho_v * self.rho_v).sqrt();
        let krl = kpl / self.rho_v;
        let s = |dp: f64| (dp.max(self.dp_min) / self.dp_n).sqrt();
        let den = if w >= 0.0 {
            kpl * s(self.p_s - p_a) + krl * s(p_b - self.p_t)
        } else {
            krl * s(p_a - self.p_t) + kpl * s(self.p_s - p_b)
        };
        (self.a_a + self.a_b) * w / (self.q_n * den)
    }

    /// The clamped valve command for the reference derivatives `d` (see
    /// [`ServoInverse::valve_velocity`]), the piston position `x` (m) and the chamber
    /// pressures (Pa).
    pub fn command(&self, x: f64, d: [f64; 6], p_a: f64, p_b: f64) -> f64 {
        let vq = self.valve_velocity(x, d);
        let (c1, c2, c3) = self.lead();
        let w = vq[0] + c1 * vq[1] + c2 * vq[2] + c3 * vq[3];
        self.flow_inverse(w, p_a, p_b)
            .clamp(-self.u_max, self.u_max)
    }
}
