"""The strike-to-strike return map of the Steinkamp hopper (Steinkamp-hopper
sec. 4.1, 5.1): the fitted gait by Newton from a seed that needs real
iterations, its fit residuals, and its eigenvalues by two independent
Jacobians, with the along-the-flow eigenvalue zero of the GS section."""
import numpy as np
import pytest

from locomotor.analysis import ReturnMap, find_fixed_point, stability
from locomotor.models import get_model
from locomotor.models.steinkamp_hopper import IDENTIFIED, sk_stance_flow, stance_view
from locomotor.reproduce.steinkamp import SOLVER, gait_metrics, label_modes


@pytest.fixture(scope="module")
def rmap():
    return ReturnMap(get_model("steinkamp-hopper"), "strike", **SOLVER)


@pytest.fixture(scope="module")
def gait(rmap):
    z_star = np.array(IDENTIFIED["z"])
    seed = z_star * (1.0 + np.array([2e-3, -3e-3, 2e-3, -2e-3, 3e-3, -2e-3]))
    return find_fixed_point(rmap, seed)


def test_newton_finds_the_identified_gait_from_a_seed(rmap, gait):
    assert gait.converged, gait.message
    assert gait.iterations >= 3
    assert np.max(np.abs(gait.z - np.array(IDENTIFIED["z"]))) < 1e-7
    assert gait.residual < 1e-10


def test_identified_gait_has_the_stored_gait_metrics(rmap, gait):
    """The gait's period, stance, speed and leg swing are those stored with
    the identification (recomputed here by simulating one hop)."""
    g = gait_metrics(rmap.model, rmap.params, gait.z)
    stored = IDENTIFIED["targets"]
    for key in ("stance_s", "speed_m_s", "swing_rad"):
        assert getattr(g, key) == pytest.approx(stored[key]["computed"], abs=1e-7), key
    assert g.period_s == pytest.approx(gait.period, rel=1e-9)
    assert g.period_s == pytest.approx(stored["period_s"]["computed"], abs=1e-9)
    assert g.retraction_rad_s < 0.0          # the leg retracts at strike (sec. 4.1)


@pytest.fixture(scope="module")
def both(rmap, gait):
    return stability(rmap, gait, method="fd"), stability(rmap, gait, method="variational")


def test_eigenvalues_by_central_differences_and_variational_equations_agree(both):
    s_fd, s_var = both
    a = np.sort_complex(s_fd.eigenvalues)
    b = np.sort_complex(s_var.eigenvalues)
    assert np.max(np.abs(a - b)) < 1e-4 * max(1.0, np.max(np.abs(a)))
    assert np.max(np.abs(s_fd.jacobian - s_var.jacobian)) < 1e-3 * max(1.0, np.max(np.abs(s_fd.jacobian)))


def test_flow_direction_is_the_zero_eigenvalue(rmap, gait, both):
    """Points of the section further along the stance flow reach the same
    next strike: DR f = 0, the 'irrelevant along-the-trajectory eigenvalue
    of zero' of the paper's GS model (sec. 4.1)."""
    s_fd, _ = both
    x = np.concatenate([gait.z, [0.0]])
    dx = np.empty(7)
    sk_stance_flow(0.0, stance_view(x), rmap.p, stance_view(dx))
    f = dx[:6]
    assert np.linalg.norm(s_fd.jacobian @ f) < 1e-5 * np.linalg.norm(s_fd.jacobian) * np.linalg.norm(f)
    assert min(abs(s_fd.eigenvalues)) < 1e-5


def test_modes_are_labelled_from_eigenvectors(rmap, gait, both):
    modes = label_modes(rmap.model, rmap.params, gait.z, both[0].jacobian)
    labels = [m["label"] for m in modes]
    assert labels.count("along-flow") == 1
    assert "speed" in labels
    for m in modes:
        assert sum(m["shares"].values()) == pytest.approx(1.0)
    speed = next(m for m in modes if m["label"] == "speed")
    assert abs(speed["eigenvalue"].imag) < 1e-9 and abs(speed["eigenvalue"]) > 1e-3
    totter = [m for m in modes if m["label"] == "totter"]
    assert len(totter) == 2 and abs(totter[0]["eigenvalue"].imag) > 0.1      # a complex pair
    # on the identified gait the swing pair has become two real eigenvalues (as the paper's
    # Fig. 10 reports of its optimisation): not labelled swing, and real
    rest = [m for m in modes if m["label"] not in ("speed", "totter", "along-flow")]
    assert len(rest) == 2 and all(abs(m["eigenvalue"].imag) < 1e-9 for m in rest)
    assert "swing" not in labels
    for m in modes:   # a conjugate pair carries one label
        for k in modes:
            if abs(k["eigenvalue"] - np.conj(m["eigenvalue"])) < 1e-9:
                assert k["label"] == m["label"]


