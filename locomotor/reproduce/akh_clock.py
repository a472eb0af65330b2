"""AKH-clock sec. 3.2 and Appendix A on the hexapod: the stability criteria
A1, the least-squares fit of the clock-driven SLIP template (A2, eq. 15-17),
the fitting errors (A3, eq. 18), and the fitted template's own fixed point
and eigenvalues next to the hexapod's, over the paper's 1815-run grid.

Altendorfer, Koditschek & Holmes, "Stability analysis of a clock-driven
rigid-body SLIP model for RHex", IJRR 23(10-11), 2004 (AKH-clock); the
hexapod is the ``rhex`` model (Saranli, Buehler & Koditschek, IJRR 20(7),
2001: RHex), the template ``rhex-slip``.

The grid (sec. 3.2): t_c in [0.235, 0.245] s, phi_s in [0.84, 1.04] rad,
phi_o in [-0.16, 0.04] rad, duty d_f = (t_c - t_s) / t_c in [0.52, 0.6].
1815 = 3 x 5 x 11 x 11: steps of 0.005 s in t_c and 0.02 in d_f, phi_s and
phi_o (inferred; the paper gives only the count and the ranges).  The
duty is a parameter of the hexapod variant ``rhex-akh-clock`` (t_s derived
from it), so that the sweep runs over the paper's own four parameters.

What the paper leaves open, and what is chosen here (each is reported):

* Criterion A1.2 ("stable over the last 20 strides") has no threshold in
  the paper.  Strides are delimited by isolated maxima of the COM height
  (the largest within a quarter clock period either side); at each
  stride's COM-height minimum the body-frame linear and angular velocities
  are taken, mirrored (v_x, w_y, w_z negated) on strides of tripod B so that
  a gait alternating mirror-image tripods counts as steady; the criterion
  passes when every component stays within ``velocity_tol`` (0.05 m/s) and
  ``angular_tol`` (0.5 rad/s) of its 20-stride mean.  The measured
  deviations are kept, and the pass count at half and twice the tolerances
  is reported.
* A1.3's aerial phase "at" a maximum: the COM's apex (vz changing sign
  between two samples, contact flags being constant between samples) lies
  in an interval with all six legs up, so none touches the ground over a
  finite time around it.  The samples beside a maximum are not used: they
  are often the lift-off and touchdown events that bound a short flight.
* The fit's data are the selected stance (A1.3: at least one leg of the
  stance tripod down, all three of the flight tripod up) sampled at 81
  equally spaced instants; the sagittal plane is the body's heading at the
  stance's COM-height minimum; pitch is the elevation of the body's long
  axis, its rate and acceleration the components of the world angular
  velocity and acceleration about the heading's lateral axis.
* The hexapod's "fixed point" is its state at the end of the selected
  stance (liftoff), made dimensionless (length by the leg rest length
  eta_0, time by sqrt(eta_0 / g)), because rhex-slip's section is at
  liftoff; the paper takes "the appropriate projection of the initial data
  point" of the stance.
* Eq. 18's y is measured from the fitted foothold (y + dy): the 2-norm of y
  depends on the origin and the paper does not give one.
"""
from __future__ import annotations

import dataclasses
import functools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis import ReturnMap, closed_forms as cf, find_fixed_point, stability
from ..model import ModelError, Param, check_integer
from ..models.rhex import STATES, rhex, rhex_flow, rhex_hip, rhex_state
from ..models.rhex_slip import rhex_slip
from ..plots import pyplot, save
from ..simulate import simulate
from ..sweep import SIM_OUTCOMES, sweep
from . import _clean

__all__ = [
    "PAPER", "GRID_RANGES", "GRID_COUNTS", "rhex_akh_clock", "Criteria", "stability_criteria",
    "trajectory_criteria", "SagittalData", "stance_data", "TemplateFit", "fit_template", "fitting_errors",
    "template_params", "template_fixed_point", "analyse_run", "akh_clock_grid", "format_grid",
]

PAPER = {
    "runs": 1815, "stable": 522, "stable_fraction": 0.29,
    "fit_error_cartesian_pct": (3.82, 0.42), "fit_error_pitch_pct": (93.65, 25.76),
    "fixed_point_correlation_min": 0.5, "apex_correlation_min": 0.85, "share_all_abs_lambda_below_1.05": 0.92,
}
GRID_RANGES = {"t_c": (0.235, 0.245), "duty": (0.52, 0.60), "phi_s": (0.84, 1.04), "phi_o": (-0.16, 0.04)}
GRID_COUNTS = {"t_c": 3, "duty": 5, "phi_s": 11, "phi_o": 11}
DURATION = 10.0            # s, criterion A1.1
N_STRIDES = 20             # criterion A1.2
VELOCITY_TOL = 0.05        # m/s, our choice (the paper gives none)
ANGULAR_TOL = 0.5          # rad/s, our choice
N_FIT_SAMPLES = 81
EIG_SHARE_LIMIT = 1.05     # AKH-clock sec. 3.2.3
SYMMETRY_TOL = 1e-6        # |touchdown state - G(liftoff state)| of a symmetric orbit


# ------------------------------------------------------------------ the hexapod with a duty factor
def slow_phase_time(p) -> float:
    """t_s = (1 - d_f) t_c: AKH-clock's duty factor d_f = (t_c - t_s) / t_c."""
    return (1.0 - p["duty"]) * p["t_c"]


@functools.lru_cache(maxsize=1)
def rhex_akh_clock():
    """``rhex`` with the duty factor d_f (AKH-clock sec. 3.2) as a parameter
    in place of t_s, which is derived from it."""
    base = rhex()
    params = tuple(q for q in base.params if q.name != "t_s") + (
        Param("duty", 0.56, "", 0.0, 1.0, doc="AKH-clock duty factor d_f = (t_c - t_s) / t_c; t_s derived"),)
    return dataclasses.replace(base, name="rhex-akh-clock", params=params,
                               derived={**base.derived, "t_s": slow_phase_time})


RUNNING_START_SPEED = 1.2   # m/s: a level drop at this forward speed settles into the centre gait
RUNNING_START_STRIDES = 20


@functools.lru_cache(maxsize=1)
def running_start() -> tuple:
    """The start of every grid run: a steady running state of the grid's
    centre gait (the middle of GRID_RANGES), not a drop at rest (from rest
    1043 of 1815 runs fell within about 0.5 s).  The centre gait runs
    RUNNING_START_STRIDES clock periods from a level drop at
    RUNNING_START_SPEED; its state at the last strobe (clock = n t_c:
    tripod A at mid-stance in every gait of the grid) is taken with the
    clock, position, energy and battery reset (x = y = 0, toes moved with
    the body).  Returns (state by name, description)."""
    model = rhex_akh_clock()
    centre = {k: 0.5 * (lo + hi) for k, (lo, hi) in GRID_RANGES.items()}
    tr = simulate(model, rhex_state(z=0.2, vy=RUNNING_START_SPEED), "run", centre, section="run.stride",
                  crossings=RUNNING_START_STRIDES, record_every=0)
    if not tr.outcome.ok:
        raise ModelError(f"no running start: the centre gait {centre} did not run {RUNNING_START_STRIDES} strides "
                         f"from a drop at {RUNNING_START_SPEED} m/s ({tr.outcome})")
    x = dict(zip(STATES, (float(v) for v in tr.x_final[:len(STATES)])))
    for i in range(6):
        x[f"fx{i}"] -= x["x"]
        x[f"fy{i}"] -= x["y"]
    x.update(x=0.0, y=0.0, clock=0.0, energy=0.0, charge=1.0)
    text = (f"a steady running state of the centre gait (t_c {centre['t_c']:.3f} s, duty {centre['duty']:.2f}, "
            f"phi_s {centre['phi_s']:.2f} rad, phi_o {centre['phi_o']:.2f} rad) after {RUNNING_START_STRIDES} "
            f"strides from a level drop at {RUNNING_START_SPEED} m/s; forward speed there {x['vy']:.3f} m/s")
    return x, text


