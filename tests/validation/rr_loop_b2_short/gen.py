"""Closed form with b2 = 0: R2 shorts J3, so the nodes J2 and J4 share the effort k q;
p' = -k q and q' = p/m - k q / b1. With m = k = b1 = 1: q'' + q' + q = 0, q(0) = 10,
q'(0) = -10: q = exp(-t/2) (10 cos(w t) + B sin(w t)), w = sqrt(3)/2, B = -5 / w;
p = -integral of q = q' + q (from q' = p - q)."""
import math, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

w = math.sqrt(3) / 2
B = -5 / w
t = common.times(3.0, 0.01)
q = [math.exp(-s / 2) * (10 * math.cos(w * s) + B * math.sin(w * s)) for s in t]
dq = [math.exp(-s / 2) * ((-5 + B * w) * math.cos(w * s) + (-B / 2 - 10 * w) * math.sin(w * s)) for s in t]
p = [a + b for a, b in zip(dq, q)]
common.write(__file__, ["p", "q"], t, [p, q])
