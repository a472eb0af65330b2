"""The Dilmac-thesis models (issue 4) run by the engine: mode sequences,
pinned feet and ballistic flights, the controllers, double stance, return
maps with the controller in the loop, and the thesis's numbers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from locomotor import ReturnMap, find_fixed_point, simulate, stability
from locomotor.models import bar_robot as BR
from locomotor.models import bslip as BS
from locomotor.models import compass_gait as CG
from locomotor.models import slip_motor as SM
from locomotor.models.simplest_walker import simplest_walker


@pytest.fixture(scope="module")
def cg():
    return CG.compass_gait()


@pytest.fixture(scope="module")
def sm():
    return SM.slip_motor()


@pytest.fixture(scope="module")
def bs():
    return BS.bslip()


@pytest.fixture(scope="module")
def br():
    return BR.bar_robot()


def segments(traj):
    """(mode name, slice of samples) for each visit of a mode."""
    out, start = [], 0
    for i in range(1, len(traj.t) + 1):
        if i == len(traj.t) or traj.mode[i] != traj.mode[start] or (
            traj.t[i] == traj.t[i - 1] and not np.array_equal(traj.x[i], traj.x[i - 1], equal_nan=True)
        ):
            out.append((traj.mode_names[int(traj.mode[start])], slice(start, i)))
            start = i
    return out


def transitions(traj):
    return [e for e in traj.events if e.to_mode is not None and e.to_mode != e.from_mode]


# -- compass gait -------------------------------------------------------------
def test_compass_gait_x0_is_a_stable_gait(cg):
    rm = ReturnMap(cg, section="heelstrike")
    z = [cg.x0["stance"], cg.x0["stance_dot"], cg.x0["swing_dot"]]
    assert np.max(np.abs(rm(z) - z)) < 1e-9
    st = stability(rm, z)
    np.testing.assert_allclose(np.sort_complex(st.eigenvalues),
                               np.sort_complex([-0.20222 + 0.54341j, -0.20222 - 0.54341j, 0.13139]), atol=2e-5)
    assert st.verdict == "stable"
    traj = simulate(cg, t_end=8.0)
    strikes = traj.events_named("heelstrike")
    assert traj.outcome.status == "completed" and len(strikes) >= 10
    assert np.all(np.diff([e.x_after[4] for e in strikes]) > 0)  # the toe moves down the ramp


@pytest.mark.parametrize("g,l", [(1.0, 1.0), (9.81, 2.0)])
def test_compass_gait_limit_is_the_simplest_walker(cg, g, l):
    """a = 0, m/mh = 1e-7: the fixed point and step time of simplest-walker,
    after rescaling time by sqrt(l/g)."""
    gamma = 0.009
    sw = simplest_walker()
    rs = ReturnMap(sw, section="heelstrike", params={"gamma": gamma})
    fs = find_fixed_point(rs, [0.2013, -0.2008])
    assert fs.converged and fs.iterations >= 2
    # Garcia et al. (1998), the long-period gait at gamma = 0.009
    np.testing.assert_allclose(fs.z, [0.200310900544287, -0.199832473004977], atol=1e-8)
    params = dict(cg.presets["dilmac-ch2"], gamma=gamma, g=g, b=l)
    rc = ReturnMap(cg, section="heelstrike", params=params)
    # the compass gait starts from the walker's gait lifted with a 1e-3 rad error
    th0, thd0 = fs.z[0] + 1e-3, fs.z[1] - 1e-3
    x = CG.from_simplest(th0, thd0, 2 * th0, (1 - math.cos(2 * th0)) * thd0, gamma, g, l)
    fc = find_fixed_point(rc, [x["stance"], x["stance_dot"], x["swing_dot"]])
    assert fc.converged and fc.iterations >= 2
    th, thd, ph, phd = CG.to_simplest([fc.z[0], 2 * gamma - fc.z[0], fc.z[1], fc.z[2]], gamma, g, l)
    assert th == pytest.approx(fs.z[0], abs=1e-6)
    assert thd == pytest.approx(fs.z[1], abs=1e-6)
    assert rc.period(fc.z) * math.sqrt(g / l) == pytest.approx(rs.period(fs.z), rel=1e-6)


def test_dilmac_ch2_initial_values_are_the_fixed_point_at_slope_0_004(cg):
    """Eq. 2.5-2.8 (theta = 0.1534, theta' = -0.1561, phi' = -0.0073) are the
    simplest walker's gait at gamma = 0.0040 to the printed digits."""
    rc = ReturnMap(cg, section="heelstrike", preset="dilmac-ch2")
    g = CG.GARCIA_STATE_DILMAC
    x = CG.from_simplest(g["theta"], g["theta_dot"], 2 * g["theta"], g["phi_dot"], 0.004)
    fp = find_fixed_point(rc, [x["stance"], x["stance_dot"], x["swing_dot"]])
    assert fp.converged
    th, thd, ph, phd = CG.to_simplest([fp.z[0], 0.008 - fp.z[0], fp.z[1], fp.z[2]], 0.004)
    assert abs(th - g["theta"]) < 5e-5 and abs(thd - g["theta_dot"]) < 5e-5 and abs(phd - g["phi_dot"]) < 5e-5
    assert stability(rc, fp.z).verdict == "stable"
    # from the printed values (phi = 0.33 is off the heelstrike surface) it walks onto that gait
    traj = simulate(cg, x0=CG.from_simplest(**g, gamma=0.004), preset="dilmac-ch2", t_end=200.0)
    last = traj.events_named("heelstrike")[-1]
    assert traj.outcome.status == "completed"
    np.testing.assert_allclose(CG.to_simplest(last.x_after, 0.004)[:2], [th, thd], atol=1e-6)