# ------------------------------------------------------------------ A1: stability criteria
# columns of the rhex state used here (locomotor.models.rhex.STATES)
# rhex's state layout, by name (the slices are contiguous runs of its STATES)
_Z = STATES.index("z")
_Q, _W, _V, _C, _SLOW = (slice(STATES.index(first), STATES.index(first) + n)
                         for first, n in (("qw", 4), ("wx", 3), ("vx", 3), ("c0", 6), ("slow_a", 2)))
TRIPOD_A = (3, 1, 5)
TRIPOD_B = (0, 4, 2)


def _rotation(q) -> np.ndarray:
    w, a, b, c = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
                     [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
                     [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)]])


def _stance_tripod(row) -> int:
    """0 (A) or 1 (B): the tripod in its slow phase (AKH-clock note 1); -1 if neither."""
    slow = row[_SLOW]
    if slow[0] > 0.5 and slow[1] < 0.5:
        return 0
    if slow[1] > 0.5 and slow[0] < 0.5:
        return 1
    return -1


def _isolated_maxima(t, z, half_window) -> np.ndarray:
    """Indices of samples that are the largest z within +-half_window and
    strictly above their neighbours."""
    idx = []
    for i in range(1, len(z) - 1):
        if not (z[i] > z[i - 1] and z[i] >= z[i + 1]):
            continue
        lo = np.searchsorted(t, t[i] - half_window, "left")
        hi = np.searchsorted(t, t[i] + half_window, "right")
        if z[i] >= np.max(z[lo:hi]) and (not idx or t[i] - t[idx[-1]] > half_window):
            idx.append(i)
    return np.array(idx, dtype=int)


@dataclass
class Criteria:
    """AKH-clock Appendix A1 for one run: each criterion's verdict, the
    measured values behind it, and the selected stride (sample indices)."""

    completed: bool
    steady: bool
    flight_at_maxima: bool
    tripod_at_minimum: bool
    values: dict = field(default_factory=dict)
    stride: tuple[int, int, int] | None = None     # (maximum, minimum, maximum) of the selected stride
    stance_tripod: int = -1

    @property
    def passed(self) -> bool:
        return self.completed and self.steady and self.flight_at_maxima and self.tripod_at_minimum

    @property
    def passed_without_flight(self) -> bool:
        """A1 without the aerial phases of A1.3 (for gaits that have none)."""
        return self.completed and self.steady and self.tripod_at_minimum

    def as_dict(self) -> dict:
        return {"completed": self.completed, "steady": self.steady, "flight_at_maxima": self.flight_at_maxima,
                "tripod_at_minimum": self.tripod_at_minimum, "passed": self.passed,
                "passed_without_flight": self.passed_without_flight, **self.values}


def stability_criteria(t, x, *, completed: bool, t_c: float, duration: float = DURATION,
                       n_strides: int = N_STRIDES, velocity_tol: float = VELOCITY_TOL,
                       angular_tol: float = ANGULAR_TOL) -> Criteria:
    """AKH-clock Appendix A1 on samples ``x`` (rows of the rhex state) at
    times ``t``; ``completed``: the run reached its end without a terminal
    event.  See the module docstring for the choices the paper leaves open."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    keep = np.ones(len(t), bool)
    keep[:-1] = t[1:] > t[:-1]          # samples at an event appear twice: keep the later
    t, x = t[keep], x[keep]
    done = bool(completed) and len(t) > 0 and t[-1] >= duration * (1 - 1e-12)
    values: dict = {"duration_s": float(t[-1]) if len(t) else 0.0}
    z = x[:, _Z]
    maxima = _isolated_maxima(t, z, 0.25 * t_c)
    values["n_maxima"] = int(len(maxima))
    crit = Criteria(bool(done), False, False, False, values)
    if len(maxima) < n_strides + 1:
        values["reason"] = f"{len(maxima)} COM-height maxima, fewer than the {n_strides + 1} of {n_strides} strides"
        return crit
    minima = [a + int(np.argmin(z[a:b + 1])) for a, b in zip(maxima[:-1], maxima[1:])]
    lin, ang = [], []
    for i in minima[-n_strides:]:
        R = _rotation(x[i, _Q])
        v = R.T @ x[i, _V]
        w = x[i, _W].copy()
        if _stance_tripod(x[i]) == 1:
            v[0], w[1], w[2] = -v[0], -w[1], -w[2]
        lin.append(v)
        ang.append(w)
    lin, ang = np.array(lin), np.array(ang)
    lin_dev = float(np.max(np.abs(lin - lin.mean(axis=0))))
    ang_dev = float(np.max(np.abs(ang - ang.mean(axis=0))))
    values.update(velocity_deviation_m_s=lin_dev, angular_deviation_rad_s=ang_dev,
                  mean_body_velocity_m_s=lin.mean(axis=0).tolist())
    crit.steady = lin_dev <= velocity_tol and ang_dev <= angular_tol
    a, b = int(maxima[-3]), int(maxima[-2])
    m = a + int(np.argmin(z[a:b + 1]))
    crit.stride = (a, m, b)
    apexes = [_apex_interval(t, x, j) for j in (a, b)]
    values.update(_aerial_phases(t, x, maxima[-n_strides - 1:], [tk for _, tk in apexes], 0.25 * t_c))
    # airborne at both maxima: the COM's apex (vz = 0 between samples) lies
    # inside an interval with all six legs up, so none touches the ground over
    # a finite time around it; the samples next to a maximum are often the
    # lift-off and touchdown events that bound the flight and hold a leg down
    crit.flight_at_maxima = bool(all(np.all(x[i, _C] < 0.5) for i, _ in apexes))
    tri = _stance_tripod(x[m])
    crit.stance_tripod = tri
    if tri >= 0:
        stance, swing = (TRIPOD_A, TRIPOD_B) if tri == 0 else (TRIPOD_B, TRIPOD_A)
        c = x[m, _C]
        crit.tripod_at_minimum = bool(all(c[i] > 0.5 for i in stance) and all(c[i] < 0.5 for i in swing))
    values["legs_down_at_minimum"] = [int(v > 0.5) for v in x[m, _C]]
    values["stance_tripod"] = "AB"[tri] if tri >= 0 else "none"
    return crit


def _apex_interval(t, x, j) -> tuple[int, float]:
    """The sample interval [t_i, t_i+1] in which the COM's vertical velocity
    changes sign from + to - at the sampled maximum j, and the apex time in
    it (linear in vz)."""
    vz = x[:, 12]
    i = min(max(j if vz[j] > 0 else j - 1, 0), len(t) - 2)
    v0, v1 = vz[i], vz[i + 1]
    frac = v0 / (v0 - v1) if v0 > 0 >= v1 else (1.0 if v0 > 0 else 0.0)
    return i, float(t[i] + frac * (t[i + 1] - t[i]))


def _aerial_phases(t, x, maxima, apex_times, half_window) -> dict:
    """Where the run is airborne (all six legs up), for A1.3's diagnosis:
    the share of the time between the first and last of ``maxima`` with
    every leg up, the number of aerial phases beginning there, and for the selected
    stride's two apexes (``apex_times``) the signed time from an apex to the
    nearest aerial instant (0: airborne at the apex; positive: after it),
    the larger in magnitude of the two (NaN: none within ``half_window``).
    Contact flags are constant between samples and a sample at an event
    holds the state after it, so interval [t_i, t_i+1) has sample i's flags."""
    up = np.all(x[:, _C] < 0.5, axis=1)
    lo, hi = int(maxima[0]), int(maxima[-1])
    span = t[hi] - t[lo]
    seg = up[lo:hi]
    share = float(np.diff(t[lo:hi + 1])[seg].sum() / span) if span > 0 else 0.0
    starts = int(np.sum(seg[1:] & ~seg[:-1]))        # phases that begin inside the window
    offsets = []
    for tj in apex_times:
        near = np.flatnonzero(up[:-1] & (t[1:] >= tj - half_window) & (t[:-1] <= tj + half_window))
        if near.size == 0:
            offsets.append(math.nan)
            continue
        t0, t1 = t[near], t[near + 1]
        d = np.where(tj < t0, t0 - tj, np.where(tj > t1, t1 - tj, 0.0))
        offsets.append(float(d[np.argmin(np.abs(d))]))
    worst = max(offsets, key=lambda v: math.inf if math.isnan(v) else abs(v))
    return {"aerial_share": share, "aerial_phases": starts, "aerial_offset_s": worst}


