"""Closed form: energy conservation e^2 Cap(th) = const, Cap = C0 + C1 cos^2 + C2 sin^2."""
import math, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

C0, C1, C2, e0, Om, th0 = 0.1, 0.5, 5.0, 1.0, 1.0, 0.0
cap = lambda th: C0 + C1 * math.cos(th) ** 2 + C2 * math.sin(th) ** 2
t = common.times(3.5, 0.01)
th = [th0 + Om * s for s in t]
e = [e0 * math.sqrt(cap(th0) / cap(a)) for a in th]
e1 = [math.cos(a) * v for a, v in zip(th, e)]
e2 = [math.sin(a) * v for a, v in zip(th, e)]
E = [0.5 * cap(th0) * e0 * e0 for _ in t]
common.write(__file__, ["e", "e1", "e2", "E"], t, [e, e1, e2, E])
