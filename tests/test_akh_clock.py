"""AKH-clock Appendix A on the hexapod (locomotor.reproduce.akh_clock): the
A1 criteria on hand-made trajectories, the eq. 16-17 fit recovering a
rhex-slip stance's own parameters, the fitted template's |det DR| against
Table 1, and a reduced grid end to end."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor.cli import main
from locomotor.models.rhex import STATES
from locomotor.models.slip_pitch import pitch_potential, pitch_stance_rhs
from locomotor.reproduce import akh_clock as A

T_C = 0.24
COL = {name: i for i, name in enumerate(STATES)}


# ------------------------------------------------------------------ hand-made hexapod trajectories
def _gait(duration=10.0, *, flight=True, spoil=None):
    """A periodic bounding gait by hand: COM height with a maximum every half
    clock period, tripod A in stance (and slow) around the odd minima, B
    around the even ones, all legs up around the maxima (``flight``);
    constant forward speed, a lateral speed and yaw rate of the mirrored
    sign per tripod (a mirror-symmetric gait).  ``spoil`` edits the rows."""
    half = T_C / 2
    t = np.arange(0.0, duration + 1e-12, 5e-4)
    x = np.zeros((len(t), len(STATES)))
    phase = (t % half) / half                  # 0 at a maximum, 0.5 at the minimum
    x[:, COL["z"]] = 0.16 + 0.01 * np.cos(2 * np.pi * phase)
    x[:, COL["qw"]] = 1.0
    x[:, COL["vy"]] = 1.2
    x[:, COL["vz"]] = -0.01 * 2 * np.pi / half * np.sin(2 * np.pi * phase)
    stride = np.floor(t / half).astype(int)
    tripod_b = stride % 2 == 0
    x[:, COL["vx"]] = np.where(tripod_b, -0.03, 0.03)
    x[:, COL["wz"]] = np.where(tripod_b, -0.2, 0.2)
    down = (np.abs(phase - 0.5) < 0.3) if flight else np.ones(len(t), bool)
    for leg in A.TRIPOD_A:
        x[:, COL[f"c{leg}"]] = (~tripod_b & down).astype(float)
    for leg in A.TRIPOD_B:
        x[:, COL[f"c{leg}"]] = (tripod_b & down).astype(float)
    if not flight:   # the other tripod's legs down at the maxima
        near_max = np.abs(phase - 0.5) > 0.4
        for leg in range(6):
            x[near_max, COL[f"c{leg}"]] = 1.0
    slow = np.abs(phase - 0.5) < 0.2
    x[:, COL["slow_a"]] = (~tripod_b & slow).astype(float)
    x[:, COL["slow_b"]] = (tripod_b & slow).astype(float)
    x[:, COL["clock"]] = t
    if spoil is not None:
        spoil(t, x, stride, phase)
    return t, x


def _criteria(t, x, completed=True):
    return A.stability_criteria(t, x, completed=completed, t_c=T_C)


def test_criteria_pass_on_a_periodic_gait_with_flight():
    c = _criteria(*_gait())
    assert c.completed and c.steady and c.flight_at_maxima and c.tripod_at_minimum and c.passed
    assert c.values["n_maxima"] == pytest.approx(10.0 / (T_C / 2), abs=1.5)
    assert c.values["velocity_deviation_m_s"] < 1e-9 and c.values["angular_deviation_rad_s"] < 1e-9


def test_criterion_1_a_run_that_fell_or_stopped_short():
    t, x = _gait()
    assert not _criteria(t, x, completed=False).completed
    short = t <= 7.0
    c = _criteria(t[short], x[short])
    assert not c.completed and not c.passed and c.steady


def test_criterion_2_unsteady_velocity_at_the_minima():
    def drift(t, x, stride, phase):
        x[:, COL["vy"]] += 0.05 * np.maximum(0.0, t - 6.0)       # 0.2 m/s more by the end
    c = _criteria(*_gait(spoil=drift))
    assert c.completed and not c.steady and not c.passed
    assert c.values["velocity_deviation_m_s"] > A.VELOCITY_TOL
    assert c.flight_at_maxima and c.tripod_at_minimum


def test_criterion_2_mirror_symmetric_lateral_motion_is_steady_but_a_drift_is_not():
    # the yaw rate alternating with the tripods is steady; the same yaw rate
    # alternating at half the stride rate is not
    def off_beat(t, x, stride, phase):
        x[:, COL["wz"]] = np.where((stride // 2) % 2 == 0, -0.8, 0.8)
    c = _criteria(*_gait(spoil=off_beat))
    assert not c.steady and c.values["angular_deviation_rad_s"] == pytest.approx(0.8, rel=1e-9)


def test_criterion_3_no_aerial_phase_at_the_selected_strides_maxima():
    c = _criteria(*_gait(flight=False))
    assert c.completed and c.steady and not c.flight_at_maxima and not c.passed
    assert c.passed_without_flight

    # one leg down at the maximum that ends the selected (second to last) stride only
    t, x = _gait()
    base = _criteria(t, x)
    b = base.stride[2]
    x[b - 5:b + 5, COL["c0"]] = 1.0
    c = _criteria(t, x)
    assert not c.flight_at_maxima and c.tripod_at_minimum and c.steady


def test_criterion_3_judges_the_apex_not_the_samples_beside_it():
    # a leg touching down one sample after the maximum leaves the apex (where
    # vz changes sign) airborne: the samples beside a maximum are often the
    # events that bound the flight
    t, x = _gait()
    base = _criteria(t, x)
    assert base.values["aerial_share"] == pytest.approx(0.4, abs=0.01)     # legs down 60 % of each stride
    assert base.values["aerial_phases"] == A.N_STRIDES and base.values["aerial_offset_s"] == 0.0
    a, m, b = base.stride
    late_touchdown = x.copy()
    late_touchdown[b + 1:b + 20, COL["c0"]] = 1.0
    c = _criteria(t, late_touchdown)
    assert c.flight_at_maxima and c.passed and c.values["aerial_offset_s"] == 0.0
    # the stance tripod still down at the apex, airborne one sample after it
    late_liftoff = x.copy()
    late_liftoff[b - 10:b + 1, COL["c0"]] = 1.0
    c = _criteria(t, late_liftoff)
    assert not c.flight_at_maxima and c.steady and c.tripod_at_minimum
    assert 0.0 < c.values["aerial_offset_s"] <= 2 * (t[1] - t[0])


def test_stance_leg_length_is_hip_to_toe():
    # the body yawed by 90 degrees (body x -> world y, body y -> world -x), 0.16 m up
    pv = A.rhex_akh_clock().param_vector({})
    row = np.zeros(len(STATES))
    row[COL["x"]], row[COL["z"]] = 0.4, 0.16
    row[COL["qw"]] = row[COL["qz"]] = math.sqrt(0.5)
    row[COL["c1"]] = row[COL["c3"]] = 1.0
    # middle-right toe 3 cm ahead of its hip (body y), front-left toe under its hip
    for leg, (bx, by) in ((1, (pv.hip_x_middle, 0.03)), (3, (-pv.hip_x_front, pv.hip_y_front))):
        row[COL[f"fx{leg}"]], row[COL[f"fy{leg}"]] = 0.4 - by, bx
    np.testing.assert_allclose(A._stance_leg_lengths(row, pv), [math.hypot(0.16, 0.03), 0.16], rtol=1e-12)


def test_fit_set_is_the_a1_set_where_any_run_passes():
    passed, relaxed = np.array([0, 1, 0, 0], bool), np.array([1, 1, 1, 0], bool)
    sel, label = A.fit_set(passed, relaxed)
    assert sel.tolist() == passed.tolist() and "(AKH-clock Appendix A1)" in label
    sel, label = A.fit_set(np.zeros(4, bool), relaxed)
    assert sel.tolist() == relaxed.tolist() and "none passes A1" in label


def test_criterion_3_tripod_pattern_at_the_minimum():
    t, x = _gait()
    a, m, b = _criteria(t, x).stride
    tri = A.TRIPOD_A if x[m, COL["slow_a"]] > 0.5 else A.TRIPOD_B
    other = A.TRIPOD_B if tri is A.TRIPOD_A else A.TRIPOD_A
    spoilt = x.copy()
    spoilt[m - 3:m + 3, COL[f"c{other[0]}"]] = 1.0        # a flight-tripod leg down
    c = _criteria(t, spoilt)
    assert c.flight_at_maxima and not c.tripod_at_minimum and not c.passed
    spoilt = x.copy()
    spoilt[m - 3:m + 3, COL[f"c{tri[1]}"]] = 0.0          # a stance-tripod leg up
    assert not _criteria(t, spoilt).tripod_at_minimum
    spoilt = x.copy()
    spoilt[m - 3:m + 3, COL["slow_a"]] = spoilt[m - 3:m + 3, COL["slow_b"]] = 0.0   # no tripod slow
    assert not _criteria(t, spoilt).tripod_at_minimum


# ------------------------------------------------------------------ the fit on rhex-slip's own stance
TRUE = {"gamma": 11.0, "J": 0.46, "d": 0.0, "c_tt": 3.0, "c_tp": 1.5, "c_pp": 0.8}
M, ETA0, G = 7.0, 0.175, 9.81
INERTIA = TRUE["J"] * M * ETA0 ** 2
Y_SHIFT = 0.0123          # the data's y origin, 12.3 mm behind the foot


def _slip_stance():
    """A stance of rhex-slip (engine run, dense samples) in SI units, with
    accelerations from the model's own stance flow, and the true c."""
    model = lm.get_model("rhex-slip")
    params = {**TRUE, "t_c": 1.8, "t_s": 0.8, "phi_s": 0.9, "phi_o": -0.1}
    x0 = {"y": 0.0, "z": 0.95, "theta": 0.05, "ydot": 1.4, "zdot": 0.0, "thetadot": -0.3}
    tr = lm.simulate(model, x0, "flight", params, section="stance.liftoff", crossings=1)
    td = tr.events_named("touchdown")[0].t
    lo = tr.events_named("liftoff")[0].t
    times = np.linspace(td, lo, 61)[1:-1]
    xs, modes = tr.sample(times)
    assert np.all(modes == model.mode_index("stance"))
    T, V = math.sqrt(ETA0 / G), math.sqrt(G * ETA0)
    rows = []
    dx = np.zeros(6)
    for s in xs[:, :6]:
        zeta, psi, th, zd, pd, thd = s
        stance = model.mode("stance")
        pitch_stance_rhs(stance.named(s), TRUE["gamma"], TRUE["J"], 0.0, TRUE["c_tt"], TRUE["c_tp"], TRUE["c_pp"],
                         stance.named(dx))
        zdd, pdd, thdd = dx[3], dx[4], dx[5]
        sn, cs = math.sin(psi), math.cos(psi)
        y, z = zeta * sn, zeta * cs
        yd = zd * sn + zeta * pd * cs
        zdot = zd * cs - zeta * pd * sn
        ydd = zdd * sn + 2 * zd * pd * cs + zeta * (pdd * cs - pd * pd * sn)
        zddot = zdd * cs - 2 * zd * pd * sn - zeta * (pdd * sn + pd * pd * cs)
        E = 0.5 * (yd ** 2 + zdot ** 2) + 0.5 * TRUE["J"] * thd ** 2 + z + \
            pitch_potential(zeta, psi, th, TRUE["gamma"], 0.0, TRUE["c_tt"], TRUE["c_tp"], TRUE["c_pp"])
        rows.append((y * ETA0 - Y_SHIFT, yd * V, z * ETA0, zdot * V, th, thd / T, ydd * G, zddot * G,
                     thdd / T ** 2, E))
    arr = np.array(rows)
    data = A.SagittalData(times * T, *arr[:, :9].T, i_ref=int(np.argmin(arr[:, 2])))
    kappa = TRUE["gamma"] * M * G / ETA0
    truth = np.array([kappa, TRUE["c_tt"] * kappa, TRUE["c_tp"] * kappa, TRUE["c_pp"] * kappa, Y_SHIFT,
                      arr[0, 9] * M * G * ETA0])
    return data, truth, arr[:, 9]


