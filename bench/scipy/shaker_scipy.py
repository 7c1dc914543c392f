#!/usr/bin/env python3
"""The simplified shaker (spec shaker.md sections 2-6) as a hand-written ODE solved by
scipy's solve_ivp(method="BDF") with the analytic Jacobian: a transcription of
crates/powerbond/benches/common/shaker_ode.rs (as is bench/cvode/shaker_cvode.c).

usage: shaker_scipy.py step|sine T_END REPS

rtol 1e-6, atol 1e-9 (the shaker files' tolerances), output every 1 ms (t_eval, from
solve_ivp's dense output). The reported time is the median over REPS solves in this
process of its CPU time (the wall-clock median is printed too; interpreter start and
imports excluded). Prints `key value` lines like the CVODE
harness: median_seconds, solver statistics, the final state.
"""
import math
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

I_, XV, XVD, PA, PB, X, V, ZE, INT = range(9)
N = 9


class Params:
    def __init__(self, sine):
        rho, nu = 867.0, 27e-6
        self.beta, self.mu, self.p_vap = 1.5e9, rho * nu, -1e5
        self.q_n, self.dp_n, self.rho_v, self.dp_lam = 38e-3 / 60.0, 7e6, 1.0, 1e4
        self.r_c, self.l_c, self.i_rated = 40.0, 0.05, 0.030
        self.zeta_v, self.omega_v = 0.48, 205.6
        self.d_p, self.d_r = 2.5 * 0.0254, 1.75 * 0.0254
        self.l_barrel, self.l_piston = 0.3, 0.01
        self.v_a0, self.v_b0, self.c_r = 2e-5, 2e-5, 10e-6
        self.m_p, self.m_l, self.b = 2.5, 500.0, 2000.0
        self.k_stop, self.c_stop, self.p_knee, self.s_min = 1e9, 1e6, 1e5, 1e-3
        self.p_crack, self.k_rv = 24e6, 1e-9
        self.k_p, self.k_i, self.k_d, self.t_f, self.k_v, self.k_a = 40.0, 0.0, 0.0, 0.002, 2.5, 0.0
        self.p_s, self.p_t = 21e6, 0.0
        self.r_base, self.t_step, self.f_ref = 0.15, 0.0, 1.0
        self.r_step = 0.0 if sine else 0.05
        self.r_amp = 0.02 if sine else 0.0
        self.a_a = math.pi / 4.0 * self.d_p**2
        self.a_b = self.a_a - math.pi / 4.0 * self.d_r**2
        self.stroke = self.l_barrel - self.l_piston
        self.mass = self.m_p + self.m_l
        self.g_leak = math.pi * self.d_p * self.c_r**3 / (12.0 * self.mu * self.l_piston)
        self.k_vpl = self.q_n / math.sqrt(self.dp_n) * math.sqrt(1.0 + self.rho_v**2)
        self.k_vrl = self.k_vpl / self.rho_v

    def initial(self):
        s = np.zeros(N)
        s[X] = 0.15
        s[PA] = self.p_s * self.a_b / (self.a_a + self.a_b)
        s[PB] = self.p_s * self.a_a / (self.a_a + self.a_b)
        return s

    def sroot(self, dp):
        return dp / (dp * dp + self.dp_lam**2) ** 0.25

    def sroot_d(self, dp):
        l2 = self.dp_lam**2
        return (0.5 * dp * dp + l2) / (dp * dp + l2) ** 1.25

    def beta_e(self, p):
        s = max(p - self.p_vap, self.s_min)
        return self.beta * s / (s + self.p_knee)

    def beta_e_d(self, p):
        s = p - self.p_vap
        return self.beta * self.p_knee / (s + self.p_knee) ** 2 if s > self.s_min else 0.0

    def relief(self, p):
        return self.k_rv * max(p - self.p_t - self.p_crack, 0.0)

    def control(self, t, s):
        w = 2.0 * math.pi * self.f_ref
        h = 1.0 if t >= self.t_step else 0.0
        r = self.r_base + self.r_step * h + self.r_amp * math.sin(w * t)
        r_dot = self.r_amp * w * math.cos(w * t)
        r_ddot = -self.r_amp * w * w * math.sin(w * t)
        e = r - s[X]
        e_dot_f = (e - s[ZE]) / self.t_f
        u_raw = self.k_p * e + self.k_i * s[INT] + self.k_d * e_dot_f + self.k_v * r_dot + self.k_a * r_ddot
        return u_raw, e

    def valve(self, x_v, p_a, p_b):
        y = min(max(x_v, -1.0), 1.0)
        if y >= 0.0:
            return (self.k_vpl * y * self.sroot(self.p_s - p_a),
                    -self.k_vrl * y * self.sroot(p_b - self.p_t))
        return (-self.k_vrl * (-y) * self.sroot(p_a - self.p_t),
                self.k_vpl * (-y) * self.sroot(self.p_s - p_b))

    def rhs(self, t, s):
        u_raw, e = self.control(t, s)
        u = min(max(u_raw, -1.0), 1.0)
        d = np.empty(N)
        d[I_] = (u * self.r_c * self.i_rated - self.r_c * s[I_]) / self.l_c
        w = self.omega_v
        d[XV] = s[XVD]
        d[XVD] = w * w * (s[I_] / self.i_rated - s[XV]) - 2.0 * self.zeta_v * w * s[XVD]
        p_a, p_b, x, v = s[PA], s[PB], s[X], s[V]
        q_a, q_b = self.valve(s[XV], p_a, p_b)
        q_leak = self.g_leak * (p_a - p_b)
        v_a = max(self.v_a0 + self.a_a * x, 0.01 * self.v_a0)
        v_b = max(self.v_b0 + self.a_b * (self.stroke - x), 0.01 * self.v_b0)
        d[PA] = self.beta_e(p_a) / v_a * (q_a - self.a_a * v - q_leak - self.relief(p_a))
        d[PB] = self.beta_e(p_b) / v_b * (q_b + self.a_b * v + q_leak - self.relief(p_b))
        outside = x < 0.0 or x > self.stroke
        f_stop = -self.k_stop * (max(x - self.stroke, 0.0) + min(x, 0.0)) - (self.c_stop * v if outside else 0.0)
        d[X] = v
        d[V] = (p_a * self.a_a - p_b * self.a_b - self.b * v + f_stop) / self.mass
        d[ZE] = (e - s[ZE]) / self.t_f
        if u_raw > 1.0:
            d[INT] = min(e, 0.0)
        elif u_raw < -1.0:
            d[INT] = max(e, 0.0)
        else:
            d[INT] = e
        return d

    def jac(self, t, s):
        j = np.zeros((N, N))
        u_raw, e = self.control(t, s)
        if -1.0 <= u_raw <= 1.0:
            c = self.r_c * self.i_rated / self.l_c
            j[I_, X] = -c * (self.k_p + self.k_d / self.t_f)
            j[I_, ZE] = -c * self.k_d / self.t_f
            j[I_, INT] = c * self.k_i
        j[I_, I_] = -self.r_c / self.l_c
        j[XV, XVD] = 1.0
        w = self.omega_v
        j[XVD, I_] = w * w / self.i_rated
        j[XVD, XV] = -w * w
        j[XVD, XVD] = -2.0 * self.zeta_v * w
        p_a, p_b, x, v = s[PA], s[PB], s[X], s[V]
        y = min(max(s[XV], -1.0), 1.0)
        dy = 1.0 if -1.0 <= s[XV] <= 1.0 else 0.0
        kpl, krl = self.k_vpl, self.k_vrl
        if y >= 0.0:
            q_a = kpl * y * self.sroot(self.p_s - p_a)
            qa_pa = -kpl * y * self.sroot_d(self.p_s - p_a)
            qa_y = kpl * self.sroot(self.p_s - p_a)
            q_b = -krl * y * self.sroot(p_b - self.p_t)
            qb_pb = -krl * y * self.sroot_d(p_b - self.p_t)
            qb_y = -krl * self.sroot(p_b - self.p_t)
        else:
            q_a = krl * y * self.sroot(p_a - self.p_t)
            qa_pa = krl * y * self.sroot_d(p_a - self.p_t)
            qa_y = krl * self.sroot(p_a - self.p_t)
            q_b = -kpl * y * self.sroot(self.p_s - p_b)
            qb_pb = kpl * y * self.sroot_d(self.p_s - p_b)
            qb_y = -kpl * self.sroot(self.p_s - p_b)
        gl = self.g_leak
        q_leak = gl * (p_a - p_b)
        rv_a = self.k_rv if p_a - self.p_t - self.p_crack > 0.0 else 0.0
        rv_b = self.k_rv if p_b - self.p_t - self.p_crack > 0.0 else 0.0
        va_raw = self.v_a0 + self.a_a * x
        vb_raw = self.v_b0 + self.a_b * (self.stroke - x)
        v_a, v_b = max(va_raw, 0.01 * self.v_a0), max(vb_raw, 0.01 * self.v_b0)
        dva = self.a_a if va_raw > 0.01 * self.v_a0 else 0.0
        dvb = -self.a_b if vb_raw > 0.01 * self.v_b0 else 0.0
        be_a, be_b = self.beta_e(p_a), self.beta_e(p_b)
        g = q_a - self.a_a * v - q_leak - self.relief(p_a)
        h = q_b + self.a_b * v + q_leak - self.relief(p_b)
        j[PA, PA] = self.beta_e_d(p_a) / v_a * g + be_a / v_a * (qa_pa - gl - rv_a)
        j[PA, PB] = be_a / v_a * gl
        j[PA, XV] = be_a / v_a * qa_y * dy
        j[PA, V] = -be_a / v_a * self.a_a
        j[PA, X] = -be_a * g / (v_a * v_a) * dva
        j[PB, PB] = self.beta_e_d(p_b) / v_b * h + be_b / v_b * (qb_pb - gl - rv_b)
        j[PB, PA] = be_b / v_b * gl
        j[PB, XV] = be_b / v_b * qb_y * dy
        j[PB, V] = be_b / v_b * self.a_b
        j[PB, X] = -be_b * h / (v_b * v_b) * dvb
        j[X, V] = 1.0
        outside = x < 0.0 or x > self.stroke
        j[V, PA] = self.a_a / self.mass
        j[V, PB] = -self.a_b / self.mass
        j[V, V] = -(self.b + (self.c_stop if outside else 0.0)) / self.mass
        j[V, X] = -self.k_stop / self.mass if outside else 0.0
        j[ZE, X] = -1.0 / self.t_f
        j[ZE, ZE] = -1.0 / self.t_f
        if u_raw > 1.0:
            passes = e < 0.0
        elif u_raw < -1.0:
            passes = e > 0.0
        else:
            passes = True
        j[INT, X] = -1.0 if passes else 0.0
        return j


