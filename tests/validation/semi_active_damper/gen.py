"""Hand-derived ODE of the semi-active damper, solved by scipy (DOP853, rtol 1e-12).

States: v (mass velocity), x (mount spring extension). The series force F is common to
the valve and the mount: F = Rv (v - x') and F = k x + c x', so
    F = Rv (c v + k x) / (c + Rv),   Rv = b1 max(0, cos(w t))   (regular at Rv = 0)
    m v' = F0 sin(Om t) - F,          c x' = F - k x.
The kinks of max(0, cos(w t)) at w t = pi/2 + n pi are integration breakpoints.
"""
import math, os, sys
import numpy as np
from scipy.integrate import solve_ivp
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

m, F0, Om, b1, w, k, c = 10.0, 100.0, 5.0, 2000.0, 3.0, 1e4, 50.0
T = 4.0


def force(t, v, x):
    rv = b1 * max(0.0, math.cos(w * t))
    return rv * (c * v + k * x) / (c + rv)


def f(t, y):
    v, x = y
    F = force(t, v, x)
    return [(F0 * math.sin(Om * t) - F) / m, (F - k * x) / c]


t_out = np.array(common.times(T, 0.01))
breaks = [0.0] + [(math.pi / 2 + n * math.pi) / w for n in range(10) if (math.pi / 2 + n * math.pi) / w < T] + [T]
y = [0.0, 0.0]
V, X, F = [], [], []
for a, b in zip(breaks[:-1], breaks[1:]):
    sel = t_out[(t_out >= a) & (t_out < b)] if b < T else t_out[(t_out >= a) & (t_out <= b)]
    s = solve_ivp(f, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=sel, dense_output=True)
    assert s.success, s.message
    for tk, vk, xk in zip(s.t, s.y[0], s.y[1]):
        V.append(vk); X.append(xk); F.append(force(tk, vk, xk))
    y = list(s.sol(b))
common.write(__file__, ["v", "x", "F"], list(t_out), [V, X, F])