@pytest.mark.fit
def test_fit_recovers_rhex_slip_parameters_from_a_perturbed_start():
    data, truth, energies = _slip_stance()
    assert np.ptp(energies) < 1e-8 * energies[0]            # the engine's stance conserves energy
    start = truth * np.array([0.7, 1.6, 0.4, 1.8, 0.0, 1.1]) + np.array([0, 0, 0, 0, -0.01, 0])
    fit = A.fit_template(data, m=M, inertia=INERTIA, rest_length=ETA0, g=G, start=start)
    assert fit.success and fit.nfev >= 5                        # it had to iterate
    np.testing.assert_allclose(fit.c, truth, rtol=1e-6, atol=1e-9)
    # the default start (no knowledge of the truth) gets there too
    fit0 = A.fit_template(data, m=M, inertia=INERTIA, rest_length=ETA0, g=G)
    np.testing.assert_allclose(fit0.c, truth, rtol=1e-6, atol=1e-9)
    errs = A.fitting_errors(fit, data, m=M, inertia=INERTIA, rest_length=ETA0, g=G)
    assert errs["cartesian_pct"] < 1e-4 and errs["pitch_pct"] < 1e-4
    # a wrong model is seen: the fit with c_tt forced off by 50% has a visible pitch error
    bad = A.TemplateFit(fit.c * np.array([1, 1.5, 1, 1, 1, 1]), 0.0, 0, True, "", fit.c)
    assert A.fitting_errors(bad, data, m=M, inertia=INERTIA, rest_length=ETA0, g=G)["pitch_pct"] > 1.0


