"""Model definitions: the declarative layer of locomotor.

A hybrid model (AKH-factored sec. 2) is a set of *modes* (charts).  Each mode
has a flow, the *events* that may end it (threshold functions with a crossing
direction, a target mode and a transition map) and, optionally, a closed-form
flow.  A model also names its parameters and its Poincare *sections*.

The model declares; the engine decides.  Nothing here is compiled: the
functions a model names are plain Python functions whose *source* is copied
into a generated module (see :mod:`locomotor.engine.codegen`) and compiled by
numba with ``cache=True`` there.  The contract for those functions:

* They are plain ``def`` functions without decorators, defined in a file (so
  that :func:`inspect.getsource` finds them), and self-contained: they may use
  ``math``, ``np`` (numpy), the model's ``helpers`` (other plain functions,
  copied too) and the model's ``constants``; nothing else from their module.
* ``p`` holds the model's parameters (and its derived ones): read them by
  name, ``p.k`` (compiled as ``p[i]``, in declaration order, at no cost);
  ``x`` the state of the current mode (``len(mode.states)`` entries; arrays
  passed in may be longer, use only the leading entries), read and written
  by name too, ``x.z`` and ``x_new.psi = ...`` (see :class:`Model` for
  whose layout each argument has, :class:`StateLayout` for families).

=================  =========================================  ===============
role               signature                                  returns
=================  =========================================  ===============
flow               ``f(t, x, p, dx)``                          writes ``dx``
threshold          ``h(x, x_entry, tau, p)``                   float
transition map     ``T(x, p, x_new)``                          writes ``x_new``
event condition    ``when(x, x_entry, tau, p)``                bool
closed-form flow   ``phi(tau, x_entry, p, x)``                 writes ``x``
closed-form step   ``dt(x_entry, p)``                          float
section lift       ``lift(z, p, s, x)``                        writes ``x``
section reduce     ``reduce(x, p, s, z)``                      writes ``z``
=================  =========================================  ===============

``x_entry`` is the state on entering the mode and ``tau`` the time since
entry: AKH-factored lets thresholds depend on both (its eq. 11 is a touchdown
condition written in the liftoff state and the time of flight).

Crossing convention (Drake's half-open interval): an event with direction
+1 fires when its threshold goes from < 0 to >= 0, direction -1 from > 0 to
<= 0, direction 0 either way.  A threshold that is exactly zero at the start of
a step does not fire, so a heelstrike guard that is zero right after its own
transition does not re-fire.
"""
from __future__ import annotations

import functools
import math
import re
from itertools import pairwise
from dataclasses import dataclass, field
from functools import cached_property
from typing import Callable, Mapping, Sequence

import numpy as np

from .suggest import did_you_mean

__all__ = ["Param", "Event", "Mode", "Section", "Model", "ModelError", "LocomotorRuntimeError", "ParamVector",
           "StateLayout", "StateVector", "Helper", "SymmetricOrbitSpec", "check_integer", "check_number",
           "INT64_MAX"]

INT64_MAX = 2 ** 63 - 1


class ModelError(ValueError):
    """Bad input: an invalid model definition, parameter value, state or
    option.  The message is one line naming the argument and what is allowed."""


class LocomotorRuntimeError(RuntimeError):
    """Valid input whose computation could not be carried out: a return map
    undefined at a point, an unusable compiled-code cache.  Outcomes that a
    run reports (fell, zeno, limits, no convergence) are results, not errors."""


def _range_text(low, high, closed: str) -> str:
    lo_br = "[" if closed in ("low", "both") else "("
    hi_br = "]" if closed in ("high", "both") else ")"
    return f"{lo_br}{low:g}, {high:g}{hi_br}"


def check_number(name: str, value, low: float = -math.inf, high: float = math.inf, closed: str = "",
                 unit: str = "") -> float:
    """``value`` as a float, or a ModelError naming ``name`` and the range
    (open at both ends unless ``closed`` is "low", "high" or "both");
    booleans and strings are not numbers here.

    Parameters
    ----------
    name : str
        The argument's name, as the error message says it.
    value : float or int
        The value to check.
    low, high : float, optional
        The ends of the allowed range (default: the whole real line).
    closed : {"", "low", "high", "both"}, optional
        The ends that belong to the range.
    unit : str, optional
        Written after the range in the message.

    Returns
    -------
    float

    Raises
    ------
    ModelError
        ``value`` is not a number, is NaN or lies outside the range.

    Examples
    --------
    >>> from locomotor.model import check_number
    >>> check_number("rtol", 1e-9, 0.0, 1.0)
    1e-09
    >>> check_number("rtol", 2, 0.0, 1.0)
    Traceback (most recent call last):
    ...
    locomotor.model.ModelError: rtol = 2 is out of range; allowed: (0, 1)
    """
    if type(value) is float and low < value < high:  # inside the range, whichever ends are closed
        return value
    allowed = _range_text(low, high, closed) + (f" {unit}" if unit else "")
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise ModelError(f"{name} = {value!r} is not a number; allowed: {allowed}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{name} = {value!r} is not a number; allowed: {allowed}") from None
    lo_ok = v >= low if closed in ("low", "both") else v > low
    hi_ok = v <= high if closed in ("high", "both") else v < high
    if math.isnan(v) or not (lo_ok and hi_ok):
        raise ModelError(f"{name} = {value!r} is out of range; allowed: {allowed}")
    return v


