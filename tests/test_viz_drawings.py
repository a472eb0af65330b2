"""Every model's drawing has the geometry its equations say: feet on the
ground where the model pins them, legs of the lengths and at the angles of
the state, and a drawing that stays put across a touchdown (the flight leg
lands exactly where the stance foot is pinned)."""
import math

import numpy as np
import pytest

import locomotor as lm
from locomotor.models import get_model, model_names
from locomotor.viz import Circle, Ground, Line, Polygon, Spring, draw_state
from locomotor.viz.frames import StateView
from locomotor.drawing import point3

BODY = "#1f3b73"


def shapes_of(shapes, kind):
    return [s for s in shapes if isinstance(s, kind)]


def dist(a, b):
    return math.dist(point3(a), point3(b))


def above_ground(ground: Ground, pt) -> float:
    """Signed distance of an (x, z) point from the ground line."""
    x, z = pt[0], pt[-1]
    return (z - ground.offset - x * math.tan(ground.slope)) * math.cos(ground.slope)


def stance_state(name, mode, crossings=2, **kw):
    """A state of ``mode`` half-way through its first visit in a short run
    (resampled from the dense output)."""
    traj = lm.simulate(name, section=kw.pop("section", None), crossings=crossings, **kw)
    enter = next(e for e in traj.events if e.to_mode == mode and e.from_mode != mode)
    leave = next(e for e in traj.events if e.t > enter.t and e.from_mode == mode and e.to_mode != mode)
    xs, modes = traj.sample([(enter.t + leave.t) / 2])
    assert traj.mode_names[modes[0]] == mode
    return traj, xs[0, : traj.model.mode(mode).dim]


def test_every_registered_model_declares_a_drawing():
    for name in model_names():
        m = get_model(name)
        assert m.drawing is not None, name
        mode = m.initial_mode or m.modes[0].name
        shapes = draw_state(m, mode, m.state_vector(mode, m.x0), m.param_vector())
        assert shapes and all(isinstance(s, (Line, Spring, Circle, Polygon, Ground)) for s in shapes)
        assert all(isinstance(s.to_json()["kind"], str) for s in shapes)


def test_slip_flight_leg_at_the_touchdown_angle_and_stance_foot_on_the_ground():
    m, p = get_model("slip"), get_model("slip").param_vector({"alpha": 62.0})
    x = {"x": 0.3, "y": 1.1, "vx": 5.0, "vy": -1.0}
    leg = shapes_of(draw_state(m, "flight", x, p), Spring)[0]
    hip, foot = np.array(leg.end), np.array(leg.start)
    np.testing.assert_allclose(hip, (0.3, 1.1))
    np.testing.assert_allclose(foot - hip, (math.cos(math.radians(62)), -math.sin(math.radians(62))), atol=1e-12)
    traj, xs = stance_state("slip", "stance", section="apex")
    shapes = draw_state(m, "stance", xs, traj.params)
    leg, ground = shapes_of(shapes, Spring)[0], shapes_of(shapes, Ground)[0]
    assert leg.start == (xs[4], 0.0) and above_ground(ground, leg.start) == 0.0
    assert leg.length == pytest.approx(math.hypot(xs[0] - xs[4], xs[1]), rel=1e-12)
    assert leg.length < 0.99 * 1.0      # compressed mid-stance


def test_slip_retraction_leg_swings_with_the_time_since_the_apex():
    m = get_model("slip-retraction")
    p = m.param_vector()
    x = [0.0, 1.0, 5.0, -0.3]      # 0.3 / g s past the apex
    entry = StateView(m.mode("flight").states, [0.0, 1.0, 5.0, 0.0])
    view = StateView(m.mode("flight").states, x, time_in_mode=0.3 / p.g, entry=entry)
    leg = shapes_of(draw_state(m, "flight", view, p), Spring)[0]
    phi = p.alpha_A + p.omega * 0.3 / p.g
    np.testing.assert_allclose(np.subtract(leg.end, leg.start), (math.sin(phi), math.cos(phi)), atol=1e-12)


