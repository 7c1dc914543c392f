"""Closed form: q = q0 exp(-G(t)), G(t) = integral_0^t ds / (R0 C (1 + a sin(W s))),
the integral by scipy.integrate.quad (epsabs 1e-14) at every output instant; i = q / (R C)."""
import math, os, sys
from scipy.integrate import quad
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

C, R0, a, W, q0 = 1.0, 1.0, 0.5, 2.0, 1.0
R = lambda s: R0 * (1 + a * math.sin(W * s))
t = common.times(5.0, 0.01)
q, i = [], []
for s in t:
    G = quad(lambda u: 1 / (R(u) * C), 0, s, epsabs=1e-14, epsrel=1e-13, limit=200)[0] if s > 0 else 0.0
    q.append(q0 * math.exp(-G))
    i.append(q[-1] / (C * R(s)))
common.write(__file__, ["q", "i"], t, [q, i])
