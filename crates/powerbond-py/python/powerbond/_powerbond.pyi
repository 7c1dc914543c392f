"""Type stubs of the native module powerbond._powerbond (re-exported by powerbond).

Units: every number is in coherent SI units (s, m, kg, Pa, m^3/s, V, A, ...) unless a
string with a unit is given; frequencies in Hz, phases in degrees, poles in rad/s.
"""

import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
#: A parameter value: a number in SI units, or a string with a unit ("210 bar").
ParamValue = Union[float, int, str]
Params = Mapping[str, ParamValue]
FloatArray = npt.NDArray[np.float64]
ComplexArray = npt.NDArray[np.complex128]

class Parameter:
    """A parameter of a model."""

    #: Name (``valve.Q_N`` for a component's parameter).
    name: str
    #: Value in coherent SI units (a derived parameter: its formula's value).
    value: float
    #: The unit as written in the model (None for a plain number or an expression).
    unit: Optional[str]
    #: The SI unit of ``value`` ("-" when dimensionless or unknown).
    si_unit: str
    #: Description from the model file.
    description: str
    #: True when the parameter is a formula in other parameters.
    derived: bool

class Stroke:
    """The causal stroke of one bond."""

    #: Bond name.
    bond: str
    #: The element power flows from.
    from_: str
    #: The element power flows to.
    to: str
    #: The element at the stroke end (the one that receives the effort).
    stroke_at: str
    #: The element that sets the effort.
    effort_by: str

class Loop:
    """An algebraic loop, or storage in derivative causality, resolved by compilation."""

    #: Elements on the loop.
    elements: List[str]
    #: The unknowns solved for.
    unknowns: List[str]
    #: True for the equations of storage elements in derivative causality.
    derivative: bool
    #: True when the loop is nonlinear and solved by Newton at each evaluation.
    newton: bool

class Causality:
    """What causality assignment decided; ``str()`` is the text of ``powerbond causality``."""

    #: Every bond's stroke.
    strokes: List[Stroke]
    #: Storage elements in integral causality (each a state).
    integral: List[str]
    #: Storage elements in derivative causality (eliminated).
    derivative: List[str]
    #: Resistors whose causality was a free choice.
    arbitrary: List[str]
    #: Loops resolved by compilation.
    loops: List[Loop]
    #: The assignment procedure step by step.
    steps: List[str]
    #: The report as ``powerbond causality`` prints it (the same as ``str()``).
    text: str

class Warning:
    """A guard-rail warning of a run (a monitor that held, the energy balance); not a
    failure. ``str()`` is the line ``powerbond simulate`` prints."""

    #: The monitor's name, or ``energy_balance``.
    name: str
    #: What it means.
    message: str
    #: First output instant at which it held (s).
    first_t: float
    #: Last output instant at which it held (s).
    last_t: float
    #: Output instants at which it held.
    count: int
    #: Output instants of the run.
    of: int
    #: The most extreme value of the quantity while it held.
    extreme: float
    #: The limit at that instant.
    limit: float
    #: The line ``powerbond simulate`` prints (the same as ``str()``).
    text: str

class SimResult:
    """The outputs of a simulation as numpy arrays, made once from the solver's output:
    ``r["x"]`` is a view into ``values`` (no copy)."""

    #: Output instants (s).
    @property
    def time(self) -> FloatArray: ...
    #: Output names in the model's order (without ``time``).
    @property
    def names(self) -> List[str]: ...
    #: All outputs, shape (len(names), len(time)): row k is output names[k].
    @property
    def values(self) -> FloatArray: ...
    #: The states, shape (len(state_names), len(time)), SI units.
    @property
    def states(self) -> FloatArray: ...
    #: State names (the rows of ``states``; empty for an experiment's result, whose
    #: states are not named by the experiment runner).
    @property
    def state_names(self) -> List[str]: ...
    #: Unit of each output and of ``time``: a symbol ("m", "Pa"), "" when dimensionless,
    #: None when it cannot be inferred.
    @property
    def units(self) -> Dict[str, Optional[str]]: ...
    #: Solver statistics: steps, rejected_steps, rhs_evals, jac_evals,
    #: lu_factorizations, events, restarts, and ``text`` (the line of ``--stats``).
    @property
    def stats(self) -> Dict[str, Any]: ...
    #: Guard-rail warnings of the run.
    @property
    def warnings(self) -> List[Warning]: ...
    #: What stopped the run early, None when it reached the end time.
    @property
    def error(self) -> Optional[str]: ...
    #: True when the run reached its end time.
    @property
    def ok(self) -> bool: ...
    #: The integration method used (what "auto" chose).
    @property
    def method(self) -> str: ...
    def __getitem__(self, name: str) -> FloatArray:
        """The output ``name`` (or "time") as a numpy view; KeyError for an unknown name."""
    def __contains__(self, name: str) -> bool: ...
    def __len__(self) -> int:
        """The number of output instants."""
    def keys(self) -> List[str]:
        """"time" and the output names."""
    def last(self, name: str) -> float:
        """The value of output ``name`` at the last instant."""
    def to_pandas(self) -> Any:
        """A pandas DataFrame: a ``time`` column and one column per output; the units in
        ``df.attrs["units"]``. Needs pandas."""