def test_template_params_are_the_dimensionless_rhex_slip_ones():
    data, truth, _ = _slip_stance()
    fit = A.TemplateFit(truth, 0.0, 0, True, "", truth)
    params, E = A.template_params(fit, {"t_c": 0.24, "t_s": 0.1, "phi_s": 0.9, "phi_o": -0.1},
                                  m=M, inertia=INERTIA, rest_length=ETA0, g=G)
    for k in ("gamma", "J", "c_tt", "c_tp", "c_pp"):
        assert params[k] == pytest.approx(TRUE[k], rel=1e-12)
    assert params["t_c"] == pytest.approx(0.24 / math.sqrt(ETA0 / G), rel=1e-12)
    assert E == pytest.approx(truth[5] / (M * G * ETA0), rel=1e-12)


# ------------------------------------------------------------------ the grid
@pytest.mark.app_a_grid
def test_grid_is_the_papers_1815_runs():
    g = A.grid_values()
    assert [len(v) for v in g.values()] == [3, 5, 11, 11] and math.prod(len(v) for v in g.values()) == 1815
    for k, step in (("t_c", 0.005), ("duty", 0.02), ("phi_s", 0.02), ("phi_o", 0.02)):
        np.testing.assert_allclose(np.diff(g[k]), step, atol=1e-12)
    assert A.rhex_akh_clock().param_vector({"t_c": 0.24, "duty": 0.56}).t_s == pytest.approx(0.44 * 0.24)


