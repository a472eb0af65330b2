"""What the other tests take for granted: the two Jacobians agree on every
model, each failure status is an outcome, bad model definitions get their own
error, runs are deterministic across processes, and the CLI's demo and
reproduce run end to end."""
import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor.cli import main
from locomotor.models import model_names

# bar-robot's apex map is defined nowhere we know of: from every thesis start
# the uncontrolled robot falls before its second apex (Model.no_gait_reason)
JACOBIAN_MODELS = [n for n in model_names() if n != "bar-robot"]
JACOBIAN_PARAMS = {"slip-pitch": {"d": 0.1}}   # d = 0 decouples the pitch (a family of gaits)
# The hexapod's flow has kinks that are not events: the hip torque clipped to
# the motor's line and its 6 N m cap, the lift-off threshold's max(N, ...),
# the leg's bending angle clipped into asin's domain.  The variational
# Jacobian has no saltation term where a trajectory crosses one, so the two
# Jacobians agree only to about 1e-4 of the largest entry there (measured:
# 1.8e-4 with the motor line, 5.6e-5 without it, the finite differences' own
# error 2e-6).  Making those kinks events is part of the hexapod's contact work.
KINKED_FLOW_RTOL = {"rhex": 5e-4}


# the hexapod with sliding toes and unilateral contacts: the variational
# Jacobian of its restart map (a drop: touchdowns straight into sliding)
# disagrees with the differences (0.63 in an entry of 1.1-1.7, measured
# before the clock-branch fix; still beyond the tolerance after it), and so
# does its apex map's (the default section) at its default guess: 0.56 in
# an entry of 4.1 (wy by toe_x2; 76 entries beyond 1e-3, all in the columns
# of the stance toes, body and clock), though the leading eigenvalue
# pair agrees to 1e-4 and the third to 1.5e-3: a defect of the variational
# path through the sliding contacts, not yet found
VARIATIONAL_DEFECT = {("rhex", "restart"), ("rhex", None)}
JACOBIAN_CASES = [(n, None) for n in JACOBIAN_MODELS] + [("rhex", "restart")]


@pytest.mark.parametrize("name, section", [pytest.param(*case, marks=pytest.mark.xfail(
    strict=True, reason="variational path through rhex's contact events")) if case in VARIATIONAL_DEFECT else case
    for case in JACOBIAN_CASES])
def test_variational_jacobian_matches_finite_differences(name, section):
    rm = lm.ReturnMap(name, section, params=JACOBIAN_PARAMS.get(name), rtol=1e-12, atol=1e-12)
    z = rm.default_guess()
    fd, err = lm.jacobian_fd(rm, z)
    var = lm.jacobian_variational(rm, z)
    assert fd.shape == var.shape == (rm.dim, rm.dim)
    scale = 1.0 + np.max(np.abs(var))
    assert np.max(np.abs(fd - var)) <= 5.0 * err + KINKED_FLOW_RTOL.get(name, 1e-7) * scale, (fd, var, err)
    assert np.max(np.abs(var - np.eye(rm.dim))) > 1e-3   # a map that does something


# -- outcomes of failed runs ----------------------------------------------------
def square_growth(t, x, p, dx):
    # x' = x^2 from x = 1 blows up at t = 1
    dx[0] = x[0] * x[0]


def square_growth_never(x, xe, tau, p):
    return -1.0


BLOWUP = lm.Model("blow-up", (), (lm.Mode("m", ("q",), square_growth,
                                          events=(lm.Event("never", square_growth_never, 1, target="m"),)),),
                  initial_mode="m", x0={"q": 1.0})


def test_event_limit_is_an_outcome(oscillator):
    traj = lm.simulate(oscillator, t_end=100.0, max_events=3)
    assert traj.outcome.status == "event_limit" and "max_events" in traj.outcome.message
    assert len(traj.events) == 3
    assert abs(traj.t_final - (math.pi / 2 + 2 * math.pi)) < 1e-8   # the third zero of cos


def test_step_too_small_is_an_outcome():
    traj = lm.simulate(BLOWUP, t_end=2.0)
    assert traj.outcome.status == "step_too_small", traj.outcome
    assert abs(traj.t_final - 1.0) < 1e-6           # stalls at the singularity at t = 1
    assert traj.x_final[0] > 1e5


def reciprocal_flow(t, x, p, dx):
    # 1 / q raises ZeroDivisionError at q = 0 (numba's Python error model)
    dx[0] = 1.0 / x[0]


RECIPROCAL = lm.Model("reciprocal", (), (lm.Mode("m", ("q",), reciprocal_flow,
                                                 events=(lm.Event("never", square_growth_never, 1, target="m"),)),),
                      initial_mode="m", x0={"q": 0.0})


def test_a_model_function_that_raises_is_an_error_not_garbage(capfd):
    # numba prints and swallows an exception in a C callback and returns
    # what the function had written: the run must not come back as a result
    with pytest.raises(lm.CallbackError, match=r"raised ZeroDivisionError: division by zero \((once|\d+ times)\)"):
        lm.simulate(RECIPROCAL, t_end=1.0)
    assert "Exception ignored" not in capfd.readouterr().err   # reported once, by the error, not printed
    assert lm.simulate(RECIPROCAL, {"q": 1.0}, t_end=0.1).outcome.ok   # the same model where it is defined


