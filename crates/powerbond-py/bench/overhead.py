"""The Python package's overhead (not a timed test; docs/python.md quotes its figures).

1. 1,000 simulations of the compiled RC circuit (examples/verification/rc_discharge.toml,
   501 output instants each), each with a new resistance, from Python
   (``Compiled.simulate(params=...)``, arrays and all), against the same loop in Rust
   (``cargo run --release -p powerbond --example rc_overhead``): the ratio should be at
   most 1.2.
2. A 10 s run of the shaker (10,001 instants, 12 outputs): the result's arrays are made
   in one block and ``r["x"]`` is a view, so reading every output costs microseconds.

Run from the repository root after ``bash crates/powerbond-py/setup.sh``:

    target/pyenv/bin/python crates/powerbond-py/bench/overhead.py [RUNS]
    target/pyenv/bin/python crates/powerbond-py/bench/overhead.py --callgrind

``--callgrind`` counts instructions instead of seconds (valgrind's callgrind: the same
count whatever else the machine is doing): both loops at 10 and 210 runs, the
difference divided by 200 is the cost of one run, Python's over Rust's the ratio.
"""

import pathlib
import subprocess
import sys
import time

import numpy as np

import powerbond as pb

ROOT = pathlib.Path(__file__).resolve().parents[3]


def rust_reference(runs: int) -> float:
    out = subprocess.run(
        ["cargo", "run", "--release", "--quiet", "-p", "powerbond", "--example", "rc_overhead", str(runs)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    fields = dict(line.split("=", 1) for line in out.split())
    return float(fields["rust_seconds_per_run"]), float(fields["last_v"])


def python_loop(runs: int):
    c = pb.load(ROOT / "examples" / "verification" / "rc_discharge.toml").compile()
    last = 0.0
    start = time.perf_counter()
    for i in range(runs):
        r = c.simulate(params={"R": 1.0 + i * 1e-3})
        last = r["v"][-1]
    return (time.perf_counter() - start) / runs, last


def _callgrind(cmd) -> int:
    import re
    import tempfile

    with tempfile.NamedTemporaryFile(suffix=".cg") as f:
        err = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={f.name}", *cmd],
            cwd=ROOT, capture_output=True, text=True, check=True,
        ).stderr
    return int(re.search(r"Collected : (\d+)", err).group(1))


LOOP = """
import sys, powerbond as pb
c = pb.load("examples/verification/rc_discharge.toml").compile()
for i in range(int(sys.argv[1])):
    r = c.simulate(params={"R": 1.0 + i * 1e-3})
    last = r["v"][-1]
"""


def callgrind() -> None:
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "powerbond", "--example", "rc_overhead"],
        cwd=ROOT, check=True,
    )
    exe = ROOT / "target" / "release" / "examples" / "rc_overhead"
    per = {}
    for name, cmd in [("rust", [str(exe)]), ("python", [sys.executable, "-c", LOOP])]:
        lo, hi = (_callgrind(cmd + [str(n)]) for n in (10, 210))
        per[name] = (hi - lo) / 200
    print(
        f"RC, instructions per compiled run: Rust {per['rust'] / 1e6:.3f} M, "
        f"Python {per['python'] / 1e6:.3f} M, ratio {per['python'] / per['rust']:.3f}"
    )


def main() -> None:
    if sys.argv[1:] == ["--callgrind"]:
        callgrind()
        return
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    # best of three of each, alternating, against the noise of a shared machine
    rust, py = [], []
    for _ in range(3):
        r, rv = rust_reference(runs)
        p, pv = python_loop(runs)
        rust.append(r)
        py.append(p)
    assert abs(rv - pv) <= 1e-12 * abs(rv), (rv, pv)
    r, p = min(rust), min(py)
    print(f"RC, {runs} compiled runs: Rust {r * 1e6:.1f} us/run, Python {p * 1e6:.1f} us/run, ratio {p / r:.3f}")

    m = pb.load(ROOT / "examples" / "shaker" / "models" / "simplified.toml")
    t0 = time.perf_counter()
    res = m.simulate(t_end=10.0, dt_out=1e-3)
    solve = time.perf_counter() - t0
    t0 = time.perf_counter()
    cols = [res[n] for n in res.names]
    access = time.perf_counter() - t0
    assert all(np.shares_memory(c, res.values) for c in cols)
    print(
        f"shaker 10 s: {len(res)} instants x {len(res.names)} outputs, simulate {solve:.3f} s, "
        f"reading every output {access * 1e6:.1f} us (views, no copy)"
    )


if __name__ == "__main__":
    main()
