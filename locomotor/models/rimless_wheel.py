r"""The rimless wheel (McGeer 1990; Coleman, Chatterjee & Ruina 1997): n
massless spokes of length l around a hub of mass m with radius of gyration r
about it, rolling down a slope gamma.

theta is the angle of the stance spoke from the vertical (downhill
positive), alpha = pi/n half the angle between spokes.  Stance is an
inverted pendulum about the foot:

.. math::

    (l^2 + r^2)\, \ddot{\theta} = g\, l \sin\theta

The next spoke strikes the slope at theta = gamma + alpha; angular momentum
about the new foot is conserved in the plastic impact:

.. math::

    \theta^+ = \theta^- - 2 \alpha, \qquad \dot{\theta}^+ = \mu\, \dot{\theta}^-, \\
    \mu = \frac{r^2 + l^2 \cos 2\alpha}{r^2 + l^2}

If theta' reaches zero before the impact the wheel stops (it rocks back).
"""
from __future__ import annotations

import math

from ..drawing import Circle, Ground, Line
from ..model import Event, Mode, Model, ModelError, Param, Section

N, GAMMA, L, G, R = 0, 1, 2, 3, 4


def wheel_flow(t, x, p, dx):
    dx.theta = x.omega
    dx.omega = p.g * p.l / (p.l * p.l + p.r * p.r) * math.sin(x.theta)


def wheel_next_spoke(x, xe, tau, p):
    return x.theta - (p.gamma + math.pi / p.n)


def wheel_impact(x, p, xn):
    alpha = math.pi / p.n
    l2, r2 = p.l * p.l, p.r * p.r
    xn.theta = x.theta - 2.0 * alpha
    xn.omega = x.omega * (r2 + l2 * math.cos(2.0 * alpha)) / (r2 + l2)


def wheel_rate(x, xe, tau, p):
    return x.omega


def wheel_after_impact(z, p, s, x):
    x.theta = p.gamma - math.pi / p.n
    x.omega = z[0]


def wheel_reduce(x, p, s, z):
    z[0] = x.omega


def _check(z, params, fixed):
    if not z["omega"] > 0:
        raise ModelError(f"omega = {z['omega']!r} rad/s is out of range; allowed: (0, inf) (rolling downhill)")


def impact_ratio(params: dict) -> float:
    alpha = math.pi / params["n"]
    l2, r2 = params["l"] ** 2, params["r"] ** 2
    return (r2 + l2 * math.cos(2 * alpha)) / (r2 + l2)


def closed_form_fixed_point(params: dict) -> tuple[float, float]:
    """(omega+ just after impact, eigenvalue) of the steady rolling gait.

    Energy from theta+ = gamma - alpha to theta- = gamma + alpha gives
    omega-^2 = omega+^2 + 4 c sin(alpha) sin(gamma), c = g l / (l^2 + r^2);
    with omega+ = mu omega-, the fixed point is omega+ = mu sqrt(4 c sin(alpha)
    sin(gamma) / (1 - mu^2)) and d omega+'/d omega+ = mu omega+/omega- = mu^2.
    """
    alpha = math.pi / params["n"]
    c = params["g"] * params["l"] / (params["l"] ** 2 + params["r"] ** 2)
    mu = impact_ratio(params)
    omega_minus = math.sqrt(4 * c * math.sin(alpha) * math.sin(params["gamma"]) / (1 - mu * mu))
    return mu * omega_minus, mu * mu


def wheel_drawing(mode, x, p):
    """The slope (downhill in +x), the stance spoke's foot at the contact
    point (each impact moves it 2 l sin(alpha) down the slope), the hub at
    l (sin theta, cos theta) from it and the other spokes every 2 alpha."""
    n = max(2, int(round(p.n)))
    alpha = math.pi / p.n
    s0 = 2.0 * p.l * math.sin(alpha) * sum(1 for e in x.events if e.name == "impact")
    foot = (s0 * math.cos(p.gamma), -s0 * math.sin(p.gamma))
    hub = (foot[0] + p.l * math.sin(x.theta), foot[1] + p.l * math.cos(x.theta))
    shapes = [Ground(slope=-p.gamma)]
    for k in range(n):
        a = x.theta - 2.0 * alpha * k
        shapes.append(Line([hub, (hub[0] - p.l * math.sin(a), hub[1] - p.l * math.cos(a))],
                           color="#333333" if k else "#b5523b", width=2.0))
    shapes.append(Circle(hub, 0.08 * p.l, color="#1f3b73", fill="#4a78c2"))
    return shapes


def rimless_wheel() -> Model:
    mode = Mode(
        "stance",
        ("theta", "omega"),
        wheel_flow,
        events=(
            Event("impact", wheel_next_spoke, +1, target="stance", reset=wheel_impact,
                  doc="theta = gamma + alpha: the next spoke strikes"),
            Event("stop", wheel_rate, -1, terminal="the wheel stopped and rocks back"),
        ),
    )
    return Model(
        name="rimless-wheel",
        params=(
            Param("n", 8.0, "spokes", 2.0, doc="number of spokes (alpha = pi/n)"),
            Param("gamma", 0.08, "rad", 0.0, math.pi / 2, doc="slope"),
            Param("l", 1.0, "m", 0.0, doc="spoke length"),
            Param("g", 9.81, "m/s^2", 0.0, doc="gravity"),
            Param("r", 0.0, "m", 0.0, closed="low", doc="radius of gyration about the hub (0: point mass)"),
        ),
        modes=(mode,),
        sections=(Section("impact", "stance", "impact", ("omega",), wheel_after_impact, wheel_reduce,
                          check=_check, doc="just after an impact"),),
        initial_mode="stance",
        x0={"theta": 0.08 - math.pi / 8, "omega": 1.0},
        doc=__doc__,
        drawing=wheel_drawing,
    )