def test_walker_stance_foot_at_the_contact_point_and_legs_of_unit_length():
    m = get_model("simplest-walker")
    p = m.param_vector({"gamma": 0.1})
    x = {"theta": 0.15, "theta_dot": -0.2, "phi": 0.5, "phi_dot": 0.1}
    shapes = draw_state(m, "stance", x, p)
    ground = shapes_of(shapes, Ground)[0]
    stance, swing = shapes_of(shapes, Line)
    assert ground.slope == -0.1
    assert stance.points[0] == pytest.approx((0.0, 0.0), abs=1e-15)
    assert dist(*stance.points) == pytest.approx(1.0) and dist(*swing.points) == pytest.approx(1.0)
    hip = stance.points[1]
    assert above_ground(ground, hip) == pytest.approx(math.cos(0.15))
    # the angle between the legs is phi
    u = np.subtract(stance.points[0], hip)
    v = np.subtract(swing.points[1], hip)
    assert math.acos(u @ v) == pytest.approx(0.5)


def test_walker_contact_point_advances_by_each_step_along_the_slope():
    traj = lm.simulate("simplest-walker", section="heelstrike", crossings=3)
    anim = lm.viz.frames(traj, fps=10)
    ground = shapes_of(anim.scenes[-1], Ground)[0]
    foot = shapes_of(anim.scenes[-1], Line)[0].points[0]
    steps = [-2 * math.sin(e.x_before[0]) for e in traj.events
             if e.name == "heelstrike" and e.t <= anim.times[-1]]
    assert len(steps) == 2
    assert above_ground(ground, foot) == pytest.approx(0.0, abs=1e-12)
    assert math.hypot(*foot) == pytest.approx(sum(steps), rel=1e-12)


def test_compass_gait_hip_a_leg_length_from_both_feet_and_the_stance_foot_at_toe():
    m = get_model("compass-gait")
    p = m.param_vector()
    x = {"stance": 0.2, "swing": -0.3, "stance_dot": -1.0, "swing_dot": 0.5, "toe": 0.7}
    shapes = draw_state(m, "stance", x, p)
    ground = shapes_of(shapes, Ground)[0]
    stance, swing = shapes_of(shapes, Line)
    l = p.a + p.b
    assert dist(*stance.points) == pytest.approx(l) and dist(*swing.points) == pytest.approx(l)
    assert above_ground(ground, stance.points[0]) == pytest.approx(0.0, abs=1e-15)
    assert math.hypot(*stance.points[0]) == pytest.approx(0.7)
    hip = np.array(stance.points[1])
    np.testing.assert_allclose(hip - stance.points[0], l * np.array([math.sin(0.2), math.cos(0.2)]))
    masses = [c for c in shapes_of(shapes, Circle) if c.fill != "#4a78c2"]
    assert dist(masses[0].center, stance.points[0]) == pytest.approx(p.a)


def test_rimless_wheel_spokes_of_length_l_and_the_stance_spoke_on_the_slope():
    m = get_model("rimless-wheel")
    p = m.param_vector({"n": 6, "l": 0.8})
    shapes = draw_state(m, "stance", {"theta": 0.1, "omega": 1.0}, p)
    ground, spokes = shapes_of(shapes, Ground)[0], shapes_of(shapes, Line)
    assert len(spokes) == 6 and all(dist(*s.points) == pytest.approx(0.8) for s in spokes)
    assert above_ground(ground, spokes[0].points[1]) == pytest.approx(0.0, abs=1e-15)
    # the next spoke ahead strikes the slope when theta = gamma + pi/n
    shapes = draw_state(m, "stance", {"theta": p.gamma + math.pi / 6, "omega": 1.0}, p)
    assert min(above_ground(ground, s.points[1]) for s in shapes_of(shapes, Line)[1:]) == pytest.approx(0, abs=1e-12)


def test_slip_motor_and_bslip_legs_at_rest_length_along_their_angles_in_flight():
    m = get_model("slip-motor")
    p = m.param_vector()
    x = dict(zip(m.mode("flight").states, (0.0, 0.6, 1.0, 0.0, math.radians(97), 0.0, 0.0, 0.0)))
    leg = shapes_of(draw_state(m, "flight", x, p), Spring)[0]
    np.testing.assert_allclose(np.subtract(leg.end, leg.start), p.l0 * np.array(
        [math.cos(math.radians(97)), math.sin(math.radians(97))]), atol=1e-15)
    b = get_model("bslip")
    bp = b.param_vector()
    states = b.mode("right_flight").states
    x = dict(zip(states, [0.0] * len(states)), y=0.7, th_r=1.2, th_l=2.5)
    right, left = shapes_of(draw_state(b, "right_flight", x, bp), Spring)
    for leg, th in ((right, 1.2), (left, 2.5)):
        np.testing.assert_allclose(np.subtract(leg.end, leg.start), bp.l0 * np.array([math.cos(th), math.sin(th)]),
                                   atol=1e-15)
    traj, xs = stance_state("bslip", "right_stance", crossings=1)
    right = shapes_of(draw_state(b, "right_stance", xs, traj.params), Spring)[0]
    assert right.start == (xs[4], 0.0) and right.length == pytest.approx(math.hypot(xs[0] - xs[4], xs[1]))


