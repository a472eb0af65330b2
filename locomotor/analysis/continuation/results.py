"""What a continuation returns: the points of a branch, its special points,
the branch itself (:class:`ContinuationResult`), and the curve of a fold or
period doubling in two parameters (:class:`BifurcationCurve`), each with
``as_dict`` for JSON.  ``SPECIAL_KINDS`` names the special points."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ...model import ModelError
from ..iterated import IteratedMap
from ..stability import verdict_of

# kind -> short label used in figures and the CLI
SPECIAL_KINDS = {
    "fold": "LP",
    "branch-point": "BP",
    "period-doubling": "PD",
    "neimark-sacker": "NS",
    "complex-real": "CR",
}


# ---------------------------------------------------------------- results
@dataclass(frozen=True)
class ContinuationPoint:
    """One point of a branch: ``param`` value, fixed point ``z``, the
    eigenvalues of DR there, max |lambda|, verdict and residual |R(z) - z|.

    Attributes
    ----------
    param : float
        The parameter's value.
    z : numpy.ndarray
        The fixed point.
    eigenvalues : numpy.ndarray
        The eigenvalues of DR(z) (complex).
    residual : float
        max |R(z) - z| where the corrector (for the first point, Newton)
        stopped.
    iterations : int
        The corrector's (Newton's) iterations.
    tangent : numpy.ndarray
        The branch's unit tangent in the scaled unknowns (z, param / range),
        oriented along the order of the points.
    test_values : dict of str to float
        The test function of each special kind at the point
        (Neimark-Sacker and complex-real only for two or more coordinates).
    verdict_tol : float
        The band around |lambda| = 1 that ``verdict`` calls neutral.
    max_modulus : float
        max |lambda|.
    verdict : {"stable", "unstable", "neutral"}
        From the eigenvalues and ``verdict_tol``.
    stable : bool
        Whether ``verdict`` is stable.
    """

    param: float
    z: np.ndarray
    eigenvalues: np.ndarray
    residual: float
    iterations: int
    tangent: np.ndarray = field(repr=False)
    test_values: dict = field(repr=False, default_factory=dict)
    verdict_tol: float = 1e-6

    @property
    def max_modulus(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))

    @property
    def verdict(self) -> str:
        return verdict_of(self.eigenvalues, self.verdict_tol)

    @property
    def stable(self) -> bool:
        return self.verdict == "stable"

    def __repr__(self) -> str:
        z = ", ".join(f"{v:.8g}" for v in self.z)
        return (f"<ContinuationPoint at {self.param:.10g}: z = ({z}), max |lambda| = {self.max_modulus:.6g}, "
                f"{self.verdict}>")

    def as_dict(self, coords: Sequence[str]) -> dict:
        """The point as plain JSON-safe values.

        Parameters
        ----------
        coords : sequence of str
            The coordinate names, keys of ``fixed_point``.

        Returns
        -------
        dict
            ``param``, ``fixed_point``, ``eigenvalues`` as [real, imag]
            pairs, ``max_modulus``, ``verdict``, ``residual`` (None when not
            finite), ``corrector_iterations``.
        """
        return {
            "param": float(self.param),
            "fixed_point": dict(zip(coords, map(float, self.z))),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "max_modulus": self.max_modulus,
            "verdict": self.verdict,
            "residual": _finite(self.residual),
            "corrector_iterations": int(self.iterations),
        }


@dataclass(frozen=True)
class SpecialPoint:
    """A located bifurcation between points ``index`` and ``index + 1``.

    ``located`` is False (with ``message`` saying why) when the accurate
    location failed; ``param`` and ``z`` are then interpolated.
    ``eigenvector``: for a period doubling, the eigenvector of the -1
    eigenvalue; for a fold, of the +1 eigenvalue (real, unit length).

    Attributes
    ----------
    kind : str
        One of SPECIAL_KINDS.
    index : int
        The index of the branch's point before it.
    param : float
        The parameter's value at the special point (located, or bracketed).
    z : numpy.ndarray
        The fixed point there.
    eigenvalues : numpy.ndarray
        The eigenvalues of DR(z) (complex).
    test_value : float
        The test function of ``kind`` there (near 0 when located).
    located : bool
        Whether the accurate location succeeded.
    message : str
        "located", or why the location failed.
    eigenvector : numpy.ndarray or None
        The critical eigenvector of a period doubling or a fold; None for
        the other kinds.
    label : str
        The short label of ``kind`` (LP, BP, PD, NS, CR).
    """

    kind: str
    index: int
    param: float
    z: np.ndarray
    eigenvalues: np.ndarray
    test_value: float
    located: bool
    message: str
    eigenvector: np.ndarray | None = None

    @property
    def label(self) -> str:
        return SPECIAL_KINDS[self.kind]

    def __repr__(self) -> str:
        ev = ", ".join(_complex_text(e) for e in self.eigenvalues)
        return (f"<SpecialPoint {self.label} ({self.kind}) at {self.param:.10g}"
                + ("" if self.located else f", not located: {self.message}") + f"; eigenvalues {ev}>")

    def as_dict(self, coords: Sequence[str]) -> dict:
        """The special point as plain JSON-safe values.

        Parameters
        ----------
        coords : sequence of str
            As for :meth:`ContinuationPoint.as_dict`.

        Returns
        -------
        dict
            ``kind``, ``label``, ``index``, ``param``, ``fixed_point``,
            ``eigenvalues`` as [real, imag] pairs, ``test_value`` (None when
            not finite), ``located``, ``message``; for a Neimark-Sacker point
            also ``angle``, |arg| of its complex pair.
        """
        out = {
            "kind": self.kind, "label": self.label, "index": int(self.index), "param": float(self.param),
            "fixed_point": dict(zip(coords, map(float, self.z))),
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "test_value": _finite(self.test_value), "located": bool(self.located), "message": self.message,
        }
        if self.kind == "neimark-sacker":
            pair = self.eigenvalues[np.argmax(np.abs(self.eigenvalues.imag))]
            out["angle"] = float(abs(np.angle(pair)))
        return out


@dataclass
class ContinuationResult:
    """A branch of fixed points: ``points`` in order along the branch (for
    ``directions="both"`` the backward half reversed, then the forward
    half), the ``special_points`` found between them, and per direction the
    reason it stopped (``messages``); ``failures`` lists the directions that
    ended on a failure rather than at a range end.

    Attributes
    ----------
    rmap : ReturnMap or IteratedMap
        The map followed.
    param : str
        The parameter.
    start, stop : float
        The parameter's range.
    points : list of ContinuationPoint
        The points in order along the branch.
    special_points : list of SpecialPoint
        The special points found, in order along the branch.
    messages : dict of str to str
        Why each direction stopped, by direction (``"start"`` when there was
        no first point).
    failures : dict of str to str
        The same, for the directions that ended on a failure only.
    origin : SpecialPoint or None
        The period doubling a switched branch was born at
        (:func:`switch_at_period_doubling`).
    coords : tuple of str
        The map's coordinate names.
    params : numpy.ndarray
        The parameter value of each point.
    fixed_points : numpy.ndarray
        The fixed points, one row each.
    max_modulus : numpy.ndarray
        max |lambda| of each point.
    stable : numpy.ndarray
        Whether each point is stable (bool).
    period : int
        How many returns of the underlying map one point of this branch is.
    """

    rmap: object
    param: str
    start: float
    stop: float
    points: list[ContinuationPoint]
    special_points: list[SpecialPoint]
    messages: dict[str, str]
    failures: dict[str, str]
    origin: SpecialPoint | None = None   # the period doubling a switched branch was born at

    @property
    def coords(self) -> tuple[str, ...]:
        return self.rmap.coords

    @property
    def params(self) -> np.ndarray:
        return np.array([p.param for p in self.points])

    @property
    def fixed_points(self) -> np.ndarray:
        return np.array([p.z for p in self.points]).reshape(len(self.points), self.rmap.dim)

    @property
    def max_modulus(self) -> np.ndarray:
        return np.array([p.max_modulus for p in self.points])

    @property
    def stable(self) -> np.ndarray:
        return np.array([p.stable for p in self.points], dtype=bool)

    @property
    def period(self) -> int:
        """How many returns of the underlying map one point of this branch is."""
        return self.rmap.n if isinstance(self.rmap, IteratedMap) else 1

    def special(self, kind: str) -> list[SpecialPoint]:
        """The special points of one kind.

        Parameters
        ----------
        kind : str
            One of SPECIAL_KINDS.

        Returns
        -------
        list of SpecialPoint
            In order along the branch.

        Raises
        ------
        ModelError
            ``kind`` not one of SPECIAL_KINDS.
        """
        if kind not in SPECIAL_KINDS:
            raise ModelError(f"kind = {kind!r}; allowed: {', '.join(SPECIAL_KINDS)}")
        return [s for s in self.special_points if s.kind == kind]

    def as_dict(self) -> dict:
        """Everything as plain JSON-safe values (NaN and inf become None).

        Returns
        -------
        dict
            The model, section, parameter, range, period, the map's
            parameters and section constants, the coordinates, the points
            and special points (their own ``as_dict``), ``messages``,
            ``failures`` and ``born_at`` (``origin``, or None).
        """
        return {
            "model": self.rmap.model.name, "section": self.rmap.section.name, "param": self.param,
            "start": float(self.start), "stop": float(self.stop), "period": self.period,
            "params": {k: _finite(v) for k, v in self.rmap.params.items()},
            "fixed": {k: _finite(v) for k, v in self.rmap.fixed.items()},
            "coords": list(self.coords),
            "points": [p.as_dict(self.coords) for p in self.points],
            "special_points": [s.as_dict(self.coords) for s in self.special_points],
            "messages": dict(self.messages), "failures": dict(self.failures),
            "born_at": None if self.origin is None else self.origin.as_dict(self.coords),
        }

    def __repr__(self) -> str:
        head = (f"<ContinuationResult {self.rmap.model.name}, section {self.rmap.section.name}: period-{self.period} "
                f"branch in {self.param}, {len(self.points)} points")
        if self.points:
            head += (f" from {float(np.min(self.params)):.8g} to {float(np.max(self.params)):.8g} "
                     f"({int(np.sum(self.stable))} stable)")
        lines = [head + ">"]
        if self.special_points:
            lines.append("  special points: " + ", ".join(f"{s.label} at {self.param} = {s.param:.8g}"
                                                          for s in self.special_points))
        if self.origin is not None:
            lines.append(f"  born at the {self.origin.kind} at {self.param} = {self.origin.param:.8g}")
        lines += [f"  {direction}: {msg}" for direction, msg in self.messages.items()]
        return "\n".join(lines)

    def to_dataframe(self):
        """One row per point (needs pandas).

        Returns
        -------
        pandas.DataFrame
            Columns ``param``'s name, the coordinates, ``max_modulus``,
            ``verdict``, ``residual`` and ``lambda0``, ``lambda1``...
            (complex).

        Raises
        ------
        ModelError
            pandas is not installed.
        """
        try:
            import pandas as pd  # pandas: the optional 'data' extra
        except ImportError:  # pragma: no cover - depends on the environment
            raise ModelError("to_dataframe needs pandas (pip install pandas)") from None
        rows = []
        for p in self.points:
            row = {self.param: p.param, **dict(zip(self.coords, p.z)), "max_modulus": p.max_modulus,
                   "verdict": p.verdict, "residual": p.residual}
            for i, e in enumerate(p.eigenvalues):
                row[f"lambda{i}"] = complex(e)
            rows.append(row)
        return pd.DataFrame(rows)


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _complex_text(e) -> str:
    e = complex(e)
    return f"{e.real:.6g}" if e.imag == 0 else f"{e.real:.6g}{e.imag:+.6g}j"


@dataclass(frozen=True)
class BifurcationCurvePoint:
    """One point of a :class:`BifurcationCurve`.

    Attributes
    ----------
    params : tuple of float
        The values of the two parameters.
    z : numpy.ndarray
        The fixed point.
    eigenvalues : numpy.ndarray
        The eigenvalues of DR(z) (complex).
    residual : float
        max |R(z) - z| at the point.
    """

    params: tuple[float, float]
    z: np.ndarray
    eigenvalues: np.ndarray
    residual: float

    def as_dict(self, names, coords) -> dict:
        """The point as plain JSON-safe values.

        Parameters
        ----------
        names : sequence of str
            The two parameters' names, keys of their values.
        coords : sequence of str
            As for :meth:`ContinuationPoint.as_dict`.

        Returns
        -------
        dict
            The two parameters by name, ``fixed_point``, ``eigenvalues`` as
            [real, imag] pairs and ``residual`` (None when not finite).
        """
        return {**{n: float(v) for n, v in zip(names, self.params)},
                "fixed_point": dict(zip(coords, map(float, self.z))),
                "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "residual": _finite(self.residual)}


@dataclass
class BifurcationCurve:
    """The curve of a fold or period doubling in the plane of two parameters.

    Attributes
    ----------
    rmap : ReturnMap or IteratedMap
        The map.
    kind : {"fold", "period-doubling"}
        The bifurcation followed.
    names : tuple of str
        The two parameters: the branch's, then the second.
    points : list of BifurcationCurvePoint
        The points in order along the curve.
    messages : dict of str to str
        Why each direction stopped, by direction (``"start"`` when the
        bifurcation could not be refined).
    failures : dict of str to str
        The same, for the directions that ended on a failure only.
    params : numpy.ndarray
        The two parameters' values, one row per point.
    """

    rmap: object
    kind: str
    names: tuple[str, str]
    points: list[BifurcationCurvePoint]
    messages: dict[str, str]
    failures: dict[str, str]

    @property
    def params(self) -> np.ndarray:
        return np.array([p.params for p in self.points]).reshape(len(self.points), 2)

    def __repr__(self) -> str:
        out = (f"<BifurcationCurve {SPECIAL_KINDS[self.kind]} ({self.kind}) of {self.rmap.model.name} in "
               f"({self.names[0]}, {self.names[1]}): {len(self.points)} points")
        if self.points:
            P = self.params
            out += "; " + ", ".join(f"{n} {P[:, k].min():.8g} to {P[:, k].max():.8g}" for k, n in enumerate(self.names))
        return out + ">" + "".join(f"\n  {d}: {m}" for d, m in self.messages.items())

    def as_dict(self) -> dict:
        """Everything as plain JSON-safe values.

        Returns
        -------
        dict
            The model, section, ``kind``, its ``label``, ``names``, the
            points (their own ``as_dict``), ``messages`` and ``failures``.
        """
        return {"model": self.rmap.model.name, "section": self.rmap.section.name, "kind": self.kind,
                "label": SPECIAL_KINDS[self.kind], "names": list(self.names),
                "points": [p.as_dict(self.names, self.rmap.coords) for p in self.points],
                "messages": dict(self.messages), "failures": dict(self.failures)}
