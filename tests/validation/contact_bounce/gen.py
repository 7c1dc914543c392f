"""Closed form of the bouncing ball, piece by piece. Free flight: x = x_a + v_a s - g s^2/2.
Contact (x < 0): m x'' = -m g - k x, x = -a + a cos(w s) + (v_c / w) sin(w s), a = m g / k,
w = sqrt(k / m), from the touch-down speed v_c; it ends at the next root of x (closed form: tan(w s / 2) = v_c / (w a)), where the ball leaves with -v_c (no losses)."""
import math, os, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

m, g, k, x0 = 1.0, 9.81, 1e5, 0.1
a = m * g / k
w = math.sqrt(k / m)
t1 = math.sqrt(2 * x0 / g)       # first touch-down
vc = -math.sqrt(2 * g * x0)      # touch-down velocity
xc = lambda s: -a + a * math.cos(w * s) + (vc / w) * math.sin(w * s)
vcs = lambda s: -a * w * math.sin(w * s) + vc * math.cos(w * s)
# contact duration: the root of xc after s = 0: a (cos th - 1) + b sin th = 0 with
# b = vc / w gives tan(th / 2) = b / a, th / 2 in (pi/2, pi)
th_c = 2 * (math.pi + math.atan((vc / w) / a))
tc = th_c / w
assert abs(xc(tc)) < 1e-15 and xc(0.5 * tc) < 0
period = 2 * t1 + tc            # up from a touch-down exit back to the next touch-down is 2 t1


def state(t):
    if t < t1:
        return x0 - g * t * t / 2, -g * t
    s = (t - t1) % period
    if s < tc:
        return xc(s), vcs(s)
    u = s - tc                   # flight, leaving x = 0 with -vc upwards
    return -vc * u - g * u * u / 2, -vc - g * u


t = common.times(1.0, 0.001)
xs = [state(s)[0] for s in t]
vs = [state(s)[1] for s in t]
common.write(__file__, ["x", "v"], t, [xs, vs])