def _stance_leg_lengths(row, pv) -> list[float]:
    """Hip-to-toe lengths [m] of the legs in contact in one rhex state row
    (the lift-off rule lets a stance leg be longer than its rest length)."""
    R = _rotation(row[_Q])
    out = []
    for i in range(6):
        if row[_C][i] > 0.5:
            ax, ay = rhex_hip(pv, i)[:2]
            toe = np.array([row[19 + 2 * i], row[20 + 2 * i], 0.0])
            out.append(float(np.linalg.norm(R.T @ (toe - row[0:3]) - np.array([ax, ay, 0.0]))))
    return out


def _trajectory_rows(traj):
    n = traj.model.modes[0].dim
    t = traj.t
    keep = np.ones(len(t), bool)
    keep[:-1] = t[1:] > t[:-1]
    return t[keep], traj.x[keep, :n]


def trajectory_criteria(traj, **options) -> Criteria:
    """:func:`stability_criteria` of a hexapod :class:`~locomotor.Trajectory`."""
    t, x = _trajectory_rows(traj)
    p = traj.model.params_dict(traj.params)
    return stability_criteria(t, x, completed=traj.outcome.status == "completed", t_c=p["t_c"], **options)


# ------------------------------------------------------------------ A2: the stance data and the fit
@dataclass
class SagittalData:
    """One stance in the sagittal plane: positions, velocities and
    accelerations at times ``t`` (SI units); ``i_ref`` the sample at the
    COM-height minimum."""

    t: np.ndarray
    y: np.ndarray
    ydot: np.ndarray
    z: np.ndarray
    zdot: np.ndarray
    theta: np.ndarray
    thetadot: np.ndarray
    yddot: np.ndarray
    zddot: np.ndarray
    thetaddot: np.ndarray
    i_ref: int | None = None

    def __post_init__(self):
        for f in dataclasses.fields(self):
            if f.name != "i_ref":
                setattr(self, f.name, np.asarray(getattr(self, f.name), float))
        self.i_ref = int(np.argmin(self.z)) if self.i_ref is None else int(self.i_ref)


def stance_data(traj, criteria: Criteria, n_samples: int = N_FIT_SAMPLES):
    """The selected stance of a hexapod run (AKH-clock A1.3 and note 1) as
    :class:`SagittalData` (y from the COM at the COM-height minimum), with the
    heading used; None if the stride has no such stance."""
    t, x = _trajectory_rows(traj)
    a, m, b = criteria.stride
    tri = criteria.stance_tripod
    if tri < 0:
        return None
    stance, swing = (TRIPOD_A, TRIPOD_B) if tri == 0 else (TRIPOD_B, TRIPOD_A)

    def on(i):
        c = x[i, _C]
        return any(c[j] > 0.5 for j in stance) and all(c[j] < 0.5 for j in swing)

    if not on(m):
        return None
    lo = m
    while lo > a and on(lo - 1):
        lo -= 1
    hi = m
    while hi < b and on(hi + 1):
        hi += 1
    t0, t1 = t[lo], t[hi]
    if not t1 > t0:
        return None
    times = np.linspace(t0, t1, n_samples)
    xs, _ = traj.sample(times)
    n = traj.model.modes[0].dim
    xs = xs[:, :n]
    p = traj.model.param_vector(traj.model.params_dict(traj.params))
    R_ref = _rotation(x[m, _Q])
    heading = math.atan2(-R_ref[0, 1], R_ref[1, 1])     # yaw of the body's long axis
    fwd = np.array([-math.sin(heading), math.cos(heading), 0.0])
    lat = np.array([math.cos(heading), math.sin(heading), 0.0])
    dx = np.zeros(n)
    mode = traj.model.mode("run")
    rows = []
    for tk, xk in zip(times, xs):
        rhex_flow(tk, mode.named(xk), p, mode.named(dx))
        R = _rotation(xk[_Q])
        body_y = R[:, 1]
        theta = math.atan2(body_y[2], float(body_y @ fwd))
        rows.append((fwd @ xk[0:3], fwd @ xk[_V], xk[_Z], xk[12], theta, lat @ (R @ xk[_W]),
                     fwd @ dx[10:13], dx[12], lat @ (R @ dx[7:10])))
    arr = np.array(rows)
    i_ref = int(np.argmin(arr[:, 2]))
    arr[:, 0] -= arr[i_ref, 0]
    data = SagittalData(times, *arr.T, i_ref=i_ref)
    return data


def _potential_terms(c, y, z, theta, rest_length):
    """V of AKH-clock eq. 16 and its partial derivatives in y, z, theta."""
    kappa, ctt, ctp, cpp, dy = c[:5]
    Y = y + dy
    zeta = np.sqrt(Y * Y + z * z)
    psi = np.arctan2(Y, z)
    W = kappa + ctt * theta ** 2 + ctp * theta * psi + cpp * psi ** 2
    s = zeta - rest_length
    V = 0.5 * s * s * W
    W_psi = ctp * theta + 2 * cpp * psi
    W_theta = 2 * ctt * theta + ctp * psi
    V_y = s * W * Y / zeta + 0.5 * s * s * W_psi * z / zeta ** 2
    V_z = s * W * z / zeta - 0.5 * s * s * W_psi * Y / zeta ** 2
    V_theta = 0.5 * s * s * W_theta
    return V, V_y, V_z, V_theta


@dataclass
class TemplateFit:
    """c = (kappa [N/m], c_tt, c_tp, c_pp [N/m per rad^2], dy [m], E [J]) of
    AKH-clock eq. 16-17 with the least-squares cost, iterations and success."""

    c: np.ndarray
    cost: float
    nfev: int
    success: bool
    message: str
    start: np.ndarray

    @property
    def named(self) -> dict:
        return dict(zip(("kappa", "c_tt", "c_tp", "c_pp", "dy", "E"), (float(v) for v in self.c)))


def _residuals(c, d: SagittalData, m, inertia, rest_length, g):
    V, V_y, V_z, V_th = _potential_terms(c, d.y, d.z, d.theta, rest_length)
    E = c[5]
    return np.concatenate([
        m * d.yddot + V_y,
        m * (d.zddot + g) + V_z,
        inertia * d.thetaddot + V_th,
        0.5 * inertia * d.thetadot ** 2 - (E - V - m * g * d.z - 0.5 * m * (d.ydot ** 2 + d.zdot ** 2)),
    ])


def fit_template(data: SagittalData, *, m: float, inertia: float, rest_length: float, g: float = 9.81,
                 start=None) -> TemplateFit:
    """AKH-clock eq. 17: the least-squares fit of c to one stance.  F(c, x)
    is the right-hand side of eq. 16 (forces, pitch torque, pitch kinetic
    energy from the energy balance) at the data's states; X the data's
    m yddot, m (zddot + g), I thetaddot and I thetadot^2 / 2.  The default
    start: kappa from the vertical force balance, c_* = 0, dy = 0 (the foot
    under the COM at its lowest), E the data's mean energy with that spring."""
    # scipy.optimize/integrate cost ~0.7 s at import; only this computation needs them
    from scipy.optimize import least_squares

    if start is None:
        comp = rest_length - np.sqrt(data.y ** 2 + data.z ** 2)
        good = comp > 0.1 * max(np.max(comp), 1e-12)
        kappa0 = float(np.median(m * (data.zddot[good] + g) / comp[good])) if np.any(good) else m * g / rest_length
        kappa0 = kappa0 if kappa0 > 0 else m * g / rest_length
        c0 = np.array([kappa0, 0.0, 0.0, 0.0, 0.0, 0.0])
        V = _potential_terms(c0, data.y, data.z, data.theta, rest_length)[0]
        c0[5] = float(np.mean(V + m * g * data.z + 0.5 * m * (data.ydot ** 2 + data.zdot ** 2)
                              + 0.5 * inertia * data.thetadot ** 2))
    else:
        c0 = np.asarray(start, float)
    scale = np.array([max(abs(c0[0]), 1.0), max(abs(c0[0]), 1.0), max(abs(c0[0]), 1.0), max(abs(c0[0]), 1.0),
                      rest_length, max(abs(c0[5]), 1.0)])
    sol = least_squares(_residuals, c0, args=(data, m, inertia, rest_length, g), x_scale=scale, method="lm",
                        xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=2000)
    return TemplateFit(sol.x, float(sol.cost), int(sol.nfev), bool(sol.success), str(sol.message), c0)


