"""Closed form of the lossless LC ladder: x(t) = expm(A t) x0 (scipy.linalg.expm, the
linear ODE's exact solution; x = [p1, q1, ..., p5, q5]), and the stored energy, which
is constant. The eigenvalues of A are checked against 2 / sqrt(L C) sin((2j-1) pi/(4N+2))."""
import math, os, sys
import numpy as np
from scipy.linalg import expm
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import common

N, L, C, q1 = 5, 1e3, 1e-9, 1e-9
n = 2 * N
A = np.zeros((n, n))
for k in range(N):
    ip, iq = 2 * k, 2 * k + 1
    if k > 0:
        A[ip, 2 * (k - 1) + 1] += 1 / C
    A[ip, iq] -= 1 / C
    A[iq, ip] += 1 / L
    if k < N - 1:
        A[iq, 2 * (k + 1)] -= 1 / L
w = np.sort(np.abs(np.linalg.eigvals(A).imag))[::2]
w_exact = [2 / math.sqrt(L * C) * math.sin((2 * j - 1) * math.pi / (4 * N + 2)) for j in range(1, N + 1)]
assert np.allclose(w, w_exact, rtol=1e-9), (w, w_exact)
x0 = np.zeros(n)
x0[1] = q1
t = common.times(0.05, 0.0001)
# D^-1 A D balanced with D = diag(sqrt(L), sqrt(C)) per cell, so expm sees entries of one size
d = np.array([math.sqrt(L) if i % 2 == 0 else math.sqrt(C) for i in range(n)])
B = (A * d[None, :]) / d[:, None]
X = [d * (expm(B * s) @ (x0 / d)) for s in t]
v1 = [x[1] / C for x in X]
v5 = [x[9] / C for x in X]
i1 = [x[0] / L for x in X]
i5 = [x[8] / L for x in X]
E = [sum(x[2 * k + 1] ** 2 / (2 * C) + x[2 * k] ** 2 / (2 * L) for k in range(N)) for x in X]
common.write(__file__, ["v1", "v5", "i1", "i5", "E"], t, [v1, v5, i1, i5, E])
