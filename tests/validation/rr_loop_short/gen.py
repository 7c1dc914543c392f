"""Closed form with b1 = 0: R1 shorts the node J2 (effort 0), so the mass keeps p = 0 and
the spring discharges through R2 alone: q' = -k q / b2, q = 10 exp(-k t / b2)."""
import math, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

t = common.times(3.0, 0.01)
common.write(__file__, ["p", "q"], t, [[0.0 for _ in t], [10 * math.exp(-s) for s in t]])