def test_constraints_hold_over_100_hops_of_the_gait(rmap, gait):
    """Slot, contact and rolling hold by construction (minimal coordinates in
    both modes); over 100 hops the foot leaves the ramp from where the rolling
    contact put it and meets the ramp where the strike map says, to 1e-10 m,
    and the hopper is still on its (barely unstable) cycle."""
    import locomotor as lm
    from locomotor.models.steinkamp_hopper import flight_view, sk_foot_centre_flight

    p = rmap.p
    traj = lm.simulate(rmap.model, np.concatenate([gait.z, [0.0]]), "stance", rmap.params,
                       section="strike", crossings=100, record_every=0, **SOLVER)
    assert traj.outcome.ok and len(traj.events_named("strike")) == 100
    fc = np.empty(2)
    worst = 0.0
    for e in traj.events:
        if e.name == "liftoff":
            sk_foot_centre_flight(flight_view(e.x_after), p, fc)
            rolled = e.x_before[6] - p.r_f * (e.x_before[0] + e.x_before[2])
            worst = max(worst, abs(fc[1] - p.r_f), abs(fc[0] - rolled))
        elif e.name == "strike":
            sk_foot_centre_flight(flight_view(e.x_before), p, fc)
            worst = max(worst, abs(fc[1] - p.r_f),
                        abs(fc[0] - (e.x_after[6] - p.r_f * (e.x_after[0] + e.x_after[2]))))
    assert worst < 1e-10
    last = traj.events_named("strike")[-1].x_after
    assert np.max(np.abs(last[:6] - gait.z)) < 1e-6
    # 100 steps: the distance the hopper travelled
    assert last[6] == pytest.approx(100 * gait_metrics(rmap.model, rmap.params, gait.z).step_m, rel=1e-6)


def test_refit_meets_the_observed_gait_from_perturbed_parameters(rmap):
    """refit_gait (the identification of r0x, EI, L from the observed
    period, stance and speed, as steinkamp-damping uses it) from parameters
    a few per cent off, its gait found again by Newton there: three
    parameters for three targets, full rank, the targets met exactly."""
    from locomotor.reproduce.steinkamp import refit_gait

    base = dict(rmap.params)
    base.update(r0x=base["r0x"] * 1.03, EI=base["EI"] * 1.02, L=base["L"] * 0.99)
    fit = refit_gait(rmap.with_params(**base), IDENTIFIED["z"])
    assert fit.evaluations >= 6 and fit.rank == 3 and fit.well_posed
    assert max(abs(t.weighted) for t in fit.targets) < 1e-6
    assert [t.value for t in fit.targets] == [1 / 11, 0.025, 0.5]
    rm = ReturnMap(rmap.model, "strike", fit.params, **SOLVER)
    assert np.max(np.abs(rm(fit.z) - fit.z)) < 1e-9


def test_more_body_inertia_lowers_the_totter_argument(rmap, gait):
    """Steinkamp-hopper sec. 5.1: "Increasing body inertia causes a decrease
    in the totter mode argument"; the modulus is relatively insensitive."""
    out = []
    for factor in (0.8, 1.25):
        rm = rmap.with_params(I0=rmap.params["I0"] * factor)
        fp = find_fixed_point(rm, gait.z)
        assert fp.converged
        modes = label_modes(rm.model, rm.params, fp.z, stability(rm, fp).jacobian)
        out.append(next(m for m in modes if m["label"] == "totter"))
    low, high = out
    assert high["argument"] < low["argument"]
    assert abs(high["modulus"] - low["modulus"]) < abs(high["argument"] - low["argument"])
