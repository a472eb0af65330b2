"""The named data that crosses the compiled boundary.

Everything the Python layer hands the compiled engine, and everything the
engine hands back, is named here once, and both sides import these names
(diffrax keeps its loop state as one named record, Drake generates named
parameter accessors; a reader of the kernel should never meet ``T[7]``):

``ModelTables``
    a model's compiled callbacks and mode tables, built by the generated
    module of each model (:mod:`locomotor.engine.codegen`);
``RunResult``
    what one run of the executor returns;
``Records``
    the growable sample and event buffers of a recorded run;
``Options``
    the solver settings inside compiled code (the Python side passes them as
    two small arrays, ``fopts`` and ``iopts``, whose slots are the ``FOPT_*``
    and ``IOPT_*`` names below, because numba types every argument of every
    call from Python and a tuple of eleven scalars costs more than two arrays);
the rows of the workspace ``W`` (``R_*``) and the slots of the executor's
resumable loop state in its row ``W[R_S]`` (``S_*``).

numba compiles and caches NamedTuples as plain tuples: a field is read at
the cost of an index, with no reference counting.
"""
from typing import NamedTuple

import numpy as np

# ---------------------------------------------------------------- methods
METHOD_DOP853 = 0
METHOD_DOPRI5 = 1
METHOD_RK4 = 2
METHOD_NAMES = ("dop853", "dopri5", "rk4")
# the order q of the error estimate, for the controller's err^(-1/(q+1))
METHOD_ERROR_ORDER = (7, 4, 4)


# ---------------------------------------------------------------- model tables
class ModelTables(NamedTuple):
    callbacks: np.ndarray        # int64[N_CALLBACKS]: addresses of the C callbacks (CB_*)
    mode_dim: np.ndarray         # int64[modes]: states of each mode
    n_events: np.ndarray         # int64[modes]: events of each mode
    ev_direction: np.ndarray     # int64[modes, maxev]: +1, -1 or 0
    ev_target: np.ndarray        # int64[modes, maxev]: target mode, TARGET_OBSERVER or TARGET_TERMINAL
    ev_has_when: np.ndarray      # int64[modes, maxev]: the event has a condition
    has_closed_form: np.ndarray  # int64[modes]
    nmax: int                    # the largest mode dimension
    maxev: int                   # the most events of a mode
    own_code: np.ndarray         # int64[modes]: the mode has its own compiled step and scans


TARGET_OBSERVER = -1
TARGET_TERMINAL = -2

# The callbacks of a model's generated module, in the order of their slots
# in ModelTables.callbacks: the one source of that order.  The CB_* slots,
# callbacks.CALLBACK_SIGNATURES and the generated address list follow it.
CALLBACK_ORDER = (
    "flow", "threshold", "when", "reset", "closed_form", "closed_form_step", "lift", "reduce",
    "step",             # the model's own DOP853 step (specialised.py)
    "scan",             # its threshold samples on the Hermite interpolant
    "cfscan",           # its threshold samples on a closed form
    "dense",            # its DOP853 dense output
    "dense_threshold",  # a threshold on that dense output
    "dense_sample",     # the thresholds at a step's inner samples on it
)
CB_FLOW = CALLBACK_ORDER.index("flow")
CB_THRESHOLD = CALLBACK_ORDER.index("threshold")
CB_WHEN = CALLBACK_ORDER.index("when")
CB_RESET = CALLBACK_ORDER.index("reset")
CB_CLOSED_FORM = CALLBACK_ORDER.index("closed_form")
CB_CLOSED_FORM_STEP = CALLBACK_ORDER.index("closed_form_step")
CB_LIFT = CALLBACK_ORDER.index("lift")
CB_REDUCE = CALLBACK_ORDER.index("reduce")
CB_STEP = CALLBACK_ORDER.index("step")
CB_SCAN = CALLBACK_ORDER.index("scan")
CB_CFSCAN = CALLBACK_ORDER.index("cfscan")
CB_DENSE = CALLBACK_ORDER.index("dense")
CB_DENSE_THRESHOLD = CALLBACK_ORDER.index("dense_threshold")
CB_DENSE_SAMPLE = CALLBACK_ORDER.index("dense_sample")
N_CALLBACKS = len(CALLBACK_ORDER)


# ---------------------------------------------------------------- options
FOPT_RTOL = 0
FOPT_ATOL = 1
FOPT_H = 2             # the fixed step of rk4
FOPT_ZENO_DWELL = 3
FOPT_T_MAX = 4         # the longest return of a return map
N_FOPTS = 5            # then one slot per mode: its largest step (inf: none), Options.max_step