def _template_flow(c, m, inertia, rest_length, g):
    def f(t, s):
        y, z, th = s[0], s[2], s[4]
        _, V_y, V_z, V_th = _potential_terms(c, y, z, th, rest_length)
        return [s[1], -V_y / m, s[3], -g - V_z / m, s[5], -V_th / inertia]
    return f


def fitting_errors(fit: TemplateFit, data: SagittalData, *, m: float, inertia: float, rest_length: float,
                   g: float = 9.81) -> dict:
    """AKH-clock eq. 18 (Appendix A3): the fitted template's stance run over
    the data's time span from the data's state at the COM-height minimum
    (ydot rescaled to the fitted energy, note 2); percent errors per
    coordinate, their Cartesian mean (y, ydot, z, zdot) and pitch mean."""
    # scipy.optimize/integrate cost ~0.7 s at import; only this computation needs them
    from scipy.integrate import solve_ivp

    c = fit.c
    i = data.i_ref
    V = _potential_terms(c, data.y[i], data.z[i], data.theta[i], rest_length)[0]
    kinetic_y = c[5] - V - m * g * data.z[i] - 0.5 * m * data.zdot[i] ** 2 - 0.5 * inertia * data.thetadot[i] ** 2
    if not kinetic_y > 0:
        return {"error": "the fitted energy leaves no forward speed at the COM-height minimum"}
    ydot0 = math.copysign(math.sqrt(2 * kinetic_y / m), data.ydot[i] if data.ydot[i] != 0 else 1.0)
    s0 = [data.y[i], ydot0, data.z[i], data.zdot[i], data.theta[i], data.thetadot[i]]
    f = _template_flow(c, m, inertia, rest_length, g)
    out = np.empty((len(data.t), 6))
    out[i] = s0
    for sel, span in ((slice(i + 1, None), (data.t[i], data.t[-1])), (slice(None, i), (data.t[i], data.t[0]))):
        ts = data.t[sel] if sel.start is not None else data.t[sel][::-1]
        if len(ts) == 0:
            continue
        sol = solve_ivp(f, span, s0, method="DOP853", t_eval=ts, rtol=1e-10, atol=1e-12)
        if sol.status != 0 or sol.y.shape[1] != len(ts):
            return {"error": f"the template's stance run failed: {sol.message}"}
        out[sel] = sol.y.T if sel.start is not None else sol.y.T[::-1]
    dy = c[4]
    sim = {"y": data.y + dy, "ydot": data.ydot, "z": data.z, "zdot": data.zdot, "theta": data.theta,
           "thetadot": data.thetadot}
    tmpl = {"y": out[:, 0] + dy, "ydot": out[:, 1], "z": out[:, 2], "zdot": out[:, 3], "theta": out[:, 4],
            "thetadot": out[:, 5]}
    err = {k: 100.0 * float(np.linalg.norm(sim[k] - tmpl[k]) / np.linalg.norm(sim[k])) for k in sim}
    return {"per_coordinate_pct": err,
            "cartesian_pct": float(np.mean([err[k] for k in ("y", "ydot", "z", "zdot")])),
            "pitch_pct": float(np.mean([err["theta"], err["thetadot"]])),
            "template": tmpl}


# ------------------------------------------------------------------ the fitted template's fixed point
def template_params(fit: TemplateFit, clock: dict, *, m: float, inertia: float, rest_length: float,
                    g: float = 9.81) -> tuple[dict, float]:
    """rhex-slip's dimensionless parameters and energy for a fit (length by
    eta_0 = rest_length, time by sqrt(eta_0 / g), energy by m g eta_0);
    ``clock`` = t_c, t_s [s], phi_s, phi_o [rad]."""
    kappa, ctt, ctp, cpp, _, E = fit.c
    T = math.sqrt(rest_length / g)
    params = {"gamma": kappa * rest_length / (m * g), "J": inertia / (m * rest_length ** 2), "d": 0.0,
              "c_tt": ctt / kappa, "c_tp": ctp / kappa, "c_pp": cpp / kappa,
              "t_c": clock["t_c"] / T, "t_s": clock["t_s"] / T, "phi_s": clock["phi_s"], "phi_o": clock["phi_o"]}
    return params, E / (m * g * rest_length)


@functools.lru_cache(maxsize=1)
def _template_model():
    return rhex_slip()


def template_fixed_point(params: dict, E: float, guess) -> dict:
    """The fixed point of rhex-slip's liftoff map from ``guess`` (Newton,
    lm.find_fixed_point), its eigenvalues (variational Jacobian), |det DR|,
    the region pair, AKH-clock Table 1's |det| and the orbit's asymmetry
    (|touchdown state - G(liftoff state)|, zero on a symmetric orbit)."""
    model = _template_model()
    out: dict = {"converged": False}
    try:
        rm = ReturnMap(model, "liftoff", params, {"E": E})
        fp = find_fixed_point(rm, np.asarray(guess, float))
    except (ModelError, ArithmeticError) as exc:
        out["message"] = str(exc)
        return out
    out.update(converged=bool(fp.converged), message=fp.message, z=fp.z.tolist(), residual=fp.residual)
    if not fp.converged:
        return out
    try:
        st = stability(rm, fp, method="variational")
    except Exception as exc:  # noqa: BLE001 -- a Jacobian that cannot be taken is a result here
        out["message"] = f"no Jacobian: {exc}"
        return out
    ev = st.eigenvalues
    out.update(eigenvalues=[[float(e.real), float(e.imag)] for e in ev],
               abs_eigenvalues=sorted((float(abs(e)) for e in ev), reverse=True),
               abs_det=abs(float(st.det)), verdict=st.verdict)
    z0, th0, zd0, thd0 = fp.z
    mode, x0 = rm.lift(fp.z)
    tr = simulate(model, x0, mode, params, section="flight.touchdown", crossings=1)
    td = tr.events_named("touchdown")
    if td:
        xb = td[0].x_before
        flight_time = td[0].t - tr.t[0]
        out["asymmetry"] = float(np.max(np.abs(np.array([xb[1] - z0, xb[2] + th0, xb[4] + zd0, xb[5] - thd0]))))
        t_c, t_s, phi_s, phi_o = (params[k] for k in ("t_c", "t_s", "phi_s", "phi_o"))
        tlo = cf.clock_time(math.acos(z0) + th0, t_c, t_s, phi_s, phi_o)
        pair = (cf.clock_region(tlo, t_c, t_s), cf.clock_region(tlo + flight_time, t_c, t_s))
        out["pair"] = list(pair)
        out["flight_time"] = float(flight_time)
        if 0 not in pair:
            out["abs_det_table1"] = cf.clock_det_table1(pair, z0, zd0, thd0, t_c, t_s, phi_s, phi_o)
    ydot0 = x0[3]
    out["apex_height"] = float(z0 + max(zd0, 0.0) ** 2 / 2)
    out["apex_speed"] = float(ydot0)
    return out


# ------------------------------------------------------------------ one run, analysed
def _hexapod_constants(p: dict) -> dict:
    return {"m": p["m"], "inertia": p["Ixx"], "rest_length": p["rest_length"], "g": p["g"]}