# -- slip-motor ---------------------------------------------------------------
@pytest.fixture(scope="module")
def sm_run(sm, engine_path):
    return simulate(sm, preset="dilmac", initial="table-3.3", t_end=3.0)


def test_slip_motor_modes_feet_and_flights(sm, sm_run):
    traj = sm_run
    assert traj.outcome.status == "completed"
    seq = traj.mode_sequence()
    assert seq[:2] == ["stance", "flight"] and len(seq) >= 8
    assert all(a != b for a, b in zip(seq, seq[1:]))
    g = sm.param_vector(preset="dilmac")[3]
    for name, sl in segments(traj):
        t = traj.t[sl]
        if name == "stance":
            xf = traj.state("xf")[sl]
            assert np.ptp(xf) == 0.0  # the foot does not move
        else:
            vx, vy = traj.state("vx")[sl], traj.state("vy")[sl]
            assert np.ptp(vx) < 1e-12
            np.testing.assert_allclose(vy, vy[0] - g * (t - t[0]), atol=1e-9)


def test_slip_motor_controller_changes_no_body_energy(sm, sm_run):
    p = sm.param_vector(preset="dilmac")
    names = [sm_run.mode_names[int(m)] for m in sm_run.mode]
    e = [SM.body_energy(x, n, p) for x, n in zip(sm_run.x, names)]
    assert np.max(np.abs(np.array(e) - e[0])) < 1e-7
    # and the motor does work in flight all the same
    om, cur = sm_run.state("omega"), sm_run.state("current")
    assert np.nanmax(np.abs(cur)) > 0.1 and np.nanmax(np.abs(om)) > 1.0


