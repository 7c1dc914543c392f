"""Type stubs of powerbond (the classes are those of powerbond._powerbond)."""

import os
from typing import Any, Callable, Mapping, Optional, Sequence, Union

from ._errors import AnalysisError as AnalysisError
from ._errors import ModelError as ModelError
from ._errors import PowerbondError as PowerbondError
from ._errors import SimulationError as SimulationError
from ._powerbond import Bode as Bode
from ._powerbond import Causality as Causality
from ._powerbond import Check as Check
from ._powerbond import Compiled as Compiled
from ._powerbond import ExperimentResult as ExperimentResult
from ._powerbond import LinearModel as LinearModel
from ._powerbond import Loop as Loop
from ._powerbond import Model as Model
from ._powerbond import Parameter as Parameter
from ._powerbond import SimResult as SimResult
from ._powerbond import Stroke as Stroke
from ._powerbond import SweepResult as SweepResult
from ._powerbond import Warning as Warning
from ._powerbond import load as load
from ._powerbond import loads as loads
from ._powerbond import metrics as metrics
from ._powerbond import run_experiment as run_experiment
from ._powerbond import run_experiments as run_experiments

__version__: str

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
    parallel (``powerbond sweep``): ``vary`` name -> "START:STOP:COUNT", "V1,V2,...",
    a list of values or "~normal(MEAN,SD)" (with ``samples``); ``progress`` True for a
    bar (tqdm when installed), a callable ``progress(done, of, failed)``, or False;
    SimulationError (the table as ``.result``) when a run failed, unless check=False."""
