r"""Garcia, Chatterjee, Ruina & Coleman's simplest walking model
(J. Biomech. Eng. 1998), as in Dilmac-thesis ch. 2, eq. 2.1-2.3.

A point-mass hip on two massless legs of length l with infinitesimal point
feet, walking down a slope gamma; time in units of sqrt(l/g).  theta is the
stance-leg angle from the slope normal, phi the angle between the legs:

.. math::

    \ddot{\theta} = \sin(\theta - \gamma) \qquad (2.1) \\
    \ddot{\phi} = \sin\phi\, (\dot{\theta}^2 - \cos(\theta - \gamma)) + \sin(\theta - \gamma) \qquad (2.2)

Heelstrike when phi = 2 theta (eq. 2.4); the legs swap and the transition
map (eq. 2.3) is:

.. math::

    \theta^+ = -\theta^-, \qquad \dot{\theta}^+ = \cos(2\theta^-)\, \dot{\theta}^-, \\
    \phi^+ = -2 \theta^-, \qquad \dot{\phi}^+ = \cos(2\theta^-)\, (1 - \cos(2\theta^-))\, \dot{\theta}^-

The condition phi = 2 theta also holds when the legs pass each other near
mid-stance (scuffing); like Garcia et al. that crossing is ignored.  After
heelstrike phi - 2 theta grows from zero, turns negative when the swing leg
passes the stance leg and comes back up through zero at the next heelstrike:
the heelstrike is the crossing with phi - 2 theta *increasing* (direction
+1), past mid-stance (theta < 0).  On the short-period gait the scuffing
crossing itself happens past mid-stance (theta about -0.05, phi - 2 theta
decreasing), so the direction, not the sign of theta, is what tells the two
apart.  The walker falls when the hip reaches the ground (|theta| = pi/2).
"""
from __future__ import annotations

import math

from ..drawing import Circle, Ground, Line
from ..model import Event, Mode, Model, ModelError, Param, Section


def walker_flow(t, x, p, dx):
    theta, theta_dot, phi = x.theta, x.theta_dot, x.phi
    gamma = p.gamma
    dx.theta = theta_dot
    dx.theta_dot = math.sin(theta - gamma)
    dx.phi = x.phi_dot
    dx.phi_dot = math.sin(phi) * (theta_dot * theta_dot - math.cos(theta - gamma)) + math.sin(theta - gamma)


def walker_heelstrike_gap(x, xe, tau, p):
    return x.phi - 2.0 * x.theta


def walker_past_midstance(x, xe, tau, p):
    return x.theta < 0.0


def walker_swap_legs(x, p, xn):
    c = math.cos(2.0 * x.theta)
    xn.theta = -x.theta
    xn.theta_dot = c * x.theta_dot
    xn.phi = -2.0 * x.theta
    xn.phi_dot = c * (1.0 - c) * x.theta_dot


def walker_hip_height(x, xe, tau, p):
    return math.cos(x.theta)


def walker_after_heelstrike(z, p, s, x):
    x.theta = z[0]
    x.theta_dot = z[1]
    x.phi = 2.0 * z[0]
    x.phi_dot = (1.0 - math.cos(2.0 * z[0])) * z[1]


def walker_reduce(x, p, s, z):
    z[0] = x.theta
    z[1] = x.theta_dot


def _check(z, params, fixed):
    if not 0.0 < z["theta"] < math.pi / 2:
        raise ModelError(f"theta = {z['theta']!r} rad is out of range; allowed: (0, pi/2) just after heelstrike")


STATES = ("theta", "theta_dot", "phi", "phi_dot")


def walker_step_lengths(events) -> float:
    """How far along the slope the stance foot has moved: each heelstrike
    at theta- puts the new foot 2 sin(-theta-) ahead (the legs' isosceles
    triangle)."""
    return sum(-2.0 * math.sin(dict(zip(STATES, e.x_before))["theta"]) for e in events if e.name == "heelstrike")


def walker_drawing(mode, x, p):
    """The slope (downhill in +x), the stance foot at the contact point
    (advanced by each heelstrike), both legs of length 1 to the hip; theta
    from the slope normal, the swing leg at theta - phi."""
    g = p.gamma
    down, normal = (math.cos(g), -math.sin(g)), (math.sin(g), math.cos(g))

    def world(s, n):
        return (s * down[0] + n * normal[0], s * down[1] + n * normal[1])

    s0 = walker_step_lengths(x.events)
    foot = world(s0, 0.0)
    hip = world(s0 - math.sin(x.theta), math.cos(x.theta))
    swing = world(s0 - math.sin(x.theta) + math.sin(x.theta - x.phi),
                  math.cos(x.theta) - math.cos(x.theta - x.phi))
    # each physical leg keeps its colour as the legs swap roles at heelstrike
    colors = ("#333333", "#b5523b")[:: 1 - 2 * (sum(e.name == "heelstrike" for e in x.events) % 2)]
    return [Ground(slope=-g),
            Line([foot, hip], color=colors[0], width=2.5),
            Line([hip, swing], color=colors[1], width=2.5),
            Circle(hip, 0.06, color="#1f3b73", fill="#4a78c2")]


def simplest_walker() -> Model:
    mode = Mode(
        "stance",
        STATES,
        walker_flow,
        events=(
            Event("heelstrike", walker_heelstrike_gap, +1, target="stance", reset=walker_swap_legs,
                  when=walker_past_midstance, doc="phi = 2 theta, phi - 2 theta increasing, past mid-stance (eq. 2.4)"),
            Event("hip-down", walker_hip_height, -1, terminal="the hip reached the ground"),
        ),
    )
    return Model(
        name="simplest-walker",
        params=(Param("gamma", 0.009, "rad", -0.5, 0.5, doc="slope (downhill positive)"),),
        modes=(mode,),
        sections=(
            Section("heelstrike", "stance", "heelstrike", ("theta", "theta_dot"),
                    walker_after_heelstrike, walker_reduce, check=_check,
                    doc="just after heelstrike; phi = 2 theta and phi' follow from eq. 2.3"),
        ),
        initial_mode="stance",
        # Garcia et al.'s stable (long-period) gait at gamma = 0.009
        x0={"theta": 0.200310900544287, "theta_dot": -0.199832473004977,
            "phi": 0.400621801088574, "phi_dot": -0.015822999948318},
        doc=__doc__,
        drawing=walker_drawing,
    )