IOPT_METHOD = 0
IOPT_MAX_STEPS = 1
IOPT_MAX_EVENTS = 2
IOPT_EVENT_SAMPLES = 3
IOPT_ZENO_COUNT = 4
IOPT_SPECIALISE = 5
IOPT_STEP_BUDGET = 6   # steps per call before control returns to Python (0: no limit)
IOPT_RECORD_EVERY = 7  # keep every n-th step sample (0: keep events only)
IOPT_EVENT_BUDGET = 8  # events per call before control returns to Python (with the step budget)
IOPT_RECORD_EVENTS = 9  # the most events logged (later ones are counted, not logged)
N_IOPTS = 10

# event_samples is at most this: the sample values of a step live in W rows
MAX_EVENT_SAMPLES = 16


class Options(NamedTuple):
    method: int
    rtol: float
    atol: float
    h_fixed: float
    zeno_dwell: float
    t_max: float
    max_steps: int
    max_events: int
    n_samples: int
    zeno_count: int
    specialise: bool
    step_budget: int
    record_every: int
    event_budget: int
    record_events: int
    max_step: np.ndarray   # float64[modes]: the largest step of each mode (inf: none)


# ---------------------------------------------------------------- results
class Records(NamedTuple):
    """Samples (t, mode, x) and the event log (t, id = mode * maxev + k,
    state before, state after), padded with NaN to the largest dimension."""
    t: np.ndarray
    mode: np.ndarray
    x: np.ndarray
    ev_t: np.ndarray
    ev_id: np.ndarray
    ev_x_before: np.ndarray
    ev_x_after: np.ndarray


class RunResult(NamedTuple):
    status: int          # a status of locomotor.engine.status (0: interrupted by the step budget)
    t: float             # the time reached
    mode: int            # the final mode
    t_entry: float       # when it was entered
    n_steps: int
    n_events: int        # events fired (observers included)
    hits: int            # crossings of the requested section event
    term_event: int      # the terminal event's id (mode * maxev + k), -1 if none
    n_rec: int           # samples kept in records
    n_ev: int            # events logged in records
    records: Records


# ---------------------------------------------------------------- workspace rows
R_Y = 0
R_YNEW = 1
R_F = 2
R_FNEW = 3
R_XS = 4
R_TMP = 5
R_TMP2 = 6
R_XE = 7
R_XOLD = 8
R_AUX = 9
R_AUX2 = 10
R_K = 11          # 16 stage rows
R_D = 27          # 7 dense-output rows
R_CT = 34         # candidate event times
R_CK = 35         # candidate event indices (as floats)
R_E = 36          # sensitivity of the mode-entry time (variational)
R_M = 37          # Phi + f- dt at an event (variational, n x n0)
R_S = 38          # the executor's resumable loop state (S_* slots)
R_XR = 39         # the state a short way after a sample, for the thresholds' rates
R_GS = 40         # thresholds at the samples of a step: MAX_EVENT_SAMPLES + 1 rows
R_DS = R_GS + MAX_EVENT_SAMPLES + 1   # their time derivatives, as many rows
W_ROWS = R_DS + MAX_EVENT_SAMPLES + 1  # then nmax rows of the flow Jacobian and nmax rows of DT

# slots of the loop state W[R_S]
S_T = 0
S_T_ENTRY = 1
S_H = 2               # the next step size |h|
S_MODE = 3
S_N = 4               # states of the mode
S_N_AUG = 5           # ... with the variational matrix
S_N0 = 6              # states of the start mode (columns of Phi)
S_CLOSED_FORM = 7     # the mode runs on its closed form
S_N_EVENTS = 8
S_ENTERED = 9         # the mode was just entered: its first step is still to set up
S_STEPS = 10
S_EVENTS_FIRED = 11
S_HITS = 12
S_ZENO_RUN = 13
S_N_REC = 14
S_N_EV = 15
S_STATUS = 16
S_TERM_EVENT = 17
S_SECTION_STOP = 18
S_SINCE_RECORD = 19   # steps since the last kept sample
S_FIRST_STEP = 20     # no step of the mode accepted yet (the zero-start rule applies)
S_CORE_CODE = 21      # how the loop last returned (CORE_*)
N_SLOTS = 22

# how the executor's loop returned (W[R_S, S_CORE_CODE])
CORE_STOPPED = 0      # the run ended: see its status
CORE_NEED_ROOM = 1    # the record buffers are full: Python grows them and calls again
CORE_BUDGET = 2       # the step or event budget of this call is spent: Python may look at signals
