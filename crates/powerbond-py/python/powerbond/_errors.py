"""The exceptions of powerbond: every failure of a model, a run or an analysis is one of
these (or a ValueError/TypeError for a bad argument, an OSError for a file); none
crashes the interpreter."""

from typing import Any, Optional

__all__ = ["PowerbondError", "ModelError", "SimulationError", "AnalysisError"]


class PowerbondError(Exception):
    """Base class of the package's own exceptions."""


class ModelError(PowerbondError, ValueError):
    """A model or experiment file that is wrong: ``str(e)`` is the message the CLI
    prints (``file:line:column: message``); the facts are attributes.

    Attributes:
        file: the file (or the name given to ``loads``).
        line: 1-based line, ``None`` when the error is about the whole file.
        column: 1-based column, ``None`` when unknown.
        kind: what is wrong: ``syntax``, ``io``, ``encoding``, ``type``,
            ``unknown_type``, ``unknown_key``, ``unknown_name``, ``port``, ``missing``,
            ``unit``, ``duplicate``, ``connection``, ``domain``, ``non_physical``,
            ``expression``, ``cycle``, ``version``, or ``compile`` (causality or the
            equations could not be derived).
        message: the message without the place.
    """

    def __init__(
        self,
        text: str,
        file: str = "",
        line: Optional[int] = None,
        column: Optional[int] = None,
        kind: str = "",
        detail: str = "",
    ) -> None:
        super().__init__(text)
        self.file = file
        self.line = line
        self.column = column
        self.kind = kind
        self.message = detail or text


class SimulationError(PowerbondError, RuntimeError):
    """A run that stopped before its end (the solver failed, a step or wall-clock budget
    ran out) or a sweep with failed runs. What was computed is kept:

    Attributes:
        result: the partial ``SimResult`` (or the ``ExperimentResult``, the
            ``SweepResult``).
        time: the last output instant computed (s), ``None`` when unknown.
    """

    def __init__(self, text: str, result: Any = None, time: Optional[float] = None) -> None:
        super().__init__(text)
        self.result = result
        self.time = time


class AnalysisError(PowerbondError, RuntimeError):
    """An analysis that failed on good input: no steady state found, an eigenvalue
    problem that did not converge, a metric that cannot be computed."""
