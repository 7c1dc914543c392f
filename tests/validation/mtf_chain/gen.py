"""Closed form: Jeff = J0 + L^2 (m1 + k^2 m2); vx2 = k L cos(th) w, vy = L sin(th) w."""
import math, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

J0, m1, m2, k, L, tau0, Om, w0, th0 = 0.2, 1.0, 2.0, 0.5, 1.0, 1.0, 3.0, 1.0, 0.0
Jeff = J0 + L * L * (m1 + k * k * m2)
t = common.times(4.0, 0.01)
w = [w0 + tau0 * math.sin(Om * s) / (Om * Jeff) for s in t]
th = [th0 + w0 * s + tau0 * (1 - math.cos(Om * s)) / (Om * Om * Jeff) for s in t]
vx2 = [k * L * math.cos(a) * b for a, b in zip(th, w)]
vy = [L * math.sin(a) * b for a, b in zip(th, w)]
common.write(__file__, ["w", "th", "vx2", "vy"], t, [w, th, vx2, vy])
