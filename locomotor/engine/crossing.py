"""The crossing rule, in one place (Drake keeps its witness rule in one
function): when a threshold h(t) fires within a sub-interval [t_a, t_b] of
a step, given its values and time derivatives (rates) at both ends.

Both the engine (kernel.py) and the threshold scans generated into each
model's module (specialised.py) import these functions, so every scan makes
the same decision.

The rule
--------
* **Half-open interval** (t_a, t_b]: direction +1 fires when h goes from
  < 0 to >= 0, -1 from > 0 to <= 0, 0 either way.  A threshold exactly zero
  at t_a does not fire, so a guard that is zero right after its own
  transition does not fire again.
* **Zero start, tangent departure**: the one exception.  A threshold that is
  zero when its mode is entered, with zero rate, and that then moves to the
  side its crossing leads to (a ball with restitution 0 left at rest on the
  floor under gravity), fires at once: the state sits on the boundary and
  the flow takes it out without crossing, so the event's condition holds
  from the start.  A departure with a nonzero rate (a walker's heelstrike
  guard right after the leg swap) is the ordinary half-open case.
* **No crossing between samples is missed** by looking only at the signs of
  the samples: over each sub-interval h is modelled by the cubic Hermite
  interpolant of its values and rates (at a step's ends the rate along the
  flow itself, inside the step central differences of the neighbouring
  samples), and every turn of that cubic towards zero inside the
  sub-interval is examined on the integrator's dense output (or closed
  form): the threshold there decides at once if it stays on its side by
  more than TURN_MARGIN times the cubic's own error (:func:`turn_is_clear`;
  the body height at a SLIP's mid-stance, far above the ground); otherwise
  the step is searched and the turn refined to the true extremum.  The
  model is exact for a threshold that is quadratic in time along the flow
  (a height in ballistic flight, however long the step); otherwise its
  error over a sub-interval of length dt is of order dt^4 max|h^(4)|, and a
  crossing is missed only if its excursion beyond zero is below that *and*
  the cubic shows no turn there.
  ``event_samples`` sets how many sub-intervals a step has: it shrinks dt,
  and so the bound, by its fourth power; it is no longer the safety net.
"""
import math

from numba import njit

# a rate is a forward difference along the flow over this fraction of the
# step: small against any sub-interval, large against round-off
RATE_STEP = 2.0 ** -24
# a zero-start departure is tangent when its initial rate moves the
# threshold by less than this fraction of its change over the sub-interval
TANGENT = 1e-5
# a turn of the cubic towards zero is clear when the threshold at the turn,
# on the dense output, stays on its side by more than this many times the
# cubic's own error there; otherwise the true extremum is searched
TURN_MARGIN = 4.0

# what the rule says of a sub-interval (rule)
CLEAR = 0      # no crossing
SUSPECT = 1    # it may hold one: search it on the dense output
TURN = 2       # only a turn of the cubic towards zero may hide one: the
               # threshold there, on the dense output, decides (turn_is_clear)


@njit(cache=True, _nrt=False, inline="always")
def crosses(ga, gb, direction):
    """The half-open rule on (t_a, t_b]: a threshold zero at t_a does not fire."""
    if direction >= 0 and ga < 0.0 and gb >= 0.0:
        return True
    if direction <= 0 and ga > 0.0 and gb <= 0.0:
        return True
    return False


@njit(cache=True, _nrt=False, inline="always")
def zero_start_fires(ga, da, gb, dt, direction):
    """A threshold zero at mode entry that leaves tangentially (zero rate)
    towards the side its crossing leads to."""
    if ga != 0.0 or direction == 0:
        return False
    if abs(da) * dt > TANGENT * abs(gb):
        return False
    return gb < 0.0 if direction < 0 else gb > 0.0