@pytest.fixture(scope="module")
def small_grid(tmp_path_factory):
    out = tmp_path_factory.mktemp("akh_clock_grid")
    res = CliRunner().invoke(main, ["reproduce", "akh-clock-grid", "--out-dir", str(out), "--grid-size", "1,2,2,1",
                                    "--executor", "serial", "--json"])
    assert res.exit_code == 0, res.output
    return out, json.loads(res.stdout)


@pytest.mark.app_a_grid
def test_reduced_grid_end_to_end(small_grid):
    out, r = small_grid
    assert r["runs"] == 4 and sum(r["outcomes"].values()) == 4
    assert {p.name for p in out.iterdir()} >= {"akh_clock_grid.json", "akh_clock_fig4.png", "akh_clock_fig5.png",
                                               "akh_clock_grid.zarr"}
    rows = r["rows"]
    assert r["passed"] == sum(row["completed"] and row["steady"] and row["flight_at_maxima"]
                              and row["tripod_at_minimum"] for row in rows)
    assert r["fitted"] >= 1, "the reduced grid should have a steady run to fit"
    in_set = "passed" if r["passed"] else "passed_without_flight"        # the A1 set where it is not empty
    fitted = [row for row in rows if row.get(in_set) and row.get("err_cartesian") is not None]
    assert len(fitted) == r["fitted"]
    assert r["fit_error_cartesian_pct"][0] == pytest.approx(np.mean([row["err_cartesian"] for row in fitted]))
    for row in fitted:
        assert row["kappa"] > 0 and 0 < row["err_cartesian"] < 50