class Compiled:
    """A compiled model for many runs: ``simulate(params=...)`` sets parameter values in
    the compiled system (the others back to the model's) without recompiling. Runs on
    one ``Compiled`` take turns; use one per thread to run in parallel."""

    #: The parameter names.
    @property
    def parameter_names(self) -> List[str]: ...
    #: The state names.
    @property
    def states(self) -> List[str]: ...
    #: The output names.
    @property
    def outputs(self) -> List[str]: ...
    def simulate(
        self,
        params: Optional[Params] = None,
        t_end: Optional[float] = None,
        dt_out: Optional[float] = None,
        solver: Optional[str] = None,
        rtol: Optional[float] = None,
        atol: Union[float, str, None] = None,
        wall_clock_limit: Optional[float] = None,
        max_steps: Optional[int] = None,
        check: bool = True,
    ) -> SimResult:
        """Simulate with ``params`` (name -> number in SI units, or a string with a unit
        of the parameter's dimension, e.g. "210 bar"; no expressions) set; the other
        arguments as ``Model.simulate``. ValueError for an unknown name, a unit of
        another dimension or a value that is not finite."""

class LinearModel:
    """A linear state-space model dx' = A dx + B du, dy = C dx + D du about an
    operating point (SI units)."""

    #: State matrix, n x n.
    @property
    def A(self) -> FloatArray: ...
    #: Input matrix, n x m.
    @property
    def B(self) -> FloatArray: ...
    #: Output matrix, p x n.
    @property
    def C(self) -> FloatArray: ...
    #: Feedthrough matrix, p x m.
    @property
    def D(self) -> FloatArray: ...
    #: State names (rows of A and B, columns of A and C).
    @property
    def state_names(self) -> List[str]: ...
    #: Input names (columns of B and D).
    @property
    def input_names(self) -> List[str]: ...
    #: Output names (rows of C and D).
    @property
    def output_names(self) -> List[str]: ...
    #: The operating point's state, time (s), inputs, outputs and dx/dt.
    @property
    def x_op(self) -> FloatArray: ...
    @property
    def t_op(self) -> float: ...
    @property
    def u_op(self) -> FloatArray: ...
    @property
    def y_op(self) -> FloatArray: ...
    @property
    def dx_op(self) -> FloatArray: ...
    #: What the operating point is ("the initial state", "a steady state", ...).
    operating_point: str
    #: How it was found (Newton iterations, held states; "warning: ..." lines).
    notes: List[str]
    def poles(self) -> ComplexArray:
        """The eigenvalues of A (rad/s)."""
    def to_pandas(self) -> Dict[str, Any]:
        """{"A": DataFrame, "B": ..., "C": ..., "D": ...} with named rows and columns."""
    def to_matlab(self) -> str:
        """The model as a MATLAB script (``powerbond linearize --format matlab``)."""

class Bode:
    """A frequency response on a logarithmic grid with its figures (``powerbond bode``)."""

    #: The input name.
    input: str
    #: The output name ("L" for a loop transfer function).
    output: str
    #: Grid frequencies (Hz).
    @property
    def frequency_hz(self) -> FloatArray: ...
    #: 20 log10 |H| (dB).
    @property
    def magnitude_db(self) -> FloatArray: ...
    #: |H| (output units per input unit).
    @property
    def magnitude(self) -> FloatArray: ...
    #: Phase (deg), unwrapped along the grid.
    @property
    def phase_deg(self) -> FloatArray: ...
    #: H(j 2 pi f).
    @property
    def response(self) -> ComplexArray: ...
    def peak(self) -> Dict[str, Any]:
        """frequency_hz, magnitude, magnitude_db, at_edge (the peak at an end of the grid)."""
    def bandwidth_hz(self) -> Optional[float]:
        """The -3 dB bandwidth (Hz) relative to the low-frequency gain, or None."""
    def phase_crossing_hz(self, phase_deg: float = -90.0) -> Optional[float]:
        """Where the phase first crosses ``phase_deg`` (Hz), or None."""
    def margins(self) -> Dict[str, Optional[float]]:
        """gain_margin_db, phase_crossover_hz, phase_margin_deg, gain_crossover_hz."""
    def poles(self) -> ComplexArray:
        """The poles of the linear model (rad/s); ValueError for an experiment's response."""
    def to_csv(self) -> str:
        """The CSV ``powerbond bode`` writes (frequency_hz,magnitude_db,phase_deg)."""
    def to_pandas(self) -> Any:
        """A DataFrame with frequency_hz, magnitude_db, phase_deg."""
    def __len__(self) -> int: ...

