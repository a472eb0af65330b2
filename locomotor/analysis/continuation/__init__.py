"""Pseudo-arclength continuation of fixed points of return maps, with
detection and location of their bifurcations, branch switching and
two-parameter continuation.

The branch is the solution curve of F(z, mu) = R(z; mu) - z in (z, mu).
From a point on it the predictor steps along the tangent (the null vector of
[DzF, DmuF]); the corrector is Newton on F = 0 bordered by the arclength
condition, so it passes folds, where natural-parameter stepping in mu loses
the branch.  Derivatives are central differences of the map.

One module per room, each importing only those above it:

=================  ==========================================================
``results``        what comes back: points, special points, the branch, the
                   two-parameter curve; ``SPECIAL_KINDS``
``corrector``      the map at other parameters, the bordered Newton
                   corrector and the adaptive predictor-corrector march
``special``        test functions of the special points, their location,
                   and the assembly of a branch with them
``one_parameter``  :func:`continuation`, the public entry
``switching``      :func:`switch_at_period_doubling`, onto the period-2
                   branch
``two_parameter``  :func:`continue_bifurcation`, a fold or period doubling
                   in two parameters
``natural``        the kept natural-parameter API: :class:`Branch`,
                   :func:`continue_fixed_points`, :func:`locate_crossing`
=================  ==========================================================
"""
from .natural import Branch, continue_fixed_points, locate_crossing
from .one_parameter import continuation
from .results import (
    SPECIAL_KINDS, BifurcationCurve, BifurcationCurvePoint, ContinuationPoint, ContinuationResult, SpecialPoint,
)
from .switching import switch_at_period_doubling
from .two_parameter import continue_bifurcation

__all__ = [
    "continuation", "ContinuationResult", "ContinuationPoint", "SpecialPoint",
    "switch_at_period_doubling", "continue_bifurcation", "BifurcationCurve", "BifurcationCurvePoint",
    "SPECIAL_KINDS", "Branch", "continue_fixed_points", "locate_crossing",
]