def test_nonfinite_is_an_outcome():
    # fixed steps of 0.3 overflow to infinity instead of shrinking
    traj = lm.simulate(BLOWUP, t_end=2.0, method="rk4", h=0.3)
    assert traj.outcome.status == "nonfinite", traj.outcome
    assert np.all(np.isfinite(traj.x[:, 0]))           # the bad step is not recorded
    assert traj.t_final < 2.0


# -- model-definition and code-generation contract errors --------------------------
def contract_flow(t, x, p, dx):
    dx[0] = 1.0


def contract_gap(x, xe, tau, p):
    return x[0] - 1.0


def contract_uses_undeclared(t, x, p, dx):
    dx[0] = undeclared_rate(x[0])  # noqa: F821 - the error under test


def undeclared_rate(q):
    return -q


def _reserved_flow(t, x, p, dx):
    dx[0] = 0.0


def _one_mode(flow=contract_flow, events=(), **kw):
    return lm.Model("contract", (), (lm.Mode("m", ("q",), flow, events=events),), initial_mode="m",
                    x0={"q": 0.0}, **kw)


@pytest.mark.parametrize("build,message", [
    (lambda: lm.Model("c", (), (lm.Mode("m", ("q",), contract_flow), lm.Mode("m", ("q",), contract_flow))),
     "duplicate mode names"),
    (lambda: lm.Model("c", (lm.Param("a", 1.0), lm.Param("a", 2.0)), (lm.Mode("m", ("q",), contract_flow),)),
     "duplicate parameter names"),
    (lambda: _one_mode(events=(lm.Event("e", contract_gap, 2, target="m"),)), "direction must be -1, 0 or +1"),
    (lambda: _one_mode(events=(lm.Event("e", contract_gap, 1, target="nowhere"),)), "targets unknown mode 'nowhere'"),
    (lambda: lm.Model("c", (), (lm.Mode("a", ("q",), contract_flow, events=(lm.Event("e", contract_gap, 1, target="b"),)),
                                lm.Mode("b", ("q", "v"), contract_flow))), "needs a transition map"),
    (lambda: _one_mode(events=(lm.Event("e", contract_gap, 1, target="m", terminal="x"),)), "not both"),
    (lambda: lm.Model("c", (), (lm.Mode("m", ("q",), contract_flow, closed_form=contract_flow),)),
     "closed_form needs closed_form_step"),
    (lambda: lm.Model("c", (), (lm.Mode("m", ("q",), contract_flow, symmetry=(1.0, -1.0)),)), "needs 1 signs"),
    (lambda: _one_mode(events=(lm.Event("down", contract_gap, -1, terminal="fell"),),
                       sections=(lm.Section("s", "m", "down", ("q",), contract_flow, contract_flow),)),
     "is terminal"),
    (lambda: _one_mode(sections=(lm.Section("s", "m", "nope", ("q",), contract_flow, contract_flow),)),
     "has no event 'nope'"),
    (lambda: _one_mode(no_gait_reason="two\nlines"), "one non-empty line"),
])
def test_model_definition_errors(build, message):
    with pytest.raises(lm.ModelError, match=re.escape(message)):
        build()


@pytest.mark.parametrize("flow,message", [
    (lambda t, x, p, dx: None, "'<lambda>' is reserved or invalid"),
    (_reserved_flow, "reserved or invalid"),
    (contract_uses_undeclared, "list it in the model's helpers"),
])
def test_code_generation_errors(flow, message):
    model = _one_mode(flow=flow)
    with pytest.raises(lm.ModelError, match=re.escape(message)):
        lm.simulate(model, t_end=0.1)


def test_two_functions_with_one_name_are_refused():
    def contract_gap(x, xe, tau, p):   # same name, other body
        return x[0] - 2.0

    model = _one_mode(flow=contract_flow, events=(
        lm.Event("a", globals()["contract_gap"], 1, target="m"), lm.Event("b", contract_gap, 1, target="m")))
    with pytest.raises(lm.ModelError, match="both named 'contract_gap'"):
        lm.simulate(model, t_end=0.1)


# -- determinism -------------------------------------------------------------------
DETERMINISM = """
import locomotor as lm
rm = lm.ReturnMap("slip", "apex")
fp = lm.find_fixed_point(rm, [1.0])
tr = lm.simulate("simplest-walker", section="heelstrike", crossings=3)
print(fp.z[0].hex(), float(fp.period).hex(), float(tr.t_final).hex(), *[float(v).hex() for v in tr.x_final])
"""


def test_same_bits_in_two_processes():
    outs = [subprocess.run([sys.executable, "-c", DETERMINISM], capture_output=True, text=True, check=True).stdout
            for _ in range(2)]
    assert outs[0] == outs[1] and len(outs[0].split()) == 7


# -- the CLI end to end ------------------------------------------------------------
def test_demo_through_the_cli(tmp_path):
    png = tmp_path / "gait.png"
    res = CliRunner().invoke(main, ["demo", "--plot", str(png), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["verdict"] == "stable" and abs(out["fixed_point"]["apex_height_m"] - 0.9402671443) < 1e-8
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    text = CliRunner().invoke(main, ["demo", "--plot", str(png)]).stdout
    # the stable gait's characteristic time in words, never as a bare negative number
    assert "decays by a factor e in 0.1384 s" in text and "characteristic time -" not in text


def test_reproduce_through_the_cli(tmp_path):
    res = CliRunner().invoke(main, ["reproduce", "dilmac-ch2", "--out-dir", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "0.0040" in res.output and "stable" in res.output
    listing = CliRunner().invoke(main, ["reproduce", "--list"])
    assert listing.exit_code == 0 and "dilmac-ch2" in listing.output
