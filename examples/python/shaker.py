"""The shaker's closed-loop step (Arvani et al. 2011, fig. 11) from Python: run the
experiment examples/shaker/experiments/step.toml with the powerbond package, print its
acceptance table and draw the piston position against the reference, the valve command
and the chamber pressures with matplotlib.

    python examples/python/shaker.py [OUTPUT.png]

matplotlib is optional: without it the figures and the table are printed and the plot
is skipped with a message. Headless (CI): MPLBACKEND=Agg.
"""

import pathlib
import sys

import powerbond as pb

HERE = pathlib.Path(__file__).resolve().parent
EXPERIMENT = HERE.parent / "shaker" / "experiments" / "step.toml"


def main() -> int:
    out = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path("shaker-step.png")
    res = pb.run_experiment(EXPERIMENT)
    r = res.result
    for c in res.checks:
        print(f"{c.metric:32} {c.value:12.6g}  {c.bound:24} {'PASS' if c.passed else 'FAIL'}")
    m = pb.metrics(r.time, r["x"], reference=r["r"])
    print(
        f"rise time {m['rise_time'] * 1e3:.1f} ms, 2 % settling {m['settling_time_2'] * 1e3:.1f} ms, "
        f"overshoot {m['overshoot_percent']:.2f} %"
    )
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)")
        return 0 if res.passed else 1
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, sharex=True, figsize=(7, 8))
    ax1.plot(r.time, r["r"] * 1e3, "--", label="reference r")
    ax1.plot(r.time, r["x"] * 1e3, label="piston x")
    ax1.set_ylabel("position (mm)")
    ax1.legend()
    ax1.set_title("Shaker closed-loop step (paper fig. 11)")
    ax2.plot(r.time, r["u"], label="valve command u")
    ax2.set_ylabel(f"u ({r.units['u'] or '-'})")
    ax2.legend()
    ax3.plot(r.time, r["p_A"] / 1e5, label="p_A")
    ax3.plot(r.time, r["p_B"] / 1e5, label="p_B")
    ax3.set_ylabel("pressure (bar)")
    ax3.set_xlabel("time (s)")
    ax3.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"written {out}")
    return 0 if res.passed else 1


if __name__ == "__main__":
    sys.exit(main())
