"""Hand-derived ODE of the nonlinear loop, solved by scipy (DOP853, rtol 1e-12): q' = -f
with f the root of f - g1 u - g3 u^3 = 0, u = q / C - r1 f - r3 f^3 (brentq to 1e-15 at
every evaluation; the residual is strictly increasing in f, so the root is unique)."""
import math, os, sys
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

C, r1, r3, g1, g3 = 1.0, 0.5, 0.2, 1.0, 0.3


def flow(q):
    e = q / C
    u = lambda f: e - r1 * f - r3 * f ** 3
    res = lambda f: f - g1 * u(f) - g3 * u(f) ** 3
    if e == 0:
        return 0.0
    lo, hi = (0.0, e * 10 + 10) if e > 0 else (e * 10 - 10, 0.0)
    return brentq(res, lo, hi, xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=500)


t_out = np.array(common.times(5.0, 0.01))
s = solve_ivp(lambda t, y: [-flow(y[0])], (0.0, 5.0), [2.0], method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t_out)
assert s.success
q = list(s.y[0])
i = [flow(v) for v in q]
e2 = [v / C - r1 * f - r3 * f ** 3 for v, f in zip(q, i)]
common.write(__file__, ["q", "i", "e2"], list(t_out), [q, i, e2])