def analyse_run(traj, *, criteria_options: dict | None = None, keep_series: bool = False,
                require_flight: bool = False) -> dict:
    """Everything the grid records for one hexapod run: the A1 criteria and,
    for a run that passes them (``require_flight`` False: all but the aerial
    phases of A1.3, a superset of the A1 runs), the fit, its fitting errors, the hexapod's and the
    fitted template's fixed points (dimensionless, at liftoff), apexes
    (m, m/s) and the template's eigenvalues and |det| against Table 1."""
    crit = trajectory_criteria(traj, **(criteria_options or {}))
    res: dict = {"criteria": crit.as_dict()}
    if crit.stride is not None:
        t, x = _trajectory_rows(traj)
        pv = traj.model.param_vector(traj.model.params_dict(traj.params))
        lengths = [v for j in (crit.stride[0], crit.stride[2]) for v in _stance_leg_lengths(x[j], pv)]
        res["criteria"]["max_leg_length_at_maxima"] = max(lengths) / pv.rest_length if lengths else math.nan
    if not (crit.passed if require_flight else crit.passed_without_flight):
        return res
    p = traj.model.params_dict(traj.params)
    k = _hexapod_constants(p)
    data = stance_data(traj, crit)
    if data is None:
        res["fit_error"] = "no stance of the selected stride"
        return res
    fit = fit_template(data, **k)
    res["fit"] = {**fit.named, "cost": fit.cost, "nfev": fit.nfev, "success": fit.success}
    errs = fitting_errors(fit, data, **k)
    if keep_series:
        res["series"] = {"data": data, "errors": errs}
    res["fit_errors"] = {kk: v for kk, v in errs.items() if kk != "template"}
    L, g = k["rest_length"], k["g"]
    T = math.sqrt(L / g)
    v = math.sqrt(g * L)
    res["hexapod_fixed_point"] = [data.z[-1] / L, data.theta[-1], data.zdot[-1] / v, data.thetadot[-1] * T]
    t, x = _trajectory_rows(traj)
    _, _, b = crit.stride
    R = _rotation(x[b, _Q])
    heading = math.atan2(-R[0, 1], R[1, 1])
    fwd = np.array([-math.sin(heading), math.cos(heading), 0.0])
    res["hexapod_apex"] = [float(x[b, _Z]), float(fwd @ x[b, _V])]
    pv = traj.model.param_vector(p)           # with the derived t_s
    clock = {q: float(getattr(pv, q)) for q in ("t_c", "t_s", "phi_s", "phi_o")}
    params, E = template_params(fit, clock, **k)
    res["template_params"] = params
    res["template_E"] = E
    tfp = template_fixed_point(params, E, res["hexapod_fixed_point"])
    if "apex_height" in tfp:
        tfp["apex"] = [tfp.pop("apex_height") * L, tfp.pop("apex_speed") * v]
    res["template"] = tfp
    return res


# ------------------------------------------------------------------ the grid on the sweep machinery
_memo: dict = {"traj": None, "result": None}

METRICS = (
    "completed", "steady", "flight_at_maxima", "tripod_at_minimum", "passed", "passed_without_flight",
    "velocity_deviation",
    "angular_deviation", "n_maxima", "aerial_share", "aerial_phases", "aerial_offset", "max_leg_length_at_maxima",
    "kappa", "c_tt", "c_tp", "c_pp", "dy", "E_fit", "fit_cost", "fit_nfev", "fit_success",
    "err_cartesian", "err_pitch", "err_y", "err_ydot", "err_z", "err_zdot", "err_theta", "err_thetadot",
    "hex_z", "hex_theta", "hex_zdot", "hex_thetadot", "hex_apex_z", "hex_apex_ydot",
    "tmpl_converged", "tmpl_z", "tmpl_theta", "tmpl_zdot", "tmpl_thetadot", "tmpl_residual",
    "tmpl_abs_eig0", "tmpl_abs_eig1", "tmpl_abs_eig2", "tmpl_abs_eig3", "tmpl_abs_det", "tmpl_abs_det_table1",
    "tmpl_pair_lo", "tmpl_pair_td", "tmpl_asymmetry", "tmpl_apex_z", "tmpl_apex_ydot",
)


def _run_metric(name: str, traj) -> float:
    """One number of :func:`analyse_run` (a sweep metric; the analysis is
    made once per trajectory)."""
    if _memo["traj"] is not traj:
        _memo["traj"], _memo["result"] = traj, analyse_run(traj)
    r = _memo["result"]
    c = r["criteria"]
    simple = {"completed": c["completed"], "steady": c["steady"], "flight_at_maxima": c["flight_at_maxima"],
              "tripod_at_minimum": c["tripod_at_minimum"], "passed": c["passed"],
              "passed_without_flight": c["passed_without_flight"],
              "velocity_deviation": c.get("velocity_deviation_m_s"),
              "angular_deviation": c.get("angular_deviation_rad_s"), "n_maxima": c.get("n_maxima"),
              "aerial_share": c.get("aerial_share"), "aerial_phases": c.get("aerial_phases"),
              "aerial_offset": c.get("aerial_offset_s"), "max_leg_length_at_maxima": c.get("max_leg_length_at_maxima")}
    if name in simple:
        v = simple[name]
        return math.nan if v is None else float(v)
    fit = r.get("fit", {})
    errs = r.get("fit_errors", {})
    per = errs.get("per_coordinate_pct", {})
    hfp = r.get("hexapod_fixed_point", [math.nan] * 4)
    hap = r.get("hexapod_apex", [math.nan] * 2)
    tp = r.get("template", {})
    tz = tp.get("z", [math.nan] * 4) if tp.get("converged") else [math.nan] * 4
    eig = tp.get("abs_eigenvalues", [math.nan] * 4)
    pair = tp.get("pair", [math.nan, math.nan])
    tap = tp.get("apex", [math.nan] * 2)
    table = {
        "kappa": fit.get("kappa"), "c_tt": fit.get("c_tt"), "c_tp": fit.get("c_tp"), "c_pp": fit.get("c_pp"),
        "dy": fit.get("dy"), "E_fit": fit.get("E"), "fit_cost": fit.get("cost"), "fit_nfev": fit.get("nfev"),
        "fit_success": fit.get("success"),
        "err_cartesian": errs.get("cartesian_pct"), "err_pitch": errs.get("pitch_pct"),
        **{f"err_{k}": per.get(k) for k in ("y", "ydot", "z", "zdot", "theta", "thetadot")},
        "hex_z": hfp[0], "hex_theta": hfp[1], "hex_zdot": hfp[2], "hex_thetadot": hfp[3],
        "hex_apex_z": hap[0], "hex_apex_ydot": hap[1],
        "tmpl_converged": tp.get("converged") if tp else None,
        "tmpl_z": tz[0], "tmpl_theta": tz[1], "tmpl_zdot": tz[2], "tmpl_thetadot": tz[3],
        "tmpl_residual": tp.get("residual"),
        **{f"tmpl_abs_eig{i}": eig[i] if i < len(eig) else None for i in range(4)},
        "tmpl_abs_det": tp.get("abs_det"), "tmpl_abs_det_table1": tp.get("abs_det_table1"),
        "tmpl_pair_lo": pair[0], "tmpl_pair_td": pair[1], "tmpl_asymmetry": tp.get("asymmetry"),
        "tmpl_apex_z": tap[0], "tmpl_apex_ydot": tap[1],
    }
    v = table[name]
    return math.nan if v is None else float(v)


def grid_values(grid_size=None) -> dict:
    """The grid: GRID_COUNTS points per parameter over GRID_RANGES (both ends
    included; a single point sits at the range's centre)."""
    counts = dict(GRID_COUNTS)
    if grid_size is not None:
        sizes = list(grid_size)
        if len(sizes) != 4:
            raise ModelError(f"grid_size = {grid_size!r}: give four counts (t_c, duty, phi_s, phi_o)")
        for k, n in zip(GRID_COUNTS, sizes):
            counts[k] = check_integer(f"grid_size[{k}]", n, 1, 101)
    out = {}
    for k, (lo, hi) in GRID_RANGES.items():
        n = counts[k]
        out[k] = np.round(np.linspace(lo, hi, n), 12) if n > 1 else np.array([0.5 * (lo + hi)])
    return out