@njit(cache=True, _nrt=False, inline="always")
def cubic(ga, da, gb, db, dt, s):
    """The cubic Hermite model of h at s in [0, 1] of the sub-interval."""
    s2 = s * s
    s3 = s2 * s
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * ga + (s3 - 2.0 * s2 + s) * dt * da
            + (3.0 * s2 - 2.0 * s3) * gb + (s3 - s2) * dt * db)


@njit(cache=True, _nrt=False, inline="always")
def critical_points(ga, da, gb, db, dt):
    """(count, s1, s2): where the cubic's derivative vanishes inside (0, 1),
    in increasing order."""
    a2 = 6.0 * (ga - gb) + 3.0 * dt * (da + db)
    a1 = 6.0 * (gb - ga) - dt * (4.0 * da + 2.0 * db)
    a0 = dt * da
    r1 = -1.0
    r2 = -1.0
    scale = abs(a2) + abs(a1) + abs(a0)
    if scale == 0.0 or not math.isfinite(scale):
        return 0, 0.0, 0.0
    if abs(a2) <= 1e-14 * scale:
        if a1 != 0.0:
            r1 = -a0 / a1
    else:
        disc = a1 * a1 - 4.0 * a2 * a0
        if disc < 0.0:
            return 0, 0.0, 0.0
        q = -0.5 * (a1 + math.copysign(math.sqrt(disc), a1))
        if q != 0.0:
            r1 = q / a2
            r2 = a0 / q
        else:
            r1 = 0.0
    if r2 < r1:
        r1, r2 = r2, r1
    n = 0
    s1 = 0.0
    s2 = 0.0
    for r in (r1, r2):
        if 0.0 < r < 1.0:
            if n == 0:
                s1 = r
            else:
                s2 = r
            n += 1
    return n, s1, s2


@njit(cache=True, _nrt=False, inline="always")
def curvature(ga, da, gb, db, dt, s):
    """The cubic's second derivative (in s) at s."""
    return ((12.0 * s - 6.0) * ga + (6.0 * s - 4.0) * dt * da + (6.0 - 12.0 * s) * gb
            + (6.0 * s - 2.0) * dt * db)


@njit(cache=True, _nrt=False, inline="always")
def side(ga, gb):
    """+1 or -1 if neither end is beyond zero from the other (one may be
    zero), 0 if the ends lie on opposite sides."""
    if ga >= 0.0 and gb >= 0.0:
        return 1.0 if ga > 0.0 or gb > 0.0 else 0.0
    if ga <= 0.0 and gb <= 0.0:
        return -1.0
    return 0.0


@njit(cache=True, _nrt=False, inline="always")
def monotone(ga, da, gb, db, dt):
    """True if the cubic is strictly monotone on the sub-interval because
    its derivative's Bernstein coefficients, G'(0), 3 (G(1) - G(0)) - G'(0)
    - G'(1) and G'(1), share one strict sign (the derivative lies in their
    convex hull).  Sufficient, not necessary; it is most sub-intervals of
    most steps, and takes no division."""
    c0 = dt * da
    c2 = dt * db
    cm = 3.0 * (gb - ga) - (c0 + c2)
    return (c0 > 0.0 and cm > 0.0 and c2 > 0.0) or (c0 < 0.0 and cm < 0.0 and c2 < 0.0)


@njit(cache=True, _nrt=False, inline="always")
def may_hide_crossings(ga, da, gb, db, dt):
    """Whether the cubic's turns may hide crossings that its ends do not
    show.  With the ends on opposite sides only a cubic with three roots
    can; otherwise any turn towards zero can (a minimum of |h| inside),
    however deep the cubic places it: the cheap look samples a cruder
    interpolant than the dense output, and the engine examines such a turn
    on the dense output (:func:`turn_is_clear`, kernel._crossings_in).  A
    monotone cubic has no turn (the test of every sub-interval, inlined);
    the rest are decided by :func:`turns_may_hide`."""
    if monotone(ga, da, gb, db, dt):
        return False
    return turns_may_hide(ga, da, gb, db, dt) != CLEAR