def test_slip_motor_pid_reaches_the_reference_before_each_touchdown(sm, sm_run):
    """The PID brings the leg within 0.5 deg of 97 deg in every flight that
    ends in a touchdown.  At the touchdown itself the PID integral has pushed
    it past, by 0.59 deg at the first (gains per rad); with the gains per
    degree the first four touchdowns are within 0.5 deg."""
    ref = math.degrees(sm.param_vector(preset="dilmac")[12])
    th = np.degrees(sm_run.state("theta"))
    n = 0
    for (name, sl), nxt in zip(segments(sm_run), segments(sm_run)[1:]):
        if name == "flight" and nxt[0] == "stance":
            assert np.min(np.abs(th[sl] - ref)) < 0.5
            n += 1
    assert n >= 3
    td = [math.degrees(e.x_before[4]) - ref for e in sm_run.events_named("touchdown")]
    assert td[0] == pytest.approx(0.59, abs=0.01)
    deg = simulate(sm, preset="dilmac-gains-per-deg", initial="table-3.3", t_end=2.6)
    td = [math.degrees(e.x_before[4]) - ref for e in deg.events_named("touchdown")]
    assert len(td) >= 4 and max(abs(v) for v in td[:4]) < 0.5


def test_slip_motor_table_3_3_run_speeds_up_and_falls(sm):
    traj = simulate(sm, preset="dilmac", initial="table-3.3", t_end=10.0)
    lo = [e.x_after[2] for e in traj.events_named("liftoff")]
    assert np.all(np.diff(lo) > 0)
    assert traj.outcome.status == "fell" and 3.0 < traj.t_final < 4.0


def test_slip_motor_apex_map_with_controller(sm):
    rm = ReturnMap(sm, section="apex", preset="dilmac", rtol=1e-12, atol=1e-12)
    fp = find_fixed_point(rm, [1.045, math.radians(97.5), 0.0, 0.0, 0.01], tol=1e-10)
    assert fp.converged
    assert fp.z[0] == pytest.approx(1.04142, abs=1e-4)
    st = stability(rm, fp.z)
    lam = sorted(st.eigenvalues, key=abs)
    assert abs(lam[-1]) == pytest.approx(2.005, abs=0.01) and abs(lam[-2]) < 0.05
    assert st.verdict == "unstable"


# -- bslip ----------------------------------------------------------------------
FIG_4_2 = ["left_stance", "right_flight", "right_stance", "left_flight"]


@pytest.fixture(scope="module")
def bs_run(bs, engine_path):
    return simulate(bs, preset="dilmac", initial="table-4.2", t_end=4.0)


def test_bslip_follows_fig_4_2(bs_run):
    seq = bs_run.mode_sequence()
    assert len(seq) >= 9
    assert seq == [FIG_4_2[i % 4] for i in range(len(seq))]


def test_bslip_feet_pinned_flights_ballistic_energy_conserved(bs, bs_run):
    p = bs.param_vector(preset="dilmac")
    for name, sl in segments(bs_run):
        for foot in ("xf_r", "xf_l"):
            v = bs_run.state(foot)[sl]
            if not np.all(np.isnan(v)):
                assert np.ptp(v) == 0.0
        if name.endswith("flight"):
            assert np.ptp(bs_run.state("vx")[sl]) < 1e-12
    names = [bs_run.mode_names[int(m)] for m in bs_run.mode]
    e = np.array([BS.body_energy(x, n, p) for x, n in zip(bs_run.x, names)])
    assert np.max(np.abs(e - e[0])) < 1e-7


def test_bslip_touchdown_angles(bs, bs_run):
    ref = 105.0
    for e in bs_run.events:
        if e.name.startswith("touchdown"):
            i = 4 if e.name == "touchdown_r" else 7
            err = (math.degrees(e.x_before[i]) - ref + 180.0) % 360.0 - 180.0
            assert abs(err) < 0.5


