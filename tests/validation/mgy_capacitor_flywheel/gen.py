"""Closed form: the capacitors behind the gyrators add C K^2 to the inertia at every
angle; vx = K cos(th) w, vy = K sin(th) w (the gyrator's e2 = r f1)."""
import math, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

J0, C, K, tau0, Om, w0, th0 = 0.2, 2.0, 1.0, 1.0, 3.0, 1.0, 0.0
Jeff = J0 + C * K * K
t = common.times(4.0, 0.01)
w = [w0 + tau0 * math.sin(Om * s) / (Om * Jeff) for s in t]
th = [th0 + w0 * s + tau0 * (1 - math.cos(Om * s)) / (Om * Om * Jeff) for s in t]
vx = [K * math.cos(a) * b for a, b in zip(th, w)]
vy = [K * math.sin(a) * b for a, b in zip(th, w)]
common.write(__file__, ["w", "th", "vx", "vy"], t, [w, th, vx, vy])