@njit(cache=True, _nrt=False, inline="always")
def _turn_toward_zero_among(ga, da, gb, db, dt, sgn, n, s1, s2):
    """Which of the cubic's n critical points s1, s2 turns it towards zero
    on the side sgn (its curvature pointing away from zero), or -1.0."""
    for c in range(n):
        s = s1 if c == 0 else s2
        if sgn * curvature(ga, da, gb, db, dt, s) > 0.0:
            return s
    return -1.0


@njit(cache=True, _nrt=False)
def turns_may_hide(ga, da, gb, db, dt):
    """:func:`may_hide_crossings` for a cubic that may turn: CLEAR, SUSPECT
    (ends on opposite sides, three roots) or TURN (a turn towards zero).
    The signs of its derivative at the ends and at its vertex decide most
    cases without a square root."""
    sgn = side(ga, gb)
    a2 = 6.0 * (ga - gb) + 3.0 * dt * (da + db)
    a1 = 6.0 * (gb - ga) - dt * (4.0 * da + 2.0 * db)
    d0 = dt * da                  # G'(0)
    d1 = a2 + a1 + d0             # G'(1)
    if sgn != 0.0 and sgn * d0 >= 0.0 and sgn * d1 < 0.0:
        return CLEAR              # one turn, a maximum of |G|
    if not (sgn != 0.0 and sgn * d0 <= 0.0 and sgn * d1 > 0.0):
        # G' has one sign at both ends: two turns or none
        if a2 == 0.0:
            return CLEAR
        s = -a1 / (2.0 * a2)
        if not 0.0 < s < 1.0 or not (d0 - a1 * a1 / (4.0 * a2)) * d0 < 0.0:
            return CLEAR
    n, s1, s2 = critical_points(ga, da, gb, db, dt)
    if sgn == 0.0:
        if n < 2:
            return CLEAR
        g1 = cubic(ga, da, gb, db, dt, s1)
        g2 = cubic(ga, da, gb, db, dt, s2)
        if (g1 > 0.0) == (gb > 0.0) and (g2 > 0.0) == (ga > 0.0) and g1 != 0.0 and g2 != 0.0:
            return SUSPECT
        return CLEAR
    return TURN if _turn_toward_zero_among(ga, da, gb, db, dt, sgn, n, s1, s2) >= 0.0 else CLEAR


# not inlined at numba's level: the models' scans call it at every sample
# and numba's inlining doubled their compile time; LLVM inlines it anyway
# (the same instructions per stride)
@njit(cache=True, _nrt=False)
def rule(ga, da, gb, db, dt, direction, zero_start):
    """CLEAR, SUSPECT (a sign change by the half-open rule, a firing zero
    start, or a cubic with three roots between ends on opposite sides) or
    TURN (only a turn of the cubic towards zero may hide crossings)."""
    if crosses(ga, gb, direction):
        return SUSPECT
    if zero_start and zero_start_fires(ga, da, gb, dt, direction):
        return SUSPECT
    if monotone(ga, da, gb, db, dt):
        return CLEAR
    return turns_may_hide(ga, da, gb, db, dt)


@njit(cache=True, _nrt=False)
def turn_toward_zero(ga, da, gb, db, dt):
    """Where (s in (0, 1)) the cubic of a sub-interval whose ends lie on one
    side of zero turns towards zero (a minimum of |G|; a cubic has at most
    one), or -1.0."""
    n, s1, s2 = critical_points(ga, da, gb, db, dt)
    return _turn_toward_zero_among(ga, da, gb, db, dt, side(ga, gb), n, s1, s2)


@njit(cache=True, _nrt=False, inline="always")
def turn_is_clear(g_dense, g_model, sign):
    """A turn of the cubic towards zero, on the side ``sign`` (+1 / -1) of
    zero, hides no crossing when the threshold there on the dense output
    (``g_dense``) stays on that side by more than TURN_MARGIN times the
    cubic's own error (|g_dense - g_model|)."""
    return sign * g_dense > TURN_MARGIN * abs(g_dense - g_model)