def check_integer(name: str, value, low: int = 1, high: int = INT64_MAX) -> int:
    """``value`` as an int in [low, high] (the engine's int64 at most), or a
    ModelError naming ``name`` and the range; booleans are not integers here.

    Parameters
    ----------
    name : str
        The argument's name, as the error message says it.
    value : int
        The value to check.
    low, high : int, optional
        The ends of the allowed range, both allowed (default 1 to 2**63 - 1).

    Returns
    -------
    int

    Raises
    ------
    ModelError
        ``value`` is not an integer (a bool is not) or lies outside [low, high].

    Examples
    --------
    >>> from locomotor.model import check_integer
    >>> check_integer("crossings", 3)
    3
    >>> check_integer("crossings", 0)
    Traceback (most recent call last):
    ...
    locomotor.model.ModelError: crossings = 0 is out of range; allowed: integers in [1, 9223372036854775807]
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ModelError(f"{name} = {value!r} is not an integer; allowed: integers in [{low}, {high}]")
    if not low <= value <= high:
        raise ModelError(f"{name} = {value!r} is out of range; allowed: integers in [{low}, {high}]")
    return int(value)


class ParamVector(np.ndarray):
    """A model's parameter vector whose entries are also attributes by name
    (``p.k``), as model functions read them: in compiled code the generator
    turns ``p.k`` into ``p[i]``; called from Python, a model function reads
    the attribute of this array.

    Parameters
    ----------
    values : array_like of float
        The parameter values, in declaration order (then the derived ones).
    names : tuple of str
        The name of each entry.

    Examples
    --------
    >>> from locomotor.model import ParamVector
    >>> p = ParamVector([20000.0, 80.0], ("k", "m"))
    >>> p.k, p.m
    (20000.0, 80.0)
    """

    def __new__(cls, values, names: tuple[str, ...]):
        obj = np.asarray(values, dtype=np.float64).view(cls)
        obj._names = names
        return obj

    def __array_finalize__(self, obj):
        self._names = getattr(obj, "_names", ())

    def __getattr__(self, name: str) -> float:
        names = self.__dict__.get("_names", ())
        if name in names:
            return float(self[names.index(name)])
        raise AttributeError(f"no parameter {name!r}; parameters: {', '.join(names)}")

    def __reduce__(self):
        return (ParamVector, (np.asarray(self), self._names))


@dataclass(frozen=True)
class StateLayout:
    """Where each state of a mode sits in its state vector: ``index`` by
    name, and ``families`` (name -> (first entry, stride, count)) for
    indexed states such as a hexapod's six legs, read ``x.fx[i]`` and
    compiled as ``x[first + stride * i]``.  A family is either declared
    (:attr:`Mode.families`) or implied by numbered names: states ``fx0``,
    ``fx1``, ... ``fx5`` (numbered from 0, evenly spaced in the vector, no
    state called ``fx``) form the family ``fx``.

    Parameters
    ----------
    mode : str
        The mode's name (for error messages).
    names : tuple of str
        The states in vector order.
    families : mapping of str to (int, int, int)
        Each family's first entry, stride and count; :meth:`of` finds them.
    """

    mode: str
    names: tuple[str, ...]
    families: Mapping[str, tuple[int, int, int]]

    @cached_property
    def index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    @classmethod
    def of(cls, mode: str, names: tuple[str, ...], declared: Mapping[str, Sequence[str]] = ()) -> StateLayout:
        index = {n: i for i, n in enumerate(names)}
        families: dict[str, tuple[int, int, int]] = {}
        numbered: dict[str, dict[int, int]] = {}
        for i, n in enumerate(names):
            m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*?)(0|[1-9][0-9]*)", n)
            if m and m.group(1) not in index:
                numbered.setdefault(m.group(1), {})[int(m.group(2))] = i
        for fam, members in numbered.items():
            entries = [members.get(k) for k in range(len(members))]
            if len(entries) >= 2 and None not in entries:
                stride = entries[1] - entries[0]
                if stride > 0 and all(b - a == stride for a, b in pairwise(entries)):
                    families[fam] = (entries[0], stride, len(entries))
        for fam, members in dict(declared).items():
            members = tuple(members)
            where = f"mode {mode!r}: family {fam!r}"
            if fam in index:
                raise ModelError(f"{where} has the name of a state; name the family differently")
            unknown = [n for n in members if n not in index]
            if unknown:
                raise ModelError(f"{where} names {unknown[0]!r}, not a state; states: {', '.join(names)}")
            entries = [index[n] for n in members]
            stride = entries[1] - entries[0] if len(entries) >= 2 else 1
            if len(entries) < 2 or stride <= 0 or any(b - a != stride for a, b in pairwise(entries)):
                raise ModelError(f"{where} = {members}: allowed: two or more states evenly spaced in "
                                 "the mode's state order, first to last")
            families[fam] = (entries[0], stride, len(entries))
        return cls(mode, tuple(names), families)

    def describe(self) -> str:
        """The states and families, for error messages."""
        fams = ", ".join(f"{f}[0..{n - 1}]" for f, (_, _, n) in self.families.items())
        return ", ".join(self.names) + (f"; families: {fams}" if fams else "")


class StateVector(np.ndarray):
    """A view of a mode's state vector whose entries are also attributes by
    name (``x.z``, ``dx.zdot = ...``, ``x.fx[i]``), as model functions read
    and write them: in compiled code the generator turns ``x.z`` into
    ``x[i]``; called from Python (a reference executor, a test), a model
    function gets this view of the same memory (:meth:`Mode.named`).

    Parameters
    ----------
    values : array_like of float
        The state (a view of it is returned, sharing its memory).
    layout : StateLayout
        Where each named state sits.
    """

    def __new__(cls, values, layout: StateLayout):
        obj = np.asarray(values, dtype=np.float64).view(cls)
        object.__setattr__(obj, "_layout", layout)
        return obj

    def __array_finalize__(self, obj):
        object.__setattr__(self, "_layout", getattr(obj, "_layout", None))

    def _where(self, name: str):
        layout = object.__getattribute__(self, "__dict__").get("_layout")
        if layout is not None:
            if name in layout.index:
                return layout.index[name]
            if name in layout.families:
                return layout.families[name]
        return None

    def __getattribute__(self, name: str):
        # a state wins over an array attribute of its name (a state "T", "size")
        if name[:1] != "_":
            where = object.__getattribute__(self, "_where")(name)
            if where is not None:
                if isinstance(where, tuple):
                    first, stride, count = where
                    return np.asarray(self)[first: first + stride * count: stride]
                return float(np.asarray(self)[where])
        return object.__getattribute__(self, name)

    def __getattr__(self, name: str):
        layout = self.__dict__.get("_layout")
        raise AttributeError(f"no state {name!r}" + (f" in mode {layout.mode!r}; states: {layout.describe()}"
                                                   if layout is not None else ""))

    def __setattr__(self, name: str, value) -> None:
        where = self._where(name)
        if where is None or isinstance(where, tuple):
            object.__setattr__(self, name, value)
        else:
            np.asarray(self)[where] = value

    def __reduce__(self):
        return (StateVector, (np.asarray(self), self._layout))


@dataclass(frozen=True)
class Helper:
    """A model helper whose arguments include states: ``states`` maps an
    argument name to the mode whose layout it has, so that the helper reads
    ``x.z`` (``Helper(leg_force, x="stance")``).  Plain functions in
    ``Model.helpers`` bind no states (they may still take states and index
    them by position, or take numbers).

    Parameters
    ----------
    fn : callable
        The helper function, called from the model's functions.
    **states : str
        Argument name -> the mode whose state layout that argument has.
    """

    fn: Callable
    states: Mapping[str, str] = field(default_factory=dict)

    def __init__(self, fn: Callable, **states: str):
        object.__setattr__(self, "fn", fn)
        object.__setattr__(self, "states", dict(states))

    @property
    def __name__(self) -> str:
        return self.fn.__name__


@dataclass(frozen=True)
class Param:
    """A named scalar parameter with unit, default and valid range.

    The range is open at both ends unless ``closed`` names the ends that are
    allowed (``"low"``, ``"high"`` or ``"both"``).

    Parameters
    ----------
    name : str
        The name, read in model functions as ``p.name``.
    default : float
        The value used when none is given.
    unit : str, optional
        The unit, shown in tables and messages.
    low, high : float, optional
        The ends of the valid range (default: unbounded).
    closed : {"", "low", "high", "both"}, optional
        The ends that are themselves valid.
    doc : str, optional
        One line saying what the parameter is.

    Examples
    --------
    >>> from locomotor import Param
    >>> k = Param("k", 20000.0, "N/m", 0.0, closed="")
    >>> k.range_text(), k.check(1.5e4)
    ('(0, inf)', 15000.0)
    """

    name: str
    default: float
    unit: str = ""
    low: float = -math.inf
    high: float = math.inf
    closed: str = ""
    doc: str = ""

    def range_text(self) -> str:
        return _range_text(self.low, self.high, self.closed)

    def check(self, value: float, what: str = "parameter") -> float:
        """Return ``value`` as float, or raise ModelError naming this parameter."""
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ModelError(f"{what} {self.name!r} must be a number, got {value!r}") from None
        if self.low < v < self.high:  # inside the range, whichever ends are closed
            return v
        lo_ok = v >= self.low if self.closed in ("low", "both") else v > self.low
        hi_ok = v <= self.high if self.closed in ("high", "both") else v < self.high
        if math.isnan(v) or not (lo_ok and hi_ok):
            unit = f" {self.unit}" if self.unit else ""
            raise ModelError(
                f"{what} {self.name!r} = {value!r} is out of range; "
                f"allowed: {self.range_text()}{unit}"
            )
        return v


@dataclass(frozen=True)
class Event:
    """A named threshold function of a mode (a witness function in Drake).

    * ``target`` is a mode name: a transition, with transition map ``reset``
      (identity when omitted; required when the dimension changes).
    * ``terminal`` is a reason: the simulation ends with outcome ``fell`` and
      that reason (the body touches the ground, the walker falls).
    * neither: an *observer* event, logged and usable as a Poincare section,
      that changes nothing (an apex, a mid-stance crossing).

    ``when`` (optional) rejects crossings where it is false, e.g. the
    simplest walker's scuffing near theta = 0.

    ``args`` (literal numbers) follow the usual arguments of the event's
    threshold, condition and transition map: ``Event("touchdown-2",
    touchdown, -1, reset=touch, args=(2,))`` calls ``touchdown(x, x_entry,
    tau, p, 2)`` and ``touch(x, p, x_new, 2)``, so that one function serves
    every leg (the literal is written into the generated call).

    Parameters
    ----------
    name : str
        The event's name (events, sections and outcomes refer to it).
    threshold : callable
        ``threshold(x, x_entry, tau, p)``; the event happens where it crosses zero.
    direction : {-1, 0, 1}, optional
        The crossings that count: falling, both, rising.
    target : str, optional
        The mode entered (a transition).
    reset : callable, optional
        The transition map ``reset(x, p, x_new)``.
    terminal : str, optional
        The reason a run ends here with outcome ``fell``.
    when : callable, optional
        A condition ``when(x, x_entry, tau, p)``; a crossing where it is false is ignored.
    doc : str, optional
        One line saying what the event is.
    args : tuple of int or float, optional
        Literal arguments appended to the event's function calls.

    Raises
    ------
    ModelError
        ``args`` holds anything but finite int or float literals.
    """

    name: str
    threshold: Callable
    direction: int = 0
    target: str | None = None
    reset: Callable | None = None
    terminal: str | None = None
    when: Callable | None = None
    doc: str = ""
    args: tuple = ()

    def __post_init__(self):
        if not isinstance(self.args, tuple) or any(
                isinstance(a, (bool, np.bool_)) or not isinstance(a, (int, float, np.integer, np.floating))
                or not math.isfinite(a) for a in self.args):
            raise ModelError(f"event {self.name!r}: args = {self.args!r}; allowed: a tuple of finite "
                             "int or float literals")

    @property
    def kind(self) -> str:
        if self.terminal is not None:
            return "terminal"
        return "transition" if self.target is not None else "observer"


@dataclass(frozen=True)
class Mode:
    """A chart: its state names, flow and outgoing events.

    ``closed_form`` (with ``closed_form_step``, the spacing at which the
    engine samples thresholds along it) replaces integration, e.g. ballistic
    flight.  ``symmetry`` is an optional time-reversal involution given as a
    sequence of +-1 signs on the states (AKH-factored eq. 7, 9: S x with
    -S f(S x) = f(x)).  ``families`` (name -> member states, evenly spaced in
    ``states``) declares indexed states beyond the numbered ones
    (:class:`StateLayout`): ``{"slow": ("slow_a", "slow_b")}`` reads
    ``x.slow[k]``.  ``max_step`` caps the steps in this mode (the
    time scale of a threshold that is not polynomial along the flow, which a
    long step could step over; the run's own ``max_step`` applies as well).

    Parameters
    ----------
    name : str
        The mode's name.
    states : tuple of str
        The state names, in vector order.
    flow : callable
        The vector field ``flow(t, x, p, dx)``, writing the derivative into ``dx``.
    events : tuple of Event, optional
        The events that end or mark a stretch of this mode.
    closed_form : callable, optional
        The exact flow ``closed_form(tau, x_entry, p, x)``, replacing integration.
    closed_form_step : callable, optional
        The spacing at which thresholds are sampled along ``closed_form``.
    symmetry : tuple of float, optional
        The signs (+-1) of a time-reversal involution on the states.
    doc : str, optional
        One line saying what the mode is.
    families : mapping of str to tuple of str, optional
        Declared families of indexed states.
    max_step : float, optional
        The largest step in this mode (> 0).

    Raises
    ------
    ModelError
        ``max_step`` is not a positive number.
    """

    name: str
    states: tuple[str, ...]
    flow: Callable
    events: tuple[Event, ...] = ()
    closed_form: Callable | None = None
    closed_form_step: Callable | None = None
    symmetry: tuple[float, ...] | None = None
    doc: str = ""
    families: Mapping[str, tuple[str, ...]] = field(default_factory=dict, hash=False)
    max_step: float | None = None

    def __post_init__(self):
        if self.max_step is not None:
            check_number(f"mode {self.name!r}: max_step", self.max_step, 0.0, math.inf, "high")

    @property
    def dim(self) -> int:
        return len(self.states)

    @cached_property
    def layout(self) -> StateLayout:
        """Where the states sit in the vector (names and families)."""
        return StateLayout.of(self.name, tuple(self.states), self.families)

    def named(self, x) -> StateVector:
        """``x`` (this mode's state, or a longer buffer led by it) as a view
        whose states read and write by name, for calling the model's
        functions from Python."""
        return StateVector(x, self.layout)


@dataclass(frozen=True)
class Section:
    """A Poincare section: an event of a mode and reduced coordinates on it.

    Points of the section are states just after ``event`` of ``mode``: in the
    event's target mode for a transition (after its transition map), in
    ``mode`` itself for an observer.  The return map starts from ``lift(z)``
    in that mode (with the entry state equal to the lifted state and tau = 0)
    and stops at the next occurrence of ``event``; the state just after it is
    reduced by ``reduce``.  ``check(z, params, fixed)`` receives dicts by
    name.  ``fixed`` are the
    section's own constants (e.g. the energy of an apex section), passed to
    lift and reduce as the array ``s``.  ``check(z, params, fixed)`` is an
    optional Python validator that raises :class:`ModelError` for reduced
    points that cannot be lifted (an apex below touchdown height).
    ``check_fixed(params, fixed)`` (optional) raises :class:`ModelError`
    naming the constant when the section constants leave no point to lift
    (an energy below that of the lowest apex).

    Parameters
    ----------
    name : str
        The section's name.
    mode, event : str
        The mode and the event of that mode at which the section lies.
    coords : tuple of str
        The names of the reduced coordinates.
    lift : callable
        ``lift(z, p, s, x)``: the full state from the reduced point ``z``.
    reduce : callable
        ``reduce(x, p, s, z)``: the reduced point of a state.
    fixed : tuple of Param, optional
        The section's own constants, passed to ``lift`` and ``reduce`` as ``s``.
    check : callable, optional
        ``check(z, params, fixed)``: raises ModelError for a point that cannot be lifted.
    doc : str, optional
        One line saying what the section is.
    check_fixed : callable, optional
        ``check_fixed(params, fixed)``: raises ModelError for constants that leave no point.
    warm_up : int, optional
        Where the model's ``x0`` does not lie on the gait (a drop), the
        default guess of the return map's fixed point is found by running:
        the model from ``x0`` for ``warm_up`` crossings of this section, the
        last crossing whose state reduces to a point (0: no run, ``x0``
        reduced).
    """

    name: str
    mode: str
    event: str
    coords: tuple[str, ...]
    lift: Callable
    reduce: Callable
    fixed: tuple[Param, ...] = ()
    check: Callable | None = None
    doc: str = ""
    check_fixed: Callable | None = None
    warm_up: int = 0

    @property
    def dim(self) -> int:
        return len(self.coords)


@dataclass(frozen=True)
class SymmetricOrbitSpec:
    """What shooting for symmetric fixed points from mid-stance needs of a
    stance/flight model (AKH-factored sec. 3.1), declared by the model:
    the names of its modes, events, flight states and stance parameters,
    and ``mid_stance(p, E, zeta_b, thetadot_b)``: the stance state on the
    fixed set of the stance symmetry (mid-stance) with energy E, leg length
    zeta_b and pitch rate thetadot_b, or None where E is too low for it.
    ``pitch`` / ``pitch_rate`` name the flight's pitch states (None: no
    pitch, one unknown zeta_b).

    Parameters
    ----------
    mid_stance : callable
        ``mid_stance(p, E, zeta_b, thetadot_b)``: the mid-stance state, or None.
    stance, flight : str, optional
        The names of the stance and flight modes.
    liftoff, touchdown : str, optional
        The names of the events that leave stance and flight.
    height, vertical_speed : str, optional
        The flight states of height and vertical speed.
    pitch, pitch_rate : str, optional
        The flight's pitch states (None: no pitch).
    stance_params : tuple of str, optional
        The parameters the stance phase reads.
    """

    mid_stance: Callable
    stance: str = "stance"
    flight: str = "flight"
    liftoff: str = "liftoff"
    touchdown: str = "touchdown"
    height: str = "z"
    vertical_speed: str = "zdot"
    pitch: str | None = None
    pitch_rate: str | None = None
    stance_params: tuple[str, ...] = ()   # the parameters the stance phase reads

    @property
    def has_pitch(self) -> bool:
        return self.pitch is not None


@dataclass(frozen=True)
class Model:
    """A hybrid model: parameters, modes and sections.

    ``initial_mode`` and ``x0`` (a mapping of state names to values) are the
    defaults used by :func:`locomotor.simulate` and the CLI.  ``presets`` map
    a preset name to parameter overrides; ``initial_conditions`` map a name
    (a paper's table, say) to a start ``(mode, {state: value})``.  ``helpers`` are plain functions the
    model's functions call; ``constants`` are module-level float constants of
    the generated module.  ``no_gait_reason`` (one line) says why the defaults
    have no periodic gait to find or run on (``None``: ``x0`` lies on one, or
    its reduction is a good guess for the first section's fixed point).
    ``symmetric_orbit`` declares what the symmetric-orbit shooting
    (:mod:`locomotor.analysis.symmetric_orbits`) needs; None: not available.
    ``drawing(mode, x, p) -> list of shapes`` (:mod:`locomotor.drawing`)
    is how the model looks in a state: a plain Python function (never
    compiled) reading states by name (``x.y``) and parameters by name
    (``p.k``); it is all :mod:`locomotor.viz` needs to animate the model.

    Model functions read parameters by name, ``p.k``: the generator turns
    ``p.k`` into ``p[i]``, i the entry of ``k`` in the parameter vector, so
    it costs nothing at run time (``p[i]``, in declaration order, still
    works).  ``derived`` parameters (name -> function of the parameters by
    name, e.g. the sine of a touchdown angle) are computed once per
    parameter set and read the same way (``p.sin_alpha``); they follow the
    declared parameters in ``p``.

    States are read and written by name the same way: ``x.z``, ``dx.z =
    ...``, ``x_new.theta = ...`` compile as ``x[i]``, i the state's place in
    the layout of the mode that argument belongs to, and a family of
    indexed states (:class:`StateLayout`) as ``x.fx[i]`` -> ``x[19 + 2 *
    i]``.  Which layout an argument has follows from its place in the
    function's role (not its name): the mode's own for ``x``, ``x_entry``
    and ``dx`` of flows, thresholds, conditions and closed forms; the
    *target* mode's for a transition map's ``x_new`` (its ``x`` is the
    source mode's); the section's start mode (:meth:`section_start_mode`)
    for the state of a lift or reduce.  A helper that reads states by name
    declares, per argument, the mode whose layout it has:
    ``helpers=(Helper(leg_force, x="stance"), plain_helper)``.  A state the
    mode does not have is a :class:`ModelError` naming the function, the
    state and the mode's states.  Positional subscripts (``x[2]``) still
    compile unchanged.

    Parameters
    ----------
    name : str
        The model's name.
    params : tuple of Param
        The parameters, in the order of the parameter vector.
    modes : tuple of Mode
        The modes.
    sections : tuple of Section, optional
        The Poincare sections (the first is the default one).
    initial_mode : str, optional
        The mode a run starts in by default.
    x0 : mapping of str to float, optional
        The default start state by name.
    presets : mapping of str to mapping, optional
        Preset name -> parameter overrides.
    initial_conditions : mapping, optional
        Name -> ``(mode, {state: value})``.
    helpers : tuple of callable or Helper, optional
        Functions the model's functions call.
    constants : mapping of str to float, optional
        Module-level constants of the generated module.
    derived : mapping of str to callable, optional
        Derived parameter name -> its function of the parameters.
    doc : str, optional
        The model's description (its page's text).
    no_gait_reason : str, optional
        Why the defaults have no gait (None: they have one).
    symmetric_orbit : SymmetricOrbitSpec, optional
        What the symmetric-orbit shooting needs.
    drawing : callable, optional
        ``drawing(mode, x, p)``: the shapes of the model in a state.

    Raises
    ------
    ModelError
        The declaration is inconsistent (the message names what and where).

    Examples
    --------
    >>> import locomotor as lm
    >>> model = lm.get_model("slip")
    >>> [m.name for m in model.modes], model.sections[0].name
    (['flight', 'stance'], 'apex')
    """

    name: str
    params: tuple[Param, ...]
    modes: tuple[Mode, ...]
    sections: tuple[Section, ...] = ()
    initial_mode: str | None = None
    x0: Mapping[str, float] = field(default_factory=dict)
    presets: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    initial_conditions: Mapping[str, tuple[str, Mapping[str, float]]] = field(default_factory=dict)
    helpers: tuple[Callable | Helper, ...] = ()
    constants: Mapping[str, float] = field(default_factory=dict)
    derived: Mapping[str, Callable[[Mapping[str, float]], float]] = field(default_factory=dict)
    doc: str = ""
    no_gait_reason: str | None = None
    symmetric_orbit: SymmetricOrbitSpec | None = None
    drawing: Callable | None = None

    def __post_init__(self):
        if not self.modes:
            raise ModelError(f"model {self.name!r} has no modes; a model needs at least one Mode")
        for mode in self.modes:
            if not mode.states:
                raise ModelError(f"mode {mode.name!r} of model {self.name!r} has no states; "
                                 "a mode needs at least one state name")
        names = [m.name for m in self.modes]
        if len(set(names)) != len(names):
            raise ModelError(f"model {self.name!r}: duplicate mode names in {names}")
        pnames = [p.name for p in self.params] + list(self.derived)
        if len(set(pnames)) != len(pnames):
            raise ModelError(f"model {self.name!r}: duplicate parameter names in {pnames}")
        for mode in self.modes:
            enames = [e.name for e in mode.events]
            if len(set(enames)) != len(enames):
                raise ModelError(f"mode {mode.name!r}: duplicate event names {enames}")
            for ev in mode.events:
                if ev.direction not in (-1, 0, 1):
                    raise ModelError(f"event {ev.name!r}: direction must be -1, 0 or +1")
                if ev.target is not None:
                    if ev.target not in names:
                        raise ModelError(
                            f"event {ev.name!r} of mode {mode.name!r} targets unknown mode "
                            f"{ev.target!r}; modes: {', '.join(names)}"
                        )
                    tgt = self.mode(ev.target)
                    if ev.reset is None and tgt.dim != mode.dim:
                        raise ModelError(
                            f"event {ev.name!r} changes dimension {mode.dim} -> {tgt.dim} "
                            "and needs a transition map (reset)"
                        )
                if ev.target is not None and ev.terminal is not None:
                    raise ModelError(f"event {ev.name!r}: give target or terminal, not both")
            if (mode.closed_form is None) != (mode.closed_form_step is None):
                raise ModelError(f"mode {mode.name!r}: closed_form needs closed_form_step")
            if mode.symmetry is not None and len(mode.symmetry) != mode.dim:
                raise ModelError(f"mode {mode.name!r}: symmetry needs {mode.dim} signs")
        for mode in self.modes:
            _ = mode.layout  # a bad family declaration fails here, not at compile time
        for h in self.helpers:
            if isinstance(h, Helper):
                for arg, mode_name in h.states.items():
                    if mode_name not in names:
                        raise ModelError(f"helper {h.__name__!r}: argument {arg!r} has the states of mode "
                                         f"{mode_name!r}, not a mode; modes: {', '.join(names)}")
        for sec in self.sections:
            m = self.mode(sec.mode)
            if sec.event not in [e.name for e in m.events]:
                raise ModelError(f"section {sec.name!r}: mode {sec.mode!r} has no event {sec.event!r}")
            if next(e for e in m.events if e.name == sec.event).kind == "terminal":
                raise ModelError(f"section {sec.name!r}: event {sec.event!r} is terminal")
            check_integer(f"section {sec.name!r}: warm_up", sec.warm_up, 0, 10_000)
        if self.initial_mode is not None and self.initial_mode not in names:
            raise ModelError(f"initial_mode {self.initial_mode!r} is not a mode")
        for key, (mode, values) in self.initial_conditions.items():
            self.state_vector(mode, values)
        if self.no_gait_reason is not None and (not self.no_gait_reason.strip() or "\n" in self.no_gait_reason):
            raise ModelError(f"model {self.name!r}: no_gait_reason must be one non-empty line")

    # attributes a process keeps on a model object for itself: the engine's
    # structure token numbers this process's models (another process's token
    # 0 is a different model: carried in a pickle to a sweep worker, it made a
    # metric's own model there run the hexapod's compiled code)
    _PROCESS_LOCAL = ("_structure_key",)

    def __getstate__(self):
        return {k: v for k, v in self.__dict__.items() if k not in self._PROCESS_LOCAL}

    def initial_condition(self, name: str) -> tuple[str, np.ndarray]:
        """(mode, state) of a named initial condition."""
        if name not in self.initial_conditions:
            raise ModelError(
                f"model {self.name!r} has no initial condition {name!r}; available: "
                f"{', '.join(self.initial_conditions) or '(none)'}{did_you_mean(name, self.initial_conditions)}"
            )
        mode, values = self.initial_conditions[name]
        return mode, self.state_vector(mode, values)

    # -- look-ups -------------------------------------------------------
    def mode(self, name: str) -> Mode:
        for m in self.modes:
            if m.name == name:
                return m
        raise ModelError(
            f"model {self.name!r} has no mode {name!r}; modes: {', '.join(m.name for m in self.modes)}"
            + did_you_mean(name, [m.name for m in self.modes])
        )

    def mode_index(self, name: str) -> int:
        return [m.name for m in self.modes].index(self.mode(name).name)

    def section_start_mode(self, section: Section) -> Mode:
        """The mode that points of ``section`` live in (see :class:`Section`)."""
        ev = next(e for e in self.mode(section.mode).events if e.name == section.event)
        return self.mode(ev.target) if ev.target is not None else self.mode(section.mode)

    def section(self, name: str | None = None) -> Section:
        if not self.sections:
            raise ModelError(f"model {self.name!r} declares no Poincare section")
        if name is None:
            return self.sections[0]
        for s in self.sections:
            if s.name == name:
                return s
        raise ModelError(
            f"model {self.name!r} has no section {name!r}; sections: "
            f"{', '.join(s.name for s in self.sections)}{did_you_mean(name, [s.name for s in self.sections])}"
        )

    @functools.cached_property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    @property
    def max_dim(self) -> int:
        return max(m.dim for m in self.modes)

    @property
    def max_events(self) -> int:
        """Events per mode in the engine's tables (at least 1); an event id
        there is mode_index * max_events + event_index."""
        return max(1, max(len(m.events) for m in self.modes))

    # -- validation at the boundary ---------------------------------------
    def param_vector(self, values: Mapping[str, float] | None = None, preset: str | None = None) -> np.ndarray:
        """Defaults, then the preset, then ``values`` (a mapping by name, or
        a sequence of every parameter in declaration order); every value checked."""
        if values is not None and type(values) is not dict and not isinstance(values, Mapping):
            if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
                raise ModelError(f"params = {values!r} must be a mapping of parameter names to values "
                                 f"or a sequence of {len(self.params)} values")
            seq = list(np.asarray(values, dtype=object).ravel())
            if len(seq) != len(self.params):
                raise ModelError(
                    f"params: model {self.name!r} has {len(self.params)} parameters "
                    f"({', '.join(self.param_names) or 'none'}), got {len(seq)} values"
                )
            values = dict(zip(self.param_names, seq))
        if preset is None:
            merged = values or {}  # only read
        else:
            merged = {}
            if preset not in self.presets:
                raise ModelError(
                    f"model {self.name!r} has no preset {preset!r}; presets: "
                    f"{', '.join(self.presets) or '(none)'}{did_you_mean(preset, self.presets)}"
                )
            merged.update(self.presets[preset])
            merged.update(values or {})
        names = self._param_name_set
        unknown = [k for k in merged if k not in names] if merged else ()
        if unknown:
            raise ModelError(
                f"unknown parameter {unknown[0]!r} for model {self.name!r}; "
                f"valid: {', '.join(self.param_names)}{did_you_mean(unknown[0], self.param_names)}"
            )
        get = merged.get
        return self._append_derived([p.check(get(p.name, p.default)) for p in self.params])

    @functools.cached_property
    def _param_name_set(self) -> frozenset[str]:
        return frozenset(self.param_names)

    @functools.cached_property
    def bound_names(self) -> tuple[str, ...]:
        """The names model functions may read from ``p``, in their order there."""
        return self.param_names + tuple(self.derived)

    def as_param_vector(self, p) -> "ParamVector":
        """``p`` (a parameter vector as the compiled code takes it, derived
        entries included) with its entries readable by name, for calling the
        model's functions from Python."""
        if isinstance(p, ParamVector) and p._names == self.bound_names:
            return p
        arr = np.asarray(p, dtype=np.float64)
        if arr.shape != (len(self.bound_names),):
            if arr.shape == (len(self.params),):
                return self.with_derived(arr)
            raise ModelError(f"params has shape {arr.shape}; allowed: ({len(self.params)},), one value "
                             f"per parameter ({', '.join(self.param_names)})")
        return ParamVector(arr, self.bound_names)

    def with_derived(self, values: Sequence[float]) -> np.ndarray:
        """The parameter vector of the compiled code: the declared values,
        then the derived ones."""
        return self._append_derived([float(v) for v in values])

    def _append_derived(self, base: list[float]) -> np.ndarray:
        if not self.derived:
            return ParamVector(base, self.bound_names)
        named = dict(zip(self.param_names, base))
        extra = []
        for name, fn in self.derived.items():
            v = float(fn(named))
            if not math.isfinite(v):
                raise ModelError(f"derived parameter {name!r} = {v!r} is not finite at {named}")
            extra.append(v)
        return ParamVector(base + extra, self.bound_names)

    def params_dict(self, p: np.ndarray) -> dict[str, float]:
        """The declared parameters of vector ``p`` by name (derived entries left out)."""
        return dict(zip(self.param_names, np.asarray(p, dtype=np.float64).tolist()))

    def state_vector(self, mode: str, values: Mapping[str, float] | Sequence[float]) -> np.ndarray:
        """A state of ``mode`` from a mapping by name or a sequence; checked."""
        m = self.mode(mode)
        if isinstance(values, Mapping):
            unknown = [k for k in values if k not in m.states]
            if unknown:
                raise ModelError(
                    f"unknown state {unknown[0]!r} for mode {m.name!r}; states: {', '.join(m.states)}"
                    + did_you_mean(unknown[0], m.states)
                )
            missing = [s for s in m.states if s not in values]
            if missing:
                raise ModelError(f"mode {m.name!r} needs a value for state {missing[0]!r}")
            x = np.array([check_number(f"state {s!r}", values[s]) for s in m.states])
        else:
            if isinstance(values, (str, bytes)):
                raise ModelError(f"state of mode {m.name!r} = {values!r} must be {m.dim} numbers "
                                 f"({', '.join(m.states)})")
            try:
                x = np.asarray(values, dtype=np.float64).ravel()
            except (TypeError, ValueError):
                items = list(values) if isinstance(values, Sequence) else [values]
                for name, v in zip(m.states, items):
                    check_number(f"state {name!r}", v)
                raise ModelError(f"state of mode {m.name!r} = {values!r} must be {m.dim} numbers "
                                 f"({', '.join(m.states)})") from None
            if x.size != m.dim:
                raise ModelError(
                    f"mode {m.name!r} has {m.dim} states ({', '.join(m.states)}), got {x.size} values"
                )
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise ModelError(f"state {m.states[bad[0]]!r} must be finite, got {x[bad[0]]}")
        return x

    def fixed_vector(self, section: Section, values: Mapping[str, float] | None = None) -> np.ndarray:
        if not values:
            return np.array([q.check(q.default, "section constant") for q in section.fixed], dtype=np.float64)
        values = dict(values)
        names = [q.name for q in section.fixed]
        unknown = [k for k in values if k not in names]
        if unknown:
            raise ModelError(
                f"unknown section constant {unknown[0]!r} for section {section.name!r}; "
                f"valid: {', '.join(names) or '(none)'}{did_you_mean(unknown[0], names)}"
            )
        return np.array([q.check(values.get(q.name, q.default), "section constant") for q in section.fixed])
