"""Closed form of the Cartesian flywheel (model.toml): the point mass adds m L^2 to the
flywheel's inertia at every angle, so Jeff w' = tau0 cos(Om t)."""
import math, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

J0, m, L, tau0, Om, w0, th0 = 0.2, 2.0, 1.0, 1.0, 3.0, 1.0, 0.0
Jeff = J0 + m * L * L
t = common.times(4.0, 0.01)
w = [w0 + tau0 * math.sin(Om * s) / (Om * Jeff) for s in t]
th = [th0 + w0 * s + tau0 * (1 - math.cos(Om * s)) / (Om * Om * Jeff) for s in t]
vx = [L * math.cos(a) * b for a, b in zip(th, w)]
vy = [L * math.sin(a) * b for a, b in zip(th, w)]
common.write(__file__, ["w", "th", "vx", "vy"], t, [w, th, vx, vy])
