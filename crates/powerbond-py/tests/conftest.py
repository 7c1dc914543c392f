"""Shared fixtures: the repository's root, its example models, and the `powerbond` CLI
binary the package's results are compared with (built by `cargo build --release` or
`cargo test --release --workspace`; POWERBOND_CLI names another)."""

import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
EXAMPLES = ROOT / "examples"
VERIFICATION = EXAMPLES / "verification"


def cli_path() -> pathlib.Path:
    given = os.environ.get("POWERBOND_CLI")
    if given:
        return pathlib.Path(given)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "release" / "powerbond"


@pytest.fixture(scope="session")
def cli():
    """Run the CLI: cli(args..., check_code=0) -> CompletedProcess (text)."""
    exe = cli_path()
    if not exe.is_file():
        pytest.fail(
            f"the powerbond CLI is not built at {exe}: run `cargo build --release -p powerbond-cli` "
            "(or set POWERBOND_CLI)"
        )

    def run(*args, code=0, cwd=ROOT):
        p = subprocess.run(
            [str(exe), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=300
        )
        if code is not None and p.returncode != code:
            raise AssertionError(
                f"powerbond {' '.join(map(str, args))}: exit {p.returncode}, expected {code}\n"
                f"stdout: {p.stdout[-2000:]}\nstderr: {p.stderr[-2000:]}"
            )
        return p

    return run


def read_csv(path):
    """The CLI's CSV: (names without units, units, {name: list of floats})."""
    import numpy as np

    lines = pathlib.Path(path).read_text().splitlines()
    header = lines[0].split(",")
    names, units = [], []
    for h in header:
        if h.endswith("]") and " [" in h:
            n, u = h[:-1].split(" [", 1)
        else:
            n, u = h, ""
        names.append(n)
        units.append(u)
    data = np.array([[float(v) for v in l.split(",")] for l in lines[1:] if l], dtype=float)
    return names, units, {n: data[:, k] for k, n in enumerate(names)}