def test_bar_robot_bar_of_length_d_at_alpha_with_legs_from_its_ends():
    m = get_model("bar-robot")
    p = m.param_vector()
    x = dict(zip(m.mode("flight").states, (0.0, 8.0, 0.3, 0.0, 0.0, 0.0, math.pi / 4, math.pi)))
    shapes = draw_state(m, "flight", x, p)
    bar = next(s for s in shapes_of(shapes, Line) if s.color == BODY)
    (rx, rz), (fx, fz) = bar.points
    assert math.hypot(fx - rx, fz - rz) == pytest.approx(p.d)
    assert math.atan2(fz - rz, fx - rx) == pytest.approx(0.3)
    front, rear = shapes_of(shapes, Spring)
    assert front.end == bar.points[1] and rear.end == bar.points[0]
    assert front.length == pytest.approx(p.l0) and rear.length == pytest.approx(p.l0)
    np.testing.assert_allclose(np.subtract(rear.end, rear.start),
                               p.l0 * np.array([math.cos(0.3 + math.pi / 4), math.sin(0.3 + math.pi / 4)]))


def test_akh_slip_and_pitch_stance_mass_at_zeta_psi_from_the_foot():
    m = get_model("slip-akh", policy="fixed")
    p = m.param_vector()
    x = {"zeta": 0.9, "psi": 0.2, "zetadot": 0.0, "psidot": -1.0}
    shapes = draw_state(m, "stance", x, p)
    leg = shapes_of(shapes, Spring)[0]
    np.testing.assert_allclose(np.subtract(leg.end, leg.start), 0.9 * np.array([math.sin(0.2), math.cos(0.2)]))
    flight = {"y": 0.1, "z": 1.2, "ydot": 1.0, "zdot": 0.0}
    leg = shapes_of(draw_state(m, "flight", flight, p), Spring)[0]
    phi = 2 * math.pi - p.beta
    np.testing.assert_allclose(np.subtract(leg.end, leg.start), (math.sin(phi), math.cos(phi)), atol=1e-15)
    pm = get_model("slip-pitch")
    pp = pm.param_vector({"d": 0.2})
    x = dict(zip(pm.mode("stance").states, (0.9, 0.1, 0.3, 0.0, 0.0, 0.0)))
    shapes = draw_state(pm, "stance", x, pp)
    body = shapes_of(shapes, Polygon)[0]
    com = next(c for c in shapes_of(shapes, Circle) if c.fill == "#4a78c2").center
    leg = shapes_of(shapes, Spring)[0]
    np.testing.assert_allclose(com, (0.9 * math.sin(0.1), 0.9 * math.cos(0.1)))
    np.testing.assert_allclose(np.subtract(leg.end, com), 0.2 * np.array([-math.sin(0.3), math.cos(0.3)]))
    # the spring length is AKH-factored eq. 6's eta
    assert leg.length == pytest.approx(math.sqrt(0.04 + 0.81 + 2 * 0.2 * 0.9 * math.cos(0.4)))
    long_side = np.subtract(body.points[1], body.points[0])
    assert math.hypot(*long_side) == pytest.approx(math.sqrt(12 * pp.J))
    assert math.atan2(long_side[1], long_side[0]) == pytest.approx(0.3)


def test_lls_leg_from_the_centre_of_pressure_has_the_models_spring_length():
    m = get_model("lls")
    p = m.param_vector()
    x = m.state_vector("left", m.x0)
    zeta, psi, theta = x[:3]
    shapes = draw_state(m, "left", x, p)
    leg = shapes_of(shapes, Spring)[0]
    eta = math.sqrt(zeta ** 2 + p.d ** 2 + 2 * p.d * zeta * math.cos(psi - theta))
    assert leg.length == pytest.approx(eta, rel=1e-12)
    assert leg.end == (0.0, 0.0, 0.0)
    com = next(c for c in shapes_of(shapes, Circle) if c.fill == "#4a78c2").center
    np.testing.assert_allclose(np.subtract(leg.start, com), (p.d * math.cos(theta), p.d * math.sin(theta), 0.0),
                               atol=1e-15)


