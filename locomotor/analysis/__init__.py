"""Return-map analysis: maps, fixed points, Jacobians, stability, continuation, identification."""
from .continuation import (
    SPECIAL_KINDS, BifurcationCurve, Branch, ContinuationPoint, ContinuationResult, SpecialPoint,
    continuation, continue_bifurcation, continue_fixed_points, locate_crossing, switch_at_period_doubling,
)
from .descent import DescentResult, DescentTrial, eigenvalue_descent
from .identify import GaitPoint, Identification, ParameterFit, Target, TargetFit, evaluate_targets, identify
from .iterated import IteratedMap, iterated_map
from .returnmap import Iterates, MapResult, ReturnMap, ReturnMapError
from .robustness import (
    BasinResult, EigenvalueGradients, EigenvalueOptimum, GaitSensitivity, ViabilityResult, basin,
    eigenvalue_gradients, gait_sensitivity, gait_sensitivity_norm, optimise_eigenvalues, viability,
)
from .stability import (
    FixedPointResult, Stability, find_fixed_point, jacobian_fd, jacobian_variational, stability,
)

__all__ = [
    "ReturnMap", "ReturnMapError", "MapResult", "Iterates", "FixedPointResult", "Stability",
    "find_fixed_point", "jacobian_fd", "jacobian_variational", "stability",
    "Branch", "continue_fixed_points", "locate_crossing",
    "continuation", "ContinuationResult", "ContinuationPoint", "SpecialPoint", "SPECIAL_KINDS",
    "switch_at_period_doubling", "continue_bifurcation", "BifurcationCurve", "IteratedMap", "iterated_map",
    "eigenvalue_descent", "DescentResult", "DescentTrial",
    "basin", "BasinResult", "viability", "ViabilityResult", "gait_sensitivity", "gait_sensitivity_norm",
    "GaitSensitivity", "eigenvalue_gradients", "EigenvalueGradients", "optimise_eigenvalues", "EigenvalueOptimum",
    "identify", "Identification", "Target", "TargetFit", "ParameterFit", "GaitPoint", "evaluate_targets",
]
