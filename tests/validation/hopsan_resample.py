"""Shared by the hopsan_* cases' gen.py: read one of Hopsan's validation files (plain
CSV, `time, value` rows, Hopsan/hopsan `Models/Example Models Validations/`, Apache-2.0)
from a Hopsan checkout at a given commit and resample it linearly onto a uniform grid.

Standard library only. The Hopsan repository is read with `git show COMMIT:PATH`, so the
argument is the path of a clone (a bare one works)."""

import bisect
import subprocess
import sys

HOPSAN_COMMIT = "0c3995ee4eaae95adae1e76642bcedc87c886322"
ATM = 1e5  # Pa: Hopsan's tank pressure, the atmosphere of its absolute pressures


def read_hopsan(repo, path, column=1):
    """(times, values) of one column of a Hopsan validation CSV at HOPSAN_COMMIT."""
    text = subprocess.run(
        ["git", "-C", repo, "show", f"{HOPSAN_COMMIT}:{path}"],
        check=True, capture_output=True, text=True,
    ).stdout
    t, v = [], []
    for line in text.splitlines():
        if not line.strip():
            continue
        cells = [float(c) for c in line.split(",")]
        t.append(cells[0])
        v.append(cells[column])
    return t, v


def resample(t, v, t_end, dt):
    """Linear interpolation of (t, v) at 0, dt, ..., t_end (ends held)."""
    n = int(round(t_end / dt))
    out = []
    for k in range(n + 1):
        tk = k * dt
        i = bisect.bisect_left(t, tk)
        if i <= 0:
            out.append((tk, v[0]))
        elif i >= len(t):
            out.append((tk, v[-1]))
        else:
            a = (tk - t[i - 1]) / (t[i] - t[i - 1])
            out.append((tk, v[i - 1] * (1 - a) + v[i] * a))
    return out


def write(path, names, rows):
    """reference.csv: `time,NAME...`, one row per instant."""
    with open(path, "w") as f:
        f.write("time," + ",".join(names) + "\n")
        for r in rows:
            f.write(",".join(repr(round(x, 12)) for x in r) + "\n")


def repo_arg():
    if len(sys.argv) != 2:
        sys.exit(f"usage: python3 {sys.argv[0]} PATH_OF_A_HOPSAN_CLONE")
    return sys.argv[1]