def main():
    if len(sys.argv) < 4 or sys.argv[1] not in ("step", "sine"):
        print("usage: shaker_scipy.py step|sine T_END REPS", file=sys.stderr)
        return 2
    t_end, reps = float(sys.argv[2]), int(sys.argv[3])
    p = Params(sys.argv[1] == "sine")
    n_out = int(round(t_end / 1e-3)) + 1
    t_eval = np.minimum(np.arange(n_out) * 1e-3, t_end)
    times, walls = [], []
    sol = None
    for _ in range(max(reps, 1)):
        c0, w0 = time.process_time(), time.perf_counter()
        sol = solve_ivp(p.rhs, (0.0, t_end), p.initial(), method="BDF", jac=p.jac,
                        rtol=1e-6, atol=1e-9, t_eval=t_eval)
        times.append(time.process_time() - c0)
        walls.append(time.perf_counter() - w0)
        if not sol.success:
            print(f"solve_ivp failed: {sol.message}", file=sys.stderr)
            return 3
    times.sort()
    walls.sort()
    y = sol.y[:, -1]
    print(f"scenario {sys.argv[1]}")
    print("jacobian analytic")
    print(f"reps {len(times)}")
    print("clock process-cpu")
    print(f"median_seconds {times[len(times) // 2]:.9g}")
    print(f"median_wall_seconds {walls[len(walls) // 2]:.9g}")
    print(f"rhs_evals {sol.nfev}")
    print(f"jac_evals {sol.njev}")
    print(f"lu_setups {sol.nlu}")
    print(f"final_x {y[X]:.17g}")
    print(f"final_v {y[V]:.17g}")
    print(f"final_pA {y[PA]:.17g}")
    print(f"final_pB {y[PB]:.17g}")
    print(f"final_xv {y[XV]:.17g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