def test_rhex_toes_on_the_ground_in_stance_and_at_the_models_toe_height_in_flight():
    from locomotor.models.rhex import rhex_flight_length, rhex_flight_toe_z, rhex_leg_length, rhex_rotation

    m = get_model("rhex")
    traj = lm.simulate("rhex", t_end=0.35)
    x = m.mode("run").named(traj.x_final)
    p = m.as_param_vector(traj.params)
    assert 0 < x.c.sum() < 6       # some legs down, some in the air
    springs = shapes_of(draw_state(m, "run", x, p), Spring)
    R = rhex_rotation(x)
    for i, leg in enumerate(springs):
        if x.c[i] > 0.5:
            assert leg.end == (x.fy[i], -x.fx[i], 0.0)
            assert leg.length == pytest.approx(rhex_leg_length(x, p, i, R), rel=1e-12)
        else:
            assert leg.end[2] == pytest.approx(rhex_flight_toe_z(x, p, i), abs=1e-12)
            assert leg.length == pytest.approx(rhex_flight_length(x, p, i), rel=1e-12)


def test_hopper_foot_rolls_on_the_ramp_in_stance():
    from locomotor.models.steinkamp_hopper import body_positions

    m = get_model("steinkamp-hopper")
    p = m.param_vector()
    x = m.state_vector("stance", m.x0)
    shapes = draw_state(m, "stance", x, p)
    ground = shapes_of(shapes, Ground)[0]
    foot = next(c for c in shapes_of(shapes, Circle) if c.radius == p.r_f)
    assert above_ground(ground, foot.center) == pytest.approx(p.r_f, rel=1e-12)
    com = next(c for c in shapes_of(shapes, Circle) if c.fill == "#4a78c2").center
    R0 = body_positions(x, p, "stance")[0]
    g = p.gamma
    np.testing.assert_allclose(com, (R0[0] * math.cos(g) + R0[1] * math.sin(g),
                                     -R0[0] * math.sin(g) + R0[1] * math.cos(g)), atol=1e-15)


LANDINGS = ("touchdown", "heelstrike", "impact", "strike")


def _anchors(shapes):
    pts = []
    for s in shapes:
        if isinstance(s, (Line, Polygon)):
            pts += [point3(q) for q in s.points]
        elif isinstance(s, Spring):
            pts += [point3(s.start), point3(s.end)]
        elif isinstance(s, Circle):
            pts.append(point3(s.center))
    return np.array(sorted(pts))


def _body(shapes):
    return _anchors([s for s in shapes if s.color == BODY])


@pytest.mark.parametrize("name", model_names())
def test_drawing_is_continuous_across_transitions(name):
    """At a landing (touchdown, heelstrike, strike) the whole drawing is the
    same just before and just after (the foot lands where the flight leg
    reached); at any other transition the body stays where it is."""
    m = get_model(name)
    run = {"t_end": 0.4} if name == "rhex" else {"section": None, "crossings": 2}
    traj = lm.simulate(name, **run)
    p = traj.params
    checked = 0
    t_entry, x_entry = traj.t[0], traj.x[0, : m.mode(m.initial_mode or m.modes[0].name).dim]
    for k, e in enumerate(traj.events):
        if next(ev for ev in m.mode(e.from_mode).events if ev.name == e.name).kind != "transition":
            continue
        # a leg swung by a clock since the mode's entry needs that entry
        before = draw_state(m, e.from_mode, e.x_before, p, events=traj.events[:k], time=e.t,
                            time_in_mode=e.t - t_entry, entry=x_entry)
        after = draw_state(m, e.to_mode, e.x_after, p, events=traj.events[: k + 1], time=e.t,
                           time_in_mode=0.0, entry=e.x_after)
        t_entry, x_entry = e.t, e.x_after
        scale = max(np.ptp(_anchors(before), axis=0).max(), 1e-3)
        if e.name.startswith(LANDINGS):
            a, b = _anchors(before), _anchors(after)
        else:
            a, b = _body(before), _body(after)
        assert a.shape == b.shape and a.size, (name, e.name)
        np.testing.assert_allclose(a, b, atol=1e-9 * scale, err_msg=f"{name}: {e.name} at t = {e.t}")
        checked += 1
    assert checked >= 1, name