class Model:
    """A validated model: read, its causality assigned and its equations derived."""

    #: ``[model] name``.
    @property
    def name(self) -> str: ...
    #: ``[model] description``.
    @property
    def description(self) -> str: ...
    #: The file it was read from (or the name given to ``loads``).
    @property
    def file(self) -> str: ...
    #: name -> Parameter, after component expansion, in the model's order.
    @property
    def parameters(self) -> Dict[str, Parameter]: ...
    #: State names.
    @property
    def states(self) -> List[str]: ...
    #: The initial state (SI), parallel to ``states``.
    @property
    def x0(self) -> List[float]: ...
    #: Output names.
    @property
    def outputs(self) -> List[str]: ...
    #: Unit of each output: a symbol, "" when dimensionless, None when unknown.
    @property
    def output_units(self) -> Dict[str, Optional[str]]: ...
    def causality(self) -> Causality:
        """The causal strokes and what causality decided (``powerbond causality``)."""
    def equations(self, latex: bool = False) -> str:
        """The state equations as text, or LaTeX (``powerbond equations``)."""
    def diagram(self, level: str = "flat", direction: str = "lr", format: str = "svg") -> str:
        """The bond graph as SVG (or Graphviz DOT with format="dot"); level "flat" or
        "components", direction "lr" or "tb" (``powerbond diagram``)."""
    def _repr_svg_(self) -> Optional[str]:
        """The SVG drawing, for notebooks."""
    def with_params(self, params: Params) -> "Model":
        """A copy with parameters overridden (numbers in SI, strings with a unit or
        expressions), checked like ``--set``."""
    def simulate(
        self,
        t_end: Optional[float] = None,
        dt_out: Optional[float] = None,
        params: Optional[Params] = None,
        solver: Optional[str] = None,
        rtol: Optional[float] = None,
        atol: Union[float, str, None] = None,
        energy: bool = False,
        wall_clock_limit: Optional[float] = None,
        max_steps: Optional[int] = None,
        check: bool = True,
    ) -> SimResult:
        """Simulate (``powerbond simulate``). Arguments left at None take the model's
        ``[simulation]`` values: ``t_end``, ``dt_out`` (s); ``solver`` ("auto", "bdf",
        "esdirk", "tr-bdf2", "explicit" (or "rk45", "tsit45"), "fixed-rosenbrock:H",
        "rk4:H" with the fixed step H in s); ``rtol``; ``atol`` (a number or
        "nominal"); ``energy`` adds the energy columns; ``wall_clock_limit`` (s) and
        ``max_steps`` stop long runs. ``params`` override parameters (numbers in SI units,
        strings with a unit such as "210 bar", or expressions).

        Raises ModelError (with the place) for a bad override that the model rejects,
        ValueError/TypeError for bad arguments, SimulationError with the partial result
        as ``.result`` when the run stops early (with ``check=False`` the result is
        returned, ``.error`` saying why). The GIL is released while it runs."""
    def compile(self, params: Optional[Params] = None, energy: bool = False) -> Compiled:
        """Compile for repeated runs with new parameter values (``Compiled.simulate``);
        ``params`` here are compiled in (expressions allowed)."""
    def linearize(
        self,
        inputs: Union[str, Sequence[str]],
        outputs: Union[str, Sequence[str], None] = None,
        at: Union[str, float, None] = None,
        hold: Union[str, Sequence[str], None] = None,
        settle: Optional[float] = None,
        params: Optional[Params] = None,
    ) -> LinearModel:
        """Linearise about an operating point (``powerbond linearize``). ``inputs``:
        sources, signal blocks or parameters; ``outputs`` default to all; ``at``:
        "initial" (default), "steady", "t=T" or a time in s; ``hold`` (states the
        steady-state search keeps) and ``settle`` (s simulated before it) with
        at="steady"."""
    def bode(
        self,
        input: str,
        output: str,
        rates: Union[str, Sequence[str], None] = None,
        loop: bool = False,
        f_min: float = 1.0,
        f_max: float = 1000.0,
        points: int = 400,
        at: Union[str, float, None] = None,
        hold: Union[str, Sequence[str], None] = None,
        settle: Optional[float] = None,
        params: Optional[Params] = None,
    ) -> Bode:
        """The frequency response input -> output (``powerbond bode``): ``rates`` carry the
        input's derivatives, ``loop=True`` gives the loop transfer function of the loop
        broken at the signal ``input``; ``points`` frequencies from ``f_min`` to ``f_max``
        (Hz), log-spaced; the operating point as for ``linearize``."""