def test_bslip_double_stance_in_and_out(bs):
    """Left stance with the right leg coming over the top and down: the right
    foot lands while the left is down (double stance), then a leg leaves."""
    p = bs.param_vector(preset="dilmac")
    l0 = p[2]
    x0 = {"x": -0.05, "y": 0.45, "vx": 1.0, "vy": -0.3, "xf_l": 0.0,
          "th_r": math.radians(-230.0), "om_r": -15.0, "i_r": 0.0}
    traj = simulate(bs, x0=x0, mode="left_stance", preset="dilmac", t_end=0.3)
    tr = transitions(traj)
    assert tr[0].name == "touchdown_r" and tr[0].to_mode == "double_stance"
    xd = tr[0].x_after
    assert xd[1] - l0 * math.sin(tr[0].x_before[5]) == pytest.approx(0.0, abs=1e-9)  # right foot down
    for foot in (4, 5):
        assert math.hypot(xd[0] - xd[foot], xd[1]) <= l0 + 1e-9  # both legs loaded
    assert xd[5] == tr[0].x_before[4] == 0.0  # left foot stays
    out = next(e for e in tr[1:] if e.from_mode == "double_stance")
    leaving = 4 if out.name == "liftoff_r" else 5
    assert math.hypot(out.x_before[0] - out.x_before[leaving], out.x_before[1]) == pytest.approx(l0, abs=1e-9)
    assert out.to_mode == {"liftoff_r": "left_stance", "liftoff_l": "right_stance"}[out.name]
    assert out.x_after[4] == out.x_before[9 - leaving]  # the other foot is kept


def test_bslip_stride_map_with_controller(bs):
    rm = ReturnMap(bs, section="apex", preset="dilmac")
    guess = [1.05, -4.5, 0.6, 0.0, 0.0, 0.0, 0.03]
    fp = find_fixed_point(rm, guess)
    assert fp.converged and fp.iterations >= 3
    assert fp.z[0] == pytest.approx(1.05566, abs=1e-4)
    assert np.max(np.abs(fp.z - guess)) > 0.02
    # the map returns the point, and so does a run at a tighter tolerance
    tight = ReturnMap(bs, section="apex", preset="dilmac", rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(tight.step(fp.z).z - fp.z)) < 1e-6
    x = rm.lift(fp.z)[1]
    assert x[2] == pytest.approx(2.489, abs=1e-3)
    st = stability(rm, fp.z)
    lam = sorted(st.eigenvalues, key=abs)
    assert abs(lam[-1]) == pytest.approx(4.92, abs=0.02) and abs(lam[-2]) < 1e-3


# -- bar robot ------------------------------------------------------------------
@pytest.mark.parametrize("key,expect", [
    ("table-5.2", ["double_stance", "front_stance", "double_stance", "rear_stance", "double_stance"]),
    ("table-5.3", ["front_stance", "flight", "rear_stance", "flight"]),
    ("table-5.4", ["flight", "front_stance"]),
])
def test_bar_robot_tables(br, key, expect):
    mode, x0 = BR.INITIAL_CONDITIONS[key]
    traj = simulate(br, x0=x0, mode=mode, preset=key, t_end=20.0)
    assert traj.mode_sequence() == expect
    assert traj.outcome.status == "fell"
    p = br.param_vector(preset=key)
    names = [traj.mode_names[int(m)] for m in traj.mode]
    e = np.array([BR.body_energy(x, n, p) for x, n in zip(traj.x, names)])
    assert np.max(np.abs(e - e[0])) < 1e-6 * e[0]
    for name, sl in segments(traj):
        m = br.mode(name)
        for s in m.states[6:]:
            assert np.ptp(traj.x[sl, m.states.index(s)]) == 0.0  # pinned feet, frozen leg angles


def test_bar_robot_flight_is_ballistic(br):
    mode, x0 = BR.INITIAL_CONDITIONS["table-5.4"]
    traj = simulate(br, x0=x0, mode=mode, preset="table-5.4", t_end=20.0)
    apex = traj.events_named("apex")[0]
    g = 9.81
    assert apex.t == pytest.approx(15.0 / g, rel=1e-9)
    assert apex.x_before[1] == pytest.approx(10.0 + 15.0**2 / (2 * g), rel=1e-9)
    assert apex.x_before[2] == pytest.approx(math.radians(-45.0), abs=1e-12)