def _mean_sd(v) -> list:
    v = np.asarray([x for x in v if np.isfinite(x)], float)
    return [float(v.mean()), float(v.std(ddof=1)) if len(v) > 1 else math.nan, int(len(v))] if len(v) else \
        [math.nan, math.nan, 0]


def _corr(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return math.nan
    return float(np.corrcoef(a[ok], b[ok])[0, 1])


def akh_clock_grid(out_dir=None, plot: str | None = None, *, grid_size=None, store=None,
                   executor: str = "local", workers: int | None = None, address: str | None = None) -> dict:
    """AKH-clock sec. 3.2 on the hexapod (module docstring): the grid's runs
    as a sweep (``store``: a resumable zarr folder; ``executor`` local,
    serial or dask), the A1 pass count, fitting errors, fixed-point and apex
    correlations, the share of fitted fixed points with all |lambda| < 1.05,
    |det DR| against Table 1, figures as AKH-clock Fig. 3-5 and JSON."""
    grid = grid_values(grid_size)
    model = rhex_akh_clock()
    metrics = {name: functools.partial(_run_metric, name) for name in METRICS}
    if store is None and out_dir is not None:
        store = str(Path(out_dir) / "akh_clock_grid.zarr")
    ds = sweep(model, grid, job="simulate", store=store, executor=executor, workers=workers, address=address,
               metrics=metrics, x0=running_start()[0], t_end=DURATION, chunks={"t_c": 1, "duty": 1, "phi_s": 2})
    names = list(grid)
    flat = {k: np.asarray(ds[k].values, float).ravel() for k in METRICS}
    mesh = np.meshgrid(*[grid[k] for k in names], indexing="ij")
    coords = {k: m.ravel() for k, m in zip(names, mesh)}
    sim_outcome = np.asarray(ds["sim_outcome"].values).ravel()
    n = len(sim_outcome)
    passed = flat["passed"] > 0.5
    n_pass = int(passed.sum())
    # every run passing A1 but for the aerial phases of A1.3 is fitted (a
    # superset of the A1 runs); the statistics are those of fit_set's runs
    relaxed = flat["passed_without_flight"] > 0.5
    fit_sel, fit_label = fit_set(passed, relaxed)
    fitted = fit_sel & np.isfinite(flat["err_cartesian"])
    conv = fitted & (flat["tmpl_converged"] > 0.5)
    eigs = np.column_stack([flat[f"tmpl_abs_eig{i}"] for i in range(4)])
    has_eig = conv & np.all(np.isfinite(eigs), axis=1)
    below = has_eig & np.all(eigs < EIG_SHARE_LIMIT, axis=1)
    stable_t = has_eig & np.all(eigs < 1.0 - 1e-6, axis=1)
    # Table 1 holds at symmetric fixed points (AKH-clock sec. 1.3.2); Newton from
    # the hexapod's state may find an asymmetric one, reported apart
    symmetric = has_eig & (flat["tmpl_asymmetry"] < SYMMETRY_TOL)
    with_table = symmetric & np.isfinite(flat["tmpl_abs_det_table1"])
    det_diff = np.abs(flat["tmpl_abs_det"] - flat["tmpl_abs_det_table1"])[with_table]
    outcome_names = {code: nm for code, (nm, _) in SIM_OUTCOMES.items()}
    counts = {}
    for code in np.unique(sim_outcome):
        counts[outcome_names.get(int(code), str(code))] = int(np.sum(sim_outcome == code))
    crit_counts = {k: int(np.sum(flat[k] > 0.5)) for k in ("completed", "steady", "flight_at_maxima",
                                                              "tripod_at_minimum")}
    fp_r = {k: _corr(flat[f"hex_{k}"][conv], flat[f"tmpl_{k}"][conv]) for k in ("z", "theta", "zdot", "thetadot")}
    apex_r = {k: _corr(flat[f"hex_apex_{k}"][conv], flat[f"tmpl_apex_{k}"][conv]) for k in ("z", "ydot")}
    # sensitivity of A1.2 to its tolerances (the paper gives none)
    comp, fl, tr_ = (flat[k] > 0.5 for k in ("completed", "flight_at_maxima", "tripod_at_minimum"))
    sens = {}
    for factor in (0.5, 1.0, 2.0):
        steady = (flat["velocity_deviation"] <= factor * VELOCITY_TOL) & \
                 (flat["angular_deviation"] <= factor * ANGULAR_TOL)
        sens[f"x{factor:g}"] = {"A1": int(np.sum(comp & steady & fl & tr_)),
                                "without_flight": int(np.sum(comp & steady & tr_))}
    by_sign = {}
    for label, sel in (("phi_o<0", coords["phi_o"] < -1e-12), ("phi_o=0", np.abs(coords["phi_o"]) <= 1e-12),
                       ("phi_o>0", coords["phi_o"] > 1e-12)):
        by_sign[label] = {"runs": int(sel.sum()), "passed": int(np.sum(sel & passed)),
                          "passed_without_flight": int(np.sum(sel & relaxed)),
                          "template_stable": int(np.sum(sel & stable_t)),
                          "template_all_below_1.05": int(np.sum(sel & below))}
    result = {
        "title": "AKH-clock sec. 3.2 / Appendix A on the rhex hexapod",
        "grid": {k: [float(v) for v in grid[k]] for k in names},
        "grid_spacing_inferred": "1815 = 3 (t_c, step 0.005 s) x 5 (d_f, 0.02) x 11 (phi_s, 0.02) x 11 (phi_o, 0.02)",
        "duty_definition": "d_f = (t_c - t_s) / t_c (AKH-clock sec. 3.2), so t_s = (1 - d_f) t_c",
        "start": running_start()[1],
        "runs": n, "outcomes": counts, "criteria_counts": crit_counts,
        "passed": n_pass, "passed_fraction": n_pass / n if n else math.nan,
        "passed_without_flight": int(relaxed.sum()),
        "passed_without_flight_fraction": float(relaxed.sum() / n) if n else math.nan,
        "fit_set": fit_label,
        "aerial": _aerial_summary(flat),
        "fitted_A1_runs": int((fitted & passed).sum()),
        "passed_at_tolerance_factor": sens,
        "criteria_tolerances": {"velocity_m_s": VELOCITY_TOL, "angular_rad_s": ANGULAR_TOL,
                                "strides": N_STRIDES, "duration_s": DURATION},
        "largest_deviations": {"velocity_m_s": _nanmax(flat["velocity_deviation"][comp]),
                               "angular_rad_s": _nanmax(flat["angular_deviation"][comp])},
        "fitted": int(fitted.sum()),
        "fit_error_cartesian_pct": _mean_sd(flat["err_cartesian"][fitted]),
        "fit_error_pitch_pct": _mean_sd(flat["err_pitch"][fitted]),
        "fit_error_per_coordinate_pct": {k: _mean_sd(flat[f"err_{k}"][fitted])
                                         for k in ("y", "ydot", "z", "zdot", "theta", "thetadot")},
        "template_fixed_points": int(conv.sum()),
        "template_with_eigenvalues": int(has_eig.sum()),
        "template_asymptotically_stable": int(stable_t.sum()),
        "share_all_abs_lambda_below_1.05": float(below.sum() / has_eig.sum()) if has_eig.any() else math.nan,
        "fixed_point_correlation": fp_r, "apex_correlation": apex_r,
        "symmetric_fixed_points": int(symmetric.sum()),
        "asymmetric_fixed_points": int((has_eig & ~symmetric).sum()),
        "region_pairs": {f"{a:g}->{b:g}": int(np.sum(symmetric & (flat["tmpl_pair_lo"] == a)
                                                        & (flat["tmpl_pair_td"] == b)))
                         for a, b in sorted({(float(p), float(q)) for p, q in
                                             zip(flat["tmpl_pair_lo"][symmetric], flat["tmpl_pair_td"][symmetric])})},
        "template_max_abs_lambda_quantiles": ({f"q{q}": float(v) for q, v in zip(
            (0, 10, 50, 90, 100), np.percentile(eigs[has_eig, 0], (0, 10, 50, 90, 100)))} if has_eig.any() else {}),
        "table1_cases": int(with_table.sum()),
        "table1_max_abs_difference": float(det_diff.max()) if det_diff.size else math.nan,
        "table1_abs_difference_q99": float(np.percentile(det_diff, 99)) if det_diff.size else math.nan,
        "max_asymmetry": float(np.nanmax(flat["tmpl_asymmetry"][conv])) if conv.any() else math.nan,
        "by_phi_o_sign": by_sign,
        "paper": PAPER,
        "store": str(store) if store is not None else None,
    }
    if n_pass and (relaxed & ~passed).any():
        other = relaxed & np.isfinite(flat["err_cartesian"])
        o_eig = other & (flat["tmpl_converged"] > 0.5) & np.all(np.isfinite(eigs), axis=1)
        result["without_flight_set"] = {
            "fitted": int(other.sum()),
            "fit_error_cartesian_pct": _mean_sd(flat["err_cartesian"][other]),
            "fit_error_pitch_pct": _mean_sd(flat["err_pitch"][other]),
            "template_with_eigenvalues": int(o_eig.sum()),
            "share_all_abs_lambda_below_1.05": float(np.sum(o_eig & np.all(eigs < EIG_SHARE_LIMIT, axis=1))
                                                     / o_eig.sum()) if o_eig.any() else math.nan}
    result["notes"] = _notes(result)
    cols = ["passed", "passed_without_flight"] + [
        k for k in METRICS if k not in ("completed", "steady", "flight_at_maxima", "tripod_at_minimum", "passed",
                                        "passed_without_flight")]
    rows = []
    for i in range(n):
        row = {k: float(coords[k][i]) for k in names}
        row["outcome"] = outcome_names.get(int(sim_outcome[i]), str(sim_outcome[i]))
        row.update({k: bool(flat[k][i] > 0.5) for k in ("completed", "steady", "flight_at_maxima",
                                                          "tripod_at_minimum")})
        if relaxed[i]:
            row.update({k: flat[k][i] for k in cols})
        else:
            row.update({k: flat[k][i] for k in ("velocity_deviation", "angular_deviation", "n_maxima", "aerial_share",
                                                "aerial_phases", "aerial_offset", "max_leg_length_at_maxima")})
        rows.append(row)
    result["rows"] = rows
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        files = _figures(result, coords, flat, conv, model, out)
        result["files"] = files
        (out / "akh_clock_grid.json").write_text(json.dumps(_clean(result), indent=1))
        result["files"].append(str(out / "akh_clock_grid.json"))
    return result


def fit_set(passed, without_flight) -> tuple[np.ndarray, str]:
    """The runs whose fits the grid's statistics describe, and their name:
    AKH-clock's A1 set; where no run passes A1, the runs passing all of it
    but the aerial phases of A1.3."""
    passed = np.asarray(passed, bool)
    if passed.any():
        return passed, "runs passing A1 (AKH-clock Appendix A1)"
    return np.asarray(without_flight, bool), "runs passing A1 but for the aerial phases of A1.3 (none passes A1)"


def _quantiles(v) -> dict:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    return {f"q{q}": float(x) for q, x in zip((0, 10, 50, 90, 100), np.percentile(v, (0, 10, 50, 90, 100)))} \
        if v.size else {}


def _aerial_summary(flat) -> dict:
    """Where the completed runs are airborne (A1.3's diagnosis)."""
    done = flat["completed"] > 0.5
    late = done & ~(flat["flight_at_maxima"] > 0.5)
    return {"completed": int(done.sum()),
            "with_aerial_phases": int(np.sum(done & (flat["aerial_share"] > 0))),
            "airborne_at_both_apexes": int(np.sum(done & (flat["flight_at_maxima"] > 0.5))),
            "aerial_share_quantiles": _quantiles(flat["aerial_share"][done]),
            "aerial_phases_per_20_strides_quantiles": _quantiles(flat["aerial_phases"][done]),
            "apex_to_aerial_ms_quantiles_where_not_airborne": _quantiles(1e3 * flat["aerial_offset"][late]),
            "stance_leg_length_at_apex_sample_quantiles": _quantiles(flat["max_leg_length_at_maxima"][late])}


def _nanmax(v) -> float:
    v = np.asarray(v, float)
    return float(np.nanmax(v)) if np.any(np.isfinite(v)) else math.nan


def _notes(r: dict) -> list[str]:
    """Where and why these numbers differ from AKH-clock's, from the numbers themselves."""
    notes = ["the hexapod's 'fixed point' is its state at the end of the selected stance (rhex-slip's section "
             "is at liftoff); AKH-clock projects the stance's first point"]
    dev, tol = r["largest_deviations"], r["criteria_tolerances"]
    if r["passed"] > 2 * PAPER["stable_fraction"] * r["runs"] and dev["velocity_m_s"] < tol["velocity_m_s"] / 2:
        notes.append(
            f"{r['passed']} runs pass A1 against the paper's {PAPER['stable_fraction']:.0%}: every completed run is "
            f"steady well inside A1.2's tolerances (largest deviations {dev['velocity_m_s']:.3g} m/s and "
            f"{dev['angular_rad_s']:.3g} rad/s against {tol['velocity_m_s']:g} and {tol['angular_rad_s']:g}), so "
            "the paper's lower count comes from its runs (their start and SimSect's tuning, which it does not "
            "give), not from a threshold; see docs/akh_clock.md")
    a = r["aerial"]
    late = a["completed"] - a["airborne_at_both_apexes"]
    lag = a["apex_to_aerial_ms_quantiles_where_not_airborne"]
    if late and r["passed"] < PAPER["stable_fraction"] * r["runs"] / 2:
        notes.append(
            f"{r['passed']} runs pass A1 (paper: {PAPER['stable']}): {a['with_aerial_phases']} of the "
            f"{a['completed']} completed runs have aerial phases, but in {late} the stance tripod is still down at "
            f"an apex of the selected stride and the flight follows it (median {lag.get('q50', math.nan):.1f} ms "
            "later), so A1.3 fails there; see docs/akh_clock.md")
    if not r["passed"] and r["passed_without_flight"]:
        notes.append(f"the fits are made on the {r['passed_without_flight']} runs passing A1 but for its aerial "
                     "phases, which the paper does not have")
    share = r["share_all_abs_lambda_below_1.05"]
    if math.isfinite(share) and share < PAPER["share_all_abs_lambda_below_1.05"] / 2:
        q = r["template_max_abs_lambda_quantiles"].get("q50", math.nan)
        notes.append(f"the fitted templates are strongly unstable (median max |lambda| {q:.2f}; "
                     f"{100 * share:.1f} % with all |lambda| < 1.05, paper 92 %); their pitch terms are large "
                     "(docs/akh_clock.md measures how the eigenvalues fall with them)")
    weak = [k for k in ("theta", "zdot", "thetadot") if not r["fixed_point_correlation"][k] > 0.5]
    if weak:
        notes.append(f"the fixed-point correlation of {', '.join(weak)} is below the paper's 0.5: the template's "
                     f"pitch is fitted worst (pitch error {r['fit_error_pitch_pct'][0]:.0f} %), and its fixed "
                     "point's pitch follows the fit, not the hexapod")
    if r["asymmetric_fixed_points"]:
        notes.append(f"{r['asymmetric_fixed_points']} fitted fixed points are asymmetric: Table 1 (symmetric "
                     "orbits) is not compared there")
    return notes


def _figures(result, coords, flat, conv, model, out: Path) -> list[str]:
    plt = pyplot()
    files = []
    fitted = np.flatnonzero(conv)
    if fitted.size:
        # Fig. 3: the run whose Cartesian fitting error is the median of the fitted ones
        errs = flat["err_cartesian"][fitted]
        i = int(fitted[np.argsort(errs)[len(errs) // 2]])
        params = {k: float(coords[k][i]) for k in GRID_RANGES}
        tr = simulate(model, running_start()[0], "run", params, t_end=DURATION)
        r = analyse_run(tr, keep_series=True)
        if "series" in r:
            d, e = r["series"]["data"], r["series"]["errors"]
            fig, axes = plt.subplots(3, 2, figsize=(9, 8), sharex=True)
            dy = r["fit"]["dy"]
            series = (("y", d.y + dy, "m"), ("ydot", d.ydot, "m/s"), ("z", d.z, "m"), ("zdot", d.zdot, "m/s"),
                      ("theta", d.theta, "rad"), ("thetadot", d.thetadot, "rad/s"))
            for ax, (name, val, unit) in zip(axes.ravel(), series):
                ax.plot(d.t - d.t[0], val, "k.", ms=3, label="rhex (data)")
                ax.plot(d.t - d.t[0], e["template"][name], "r-", label="fitted rhex-slip")
                ax.set_ylabel(f"{name} [{unit}]")
            axes[0, 0].legend(fontsize=8)
            for ax in axes[-1]:
                ax.set_xlabel("t - t_stance [s]")
            fig.suptitle(f"AKH-clock Fig. 3 analogue: t_c={params['t_c']:.3f}, d_f={params['duty']:.2f}, "
                         f"phi_s={params['phi_s']:.2f}, phi_o={params['phi_o']:.2f}; "
                         f"errors {e['cartesian_pct']:.2f} % (Cartesian), {e['pitch_pct']:.1f} % (pitch)", fontsize=9)
            name = save(fig, out / "akh_clock_fig3.png", tight=True)
            files.append(name)
    for fig_name, keys, labels, rs in (
            ("akh_clock_fig4.png", ("z", "theta", "zdot", "thetadot"),
             ("z / eta0", "theta", "zdot / sqrt(g eta0)", "thetadot sqrt(eta0/g)"), result["fixed_point_correlation"]),
            ("akh_clock_fig5.png", ("apex_z", "apex_ydot"), ("apex height [m]", "apex forward speed [m/s]"),
             result["apex_correlation"])):
        fig, axes = plt.subplots(1, len(keys), figsize=(3.6 * len(keys), 3.6))
        for ax, k, lab in zip(np.atleast_1d(axes), keys, labels):
            a = flat[f"hex_{k}"][conv]
            b = flat[f"tmpl_{k}"][conv]
            ax.plot(a, b, "o", mfc="none", ms=4)
            if a.size:
                lo, hi = float(np.nanmin(np.r_[a, b])), float(np.nanmax(np.r_[a, b]))
                ax.plot([lo, hi], [lo, hi], "k-", lw=0.7)
            rr = rs.get(k.replace("apex_", ""), math.nan)
            ax.set_title(f"{lab}\nr = {rr:.3f}", fontsize=9)
            ax.set_xlabel("rhex (liftoff of the selected stance)" if "apex" not in k else "rhex")
            ax.set_ylabel("fitted rhex-slip fixed point")
        fig.suptitle(f"AKH-clock Fig. {4 if '4' in fig_name else 5} analogue ({int(conv.sum())} fitted runs)",
                     fontsize=10)
        files.append(save(fig, out / fig_name, tight=True))
    return files


def _aerial_line(a: dict) -> str:
    share = a["aerial_share_quantiles"]
    lag = a["apex_to_aerial_ms_quantiles_where_not_airborne"]
    line = (f"  aerial phases: {a['with_aerial_phases']} of {a['completed']} completed runs"
            + (f" (median {100 * share['q50']:.1f} % of the time)" if share else "")
            + f"; airborne at both apexes of the selected stride: {a['airborne_at_both_apexes']}")
    if lag:
        line += (f"; elsewhere the first aerial instant follows the apex by {lag['q50']:.2f} ms "
                 f"(10-90 %: {lag['q10']:.2f}-{lag['q90']:.2f})")
    return line


def format_grid(r: dict) -> str:
    """The grid's summary with the paper's numbers beside (``locomotor reproduce akh-clock-grid``)."""
    P = r["paper"]
    fc, fp = r["fit_error_cartesian_pct"], r["fit_error_pitch_pct"]
    lines = [
        f"AKH-clock sec. 3.2 on rhex: {r['runs']} runs ({r['grid_spacing_inferred']})",
        f"  every run starts from {r.get('start', 'a level drop at rest')}",
        f"  outcomes: {', '.join(f'{k}: {v}' for k, v in r['outcomes'].items())}",
        f"  criteria passed separately: {', '.join(f'{k}: {v}' for k, v in r['criteria_counts'].items())}",
        f"  A1 stable: {r['passed']} ({100 * r['passed_fraction']:.1f} %); paper {P['stable']} (29 %); "
        f"at 0.5x / 2x the A1.2 tolerances: {r['passed_at_tolerance_factor']['x0.5']['A1']} / "
        f"{r['passed_at_tolerance_factor']['x2']['A1']}",
        f"  A1 but for the aerial phases of A1.3: {r['passed_without_flight']} "
        f"({100 * r['passed_without_flight_fraction']:.1f} %; at 0.5x / 2x the tolerances "
        f"{r['passed_at_tolerance_factor']['x0.5']['without_flight']} / "
        f"{r['passed_at_tolerance_factor']['x2']['without_flight']})",
        _aerial_line(r["aerial"]),
        f"  fit set: {r['fit_set']}",
        f"  fitting errors ({r['fitted']} fits): Cartesian {fc[0]:.2f} +- {fc[1]:.2f} % (paper 3.82 +- 0.42), "
        f"pitch {fp[0]:.2f} +- {fp[1]:.2f} % (paper 93.65 +- 25.76)",
        f"  fitted template fixed points: {r['template_fixed_points']}, asymptotically stable "
        f"{r['template_asymptotically_stable']}, all |lambda| < 1.05: "
        f"{100 * r['share_all_abs_lambda_below_1.05']:.1f} % (paper 92 %)",
        "  fixed-point correlation hexapod vs template: "
        + ", ".join(f"{k} {v:.3f}" for k, v in r["fixed_point_correlation"].items()) + " (paper > 0.5 but z)",
        "  apex correlation: " + ", ".join(f"{k} {v:.3f}" for k, v in r["apex_correlation"].items())
        + " (paper > 0.85)",
        f"  |det DR| vs Table 1 on the {r['table1_cases']} symmetric fixed points: max difference "
        f"{r['table1_max_abs_difference']:.2e} (region pairs {r['region_pairs']}); "
        f"{r['asymmetric_fixed_points']} asymmetric (Table 1 does not apply; max asymmetry {r['max_asymmetry']:.2e})",
        "  template max |lambda| quantiles: " + ", ".join(
            f"{k} {v:.3g}" for k, v in r["template_max_abs_lambda_quantiles"].items()),
    ]
    if "without_flight_set" in r:
        w = r["without_flight_set"]
        lines.append(f"  all {w['fitted']} fits of runs passing A1 but for its aerial phases: Cartesian "
                     f"{w['fit_error_cartesian_pct'][0]:.2f} +- {w['fit_error_cartesian_pct'][1]:.2f} %, pitch "
                     f"{w['fit_error_pitch_pct'][0]:.2f} +- {w['fit_error_pitch_pct'][1]:.2f} %, all |lambda| < 1.05: "
                     f"{100 * w['share_all_abs_lambda_below_1.05']:.1f} %")
    for k, v in r["by_phi_o_sign"].items():
        lines.append(f"  {k}: {v['passed']} of {v['runs']} pass A1, {v['passed_without_flight']} but for flight; "
                     f"template stable {v['template_stable']}, "
                     f"all |lambda| < 1.05 {v['template_all_below_1.05']}")
    for note in r.get("notes", []):
        lines.append(f"  note: {note}")
    for f in r.get("files", []):
        lines.append(f"wrote {f}")
    return "\n".join(lines)
