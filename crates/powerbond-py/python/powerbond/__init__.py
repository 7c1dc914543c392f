"""powerbond: bond-graph modelling and simulation from Python.

Load a model (``load``, ``loads``), look at it (``parameters``, ``states``,
``outputs``, ``causality()``, ``equations()``, ``diagram()``), simulate it
(``simulate``, ``compile().simulate``) into numpy arrays, linearise it
(``linearize``, ``bode``), measure responses (``metrics``), run experiments with
acceptance checks (``run_experiment``) and sweeps (``sweep``). The same meaning as the
``powerbond`` command line and the Rust library; see docs/python.md.
"""

from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union
import os

from ._errors import AnalysisError, ModelError, PowerbondError, SimulationError
from . import _powerbond
from ._powerbond import (
    Bode,
    Causality,
    Check,
    Compiled,
    ExperimentResult,
    LinearModel,
    Loop,
    Model,
    Parameter,
    SimResult,
    Stroke,
    SweepResult,
    Warning,
    load,
    loads,
    metrics,
    run_experiment,
    run_experiments,
)
from . import _progress

__version__: str = _powerbond.__version__

__all__ = [
    "AnalysisError",
    "Bode",
    "Causality",
    "Check",
    "Compiled",
    "ExperimentResult",
    "LinearModel",
    "Loop",
    "Model",
    "ModelError",
    "Parameter",
    "PowerbondError",
    "SimResult",
    "SimulationError",
    "Stroke",
    "SweepResult",
    "Warning",
    "load",
    "loads",
    "metrics",
    "run_experiment",
    "run_experiments",
    "sweep",
]


def sweep(
    experiment: Union[str, "os.PathLike[str]"],
    vary: Union[Mapping[str, Any], Sequence[str], str],
    samples: Optional[int] = None,
    seed: int = 0,
    jobs: Optional[int] = None,
    params: Optional[Mapping[str, Union[float, str]]] = None,
    progress: Union[bool, Callable[[int, int, int], None], None] = True,
    check: bool = True,
) -> SweepResult:
    """Run one experiment over a grid or a Monte Carlo sample of model parameters, in
    parallel (``powerbond sweep``); returns the sweep table as a ``SweepResult``.

    Args:
        experiment: the experiment file (TOML).
        vary: name -> values: ``"START:STOP:COUNT"``, ``"V1,V2,..."`` (a unit may
            follow: ``"180:210:4 bar"``), a list of numbers (SI) or strings, or
            ``"~normal(MEAN,SD)"``, ``"~uniform(LOW,HIGH)"``, ``"~lognormal(MU,SIGMA)"``
            (Monte Carlo, needs ``samples``); or a list of ``--vary`` specs such as
            ``"b=4,8,16"``. The grid is the cartesian product, the first varying slowest.
        samples: Monte Carlo samples for the ``~`` parameters.
        seed: seed of the Monte Carlo draws (the same seed gives the same table).
        jobs: runs in parallel (default: the number of cores).
        params: overrides in every run (name -> number in SI units or string with a unit).
        progress: True for a progress bar (tqdm when installed, in notebooks its
            widget; else a line on standard error when it is a terminal), False for
            none, or a callable ``progress(done, of, failed)`` called after each run.
        check: raise ``SimulationError`` (the table attached as ``.result``) when a run
            failed; with False the table is returned with the failed rows.
    """
    callback = _progress.make(progress, "sweep")
    if isinstance(callback, _progress._Line):
        import sys

        # a terminal, or a notebook (its output area redraws the line)
        if not (sys.stderr.isatty() or "ipykernel" in sys.modules):
            callback = None
    try:
        return _powerbond.sweep(
            os.fspath(experiment),
            vary,
            samples=samples,
            seed=seed,
            jobs=jobs,
            params=dict(params) if params is not None else None,
            progress=callback,
            check=check,
        )
    finally:
        close = getattr(callback, "close", None)
        if close is not None:
            close()