class Check:
    """One checked acceptance bound."""

    #: Scenario (experiment) name.
    scenario: str
    #: Metric and signal, e.g. ``overshoot_percent(x)``.
    metric: str
    #: Measured value (NaN when it could not be computed).
    value: float
    #: The bound as text.
    bound: str
    #: Whether it holds.
    passed: bool
    #: Why it could not be computed, if so.
    note: str

class ExperimentResult:
    """The outcome of an experiment (``powerbond run``)."""

    #: The experiment's name.
    name: str
    #: "time" or "frequency".
    kind: str
    #: The experiment file.
    file: str
    #: The simulation with the experiment's columns (time experiments), else None.
    result: Optional[SimResult]
    #: The frequency response (frequency experiments), else None.
    frequency: Optional[Bode]
    #: The checked acceptance bounds.
    checks: List[Check]
    #: A failure that stopped the run, else None.
    error: Optional[str]
    #: Wall time of the run (s).
    seconds: float
    #: True when the run finished and every acceptance bound held.
    @property
    def passed(self) -> bool: ...
    #: The acceptance table: a DataFrame (scenario, metric, value, bound, passed, note)
    #: when pandas is installed, else a list of dicts.
    @property
    def acceptance(self) -> Any: ...
    def summary_csv(self) -> str:
        """The acceptance table as the summary.csv of ``powerbond run``."""

class SweepResult:
    """The table of a sweep (sweep.csv of ``powerbond sweep``): one row per run."""

    #: The table's text, as ``powerbond sweep`` writes it.
    table: str
    #: The sweep id.
    id: str
    #: The varied parameters and their SI units.
    params: List[str]
    units: List[str]
    #: The metric columns.
    metrics: List[str]
    #: The table's columns.
    columns: List[str]
    #: Runs done, failed, and with every acceptance bound held.
    runs: int
    failed: int
    passed: int
    def column(self, name: str) -> FloatArray:
        """A column as numbers (NaN where a run has none); KeyError for an unknown one."""
    def to_pandas(self) -> Any:
        """The table as a DataFrame (pandas.read_csv(..., comment="#"))."""
    def write(self, path: PathLike) -> None:
        """Write the table to ``path``."""
    def __len__(self) -> int: ...

def load(path: PathLike) -> Model:
    """Read, validate and compile a model file (TOML, docs/model-format.md). ModelError
    for a bad model, OSError for a file that cannot be read."""

def loads(text: str, name: str = "<string>") -> Model:
    """Read, validate and compile a model from its TOML text (``name`` in messages)."""

def metrics(
    time: Union[Sequence[float], FloatArray],
    signal: Union[Sequence[float], FloatArray],
    reference: Union[Sequence[float], FloatArray, None] = None,
    t_from: Optional[float] = None,
    t_to: Optional[float] = None,
    t_step: Optional[float] = None,
) -> Dict[str, Optional[float]]:
    """Step-response and tracking metrics (``powerbond metrics``) over [t_from, t_to]
    (default: all), the step at ``t_step`` (default: the window's start): initial,
    final_value, step, t10, t90, rise_time, settling_time_2, settling_time_5 (s from
    the step, None when not reached), overshoot_percent, peak_value, peak_time; with a
    reference also steady_state_error, tracking_rms, tracking_mean, tracking_max_abs,
    tracking_time_of_max."""

def run_experiment(
    path: PathLike, params: Optional[Params] = None, check: bool = True
) -> ExperimentResult:
    """Run one experiment file (``powerbond run FILE``); SimulationError (the
    ExperimentResult as ``.result``) when its run stops early; failed bounds do not
    raise (see ``.passed``)."""

def run_experiments(
    path: PathLike, params: Optional[Params] = None, check: bool = True
) -> List[ExperimentResult]:
    """Run every experiment of a folder (``powerbond run FOLDER``), in file-name order."""

def sweep(
    experiment: PathLike,
    vary: Union[Mapping[str, Any], Sequence[str], str],
    samples: Optional[int] = None,
    seed: int = 0,
    jobs: Optional[int] = None,
    params: Optional[Params] = None,
    progress: Optional[Callable[[int, int, int], None]] = None,
    check: bool = True,
) -> SweepResult:
    """The native sweep; ``powerbond.sweep`` adds the progress bar."""
