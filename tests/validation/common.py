"""Shared helpers of the validation references (tests/validation/*/gen.py).

Each gen.py computes its case's reference trajectory from an independent source (a closed
form, or an ODE derived by hand and solved by scipy at rtol 1e-12) and writes reference.csv
beside itself. Run from anywhere: python3 tests/validation/<case>/gen.py
"""
import csv
import os


def times(t_end, dt):
    n = int(round(t_end / dt))
    return [k * dt for k in range(n + 1)]


def write(path_of_gen, names, t, columns):
    out = os.path.join(os.path.dirname(os.path.abspath(path_of_gen)), "reference.csv")
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time"] + list(names))
        for k, tk in enumerate(t):
            w.writerow([repr(float(tk))] + [repr(float(c[k])) for c in columns])
    print(f"wrote {out}: {len(t)} rows")
