"""locomotor: hybrid dynamics of legged locomotion.

Layers, from the bottom: model definitions (:mod:`locomotor.model`,
:mod:`locomotor.models`), the compiled integrators and event machinery and the
hybrid executor (:mod:`locomotor.engine`, :func:`simulate`), return-map
analysis (:mod:`locomotor.analysis`), and the interfaces (:mod:`locomotor.cli`,
:mod:`locomotor.plots`).
"""
from . import viz as viz  # drawings, frames, the HTML player, notebook views; matplotlib only when drawing
from ._version import __version__ as __version__
from .analysis import (
    BifurcationCurve, Branch, ContinuationResult, FixedPointResult, IteratedMap, Iterates, MapResult,
    ReturnMap, ReturnMapError, SpecialPoint, Stability, continuation, continue_bifurcation,
    continue_fixed_points, find_fixed_point, iterated_map, jacobian_fd, jacobian_variational,
    locate_crossing, stability, switch_at_period_doubling,
)
from .analysis.robustness import (
    eigenvalue_gradients, gait_sensitivity, gait_sensitivity_norm, optimise_eigenvalues,
)
from .engine import CallbackError, Interrupted, SolverOptions
from .engine.cache import CacheError, CacheWarning
from .model import Event, LocomotorRuntimeError, Mode, Model, ModelError, Param, Section
from .models import get_model, model_names
from .plots import plot_sweep
from .simulate import EventRecord, Outcome, Trajectory, simulate
from .sweep import SweepInterrupted, SweepWarning, open_sweep, sweep
from .sweep import messages as sweep_messages
# the basin and the viability kernel of the analysis layer, which can also be
# stored, resumed and spread over processes on the sweep machinery
from .sweep.robustness import basin, viability


__all__ = [
    "Param", "Event", "Mode", "Section", "Model", "ModelError", "get_model", "model_names",
    "LocomotorRuntimeError", "CacheError", "CacheWarning",
    "simulate", "Trajectory", "EventRecord", "Outcome", "SolverOptions", "Interrupted", "CallbackError",
    "ReturnMap", "ReturnMapError", "MapResult", "Iterates", "find_fixed_point", "FixedPointResult",
    "jacobian_fd", "jacobian_variational", "stability", "Stability",
    "continue_fixed_points", "locate_crossing", "Branch",
    "continuation", "ContinuationResult", "SpecialPoint", "switch_at_period_doubling",
    "continue_bifurcation", "BifurcationCurve", "iterated_map", "IteratedMap",
    "basin", "viability", "gait_sensitivity", "gait_sensitivity_norm", "eigenvalue_gradients",
    "optimise_eigenvalues",
    "sweep", "open_sweep", "plot_sweep", "sweep_messages", "SweepInterrupted", "SweepWarning",
]