@pytest.mark.app_a_grid
def test_fitted_template_abs_det_is_table1_on_every_fitted_case(small_grid):
    _, r = small_grid
    cases = [row for row in r["rows"] if row.get("tmpl_abs_det") is not None]
    symmetric = [row for row in cases if row["tmpl_asymmetry"] < A.SYMMETRY_TOL]   # where Table 1 applies
    in_set = "passed" if r["passed"] else "passed_without_flight"         # the counts are the fit set's
    assert r["table1_cases"] == sum(1 for row in symmetric if row[in_set])
    assert r["asymmetric_fixed_points"] == sum(1 for row in cases if row[in_set]) - r["table1_cases"]
    assert symmetric
    for row in symmetric:          # every fitted run's, in the fit set or not
        assert row["tmpl_abs_det"] == pytest.approx(row["tmpl_abs_det_table1"], abs=1e-7)
        assert max(row[f"tmpl_abs_eig{i}"] for i in range(4)) == row["tmpl_abs_eig0"]


@pytest.mark.app_a_grid
def test_grid_resumes_from_its_store(small_grid):
    out, r = small_grid
    again = A.akh_clock_grid(None, grid_size=(1, 2, 2, 1), store=str(out / "akh_clock_grid.zarr"),
                             executor="serial")
    assert again["passed_without_flight"] == r["passed_without_flight"]
    assert again["fit_error_cartesian_pct"][0] == pytest.approx(r["fit_error_cartesian_pct"][0], rel=0, abs=0)


@pytest.mark.app_a_grid
def test_grid_on_worker_processes_gives_the_same_numbers(small_grid):
    # the model variant and the metrics travel to workers (pickled) and back
    _, r = small_grid
    local = A.akh_clock_grid(None, grid_size=(1, 2, 2, 1), executor="local", workers=1)
    keys = ("err_cartesian", "err_pitch", "kappa", "tmpl_abs_det", "velocity_deviation")
    for a, b in zip(local["rows"], r["rows"]):
        for k in keys:
            va, vb = a.get(k), b.get(k)          # vb from JSON: None where va is NaN or absent
            if vb is None:
                assert va is None or not math.isfinite(va)
            else:
                assert va == vb


def test_grid_options_are_checked():
    with pytest.raises(lm.ModelError, match="grid_size"):
        A.grid_values((1, 2, 3))
    res = CliRunner().invoke(main, ["reproduce", "akh-fig2", "--grid-size", "1,1,1,1", "--out-dir", "x"])
    assert res.exit_code == 2
