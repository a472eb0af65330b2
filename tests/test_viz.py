"""Animations and notebook views: frames at uniform times from the dense
output, the HTML player's content, the files the renderer writes, the
`animate` command's exit codes, and the numbers in the rich reprs."""
import json
import re
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

import locomotor as lm
from locomotor import viz
from locomotor.cli import main
from locomotor.viz import Circle, Spring


@pytest.fixture(scope="module")
def slip_run():
    return lm.simulate("slip", section="apex", crossings=2)


@pytest.fixture(scope="module")
def slip_frames(slip_run):
    return viz.frames(slip_run, fps=40, speed=0.5)


def body_center(scene):
    return next(s for s in scene if isinstance(s, Circle) and s.fill == "#4a78c2").center


def test_frames_are_uniform_in_time_and_cover_the_run(slip_run, slip_frames):
    fr = slip_frames
    assert np.allclose(np.diff(fr.times), 0.5 / 40, rtol=0, atol=1e-12)
    assert fr.times[0] == slip_run.t[0] and fr.times[-1] <= slip_run.t_final < fr.times[-1] + 0.5 / 40
    assert len(fr) == len(fr.scenes) == len(fr.modes) == len(fr.states)
    assert fr.dims == 2 and fr.views == ("side",)
    assert [name for _, name in fr.events] == [e.name for e in slip_run.events]


def test_a_frame_between_two_steps_is_the_dense_state_not_a_step_point(slip_run, slip_frames):
    fr = slip_frames
    # a frame strictly inside a step, in stance (no closed form: the integrator's dense output)
    k = next(k for k, t in enumerate(fr.times) if fr.modes[k] == "stance" and not np.any(slip_run.t == t))
    t = fr.times[k]
    i = np.searchsorted(slip_run.t, t) - 1
    assert slip_run.t[i] < t < slip_run.t[i + 1]
    x, mode = slip_run.sample([t])
    assert slip_run.mode_names[mode[0]] == "stance"
    assert body_center(fr.scenes[k]) == pytest.approx((x[0, 0], x[0, 1]), abs=1e-12)
    step_point = slip_run.x[i, :2]
    assert np.max(np.abs(np.array(body_center(fr.scenes[k])) - step_point)) > 1e-4


def test_flight_frames_follow_the_ballistic_parabola_from_liftoff(slip_run, slip_frames):
    g = slip_run.model.as_param_vector(slip_run.params).g
    liftoff = next(e for e in slip_run.events if e.name == "liftoff")
    after = [k for k, t in enumerate(slip_frames.times) if t > liftoff.t and slip_frames.modes[k] == "flight"]
    assert len(after) > 3
    for k in after[:3]:
        tau = slip_frames.times[k] - liftoff.t
        x0, y0, vx, vy = liftoff.x_after
        assert body_center(slip_frames.scenes[k]) == pytest.approx(
            (x0 + vx * tau, y0 + vy * tau - 0.5 * g * tau * tau), abs=1e-9)


def test_frames_json_holds_every_frame_as_plain_shapes(slip_frames):
    data = slip_frames.to_json()
    assert {"fps", "speed", "times", "modes", "events", "dims", "bounds", "frames"} <= set(data)
    assert len(data["frames"]) == len(slip_frames) == len(data["times"]) == len(data["window"])
    kinds = {s["kind"] for scene in data["frames"] for s in scene}
    assert kinds == {"ground", "spring", "circle"}
    json.dumps(data, allow_nan=False)
    lo, hi = data["bounds"]["x"]
    assert all(lo <= a <= b <= hi for a, b in data["window"])


def test_html_player_is_self_contained_and_carries_the_frames(slip_frames):
    frag = viz.html_player(slip_frames, element_id="run-1")
    assert re.search(r'<div class="lm-player" id="run-1" data-frame="0"', frag)
    assert not re.search(r"https?://", frag) and "<script src" not in frag
    payload = re.search(r'<script type="application/json" class="lm-frames">(.*?)</script>', frag, re.S).group(1)
    assert json.loads(payload.replace("<\\/", "</")) == json.loads(json.dumps(slip_frames.to_json()))
    assert 'getElementById("run-1")' in frag and "data-frame" in frag
    page = viz.html_page(slip_frames, "SLIP <gait>")
    assert page.startswith("<!DOCTYPE html>") and "<title>SLIP &lt;gait&gt;</title>" in page
    assert not re.search(r"https?://", page)


def test_gif_has_one_image_per_frame_at_the_frame_rate(tmp_path, slip_run):
    fr = viz.frames(slip_run, fps=25, speed=2.0)
    path = viz.save_animation(fr, str(tmp_path / "slip.gif"), dpi=40)
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == len(fr)
        assert im.info["duration"] == 40


def test_trajectory_animate_plays_inline(slip_run):
    anim = slip_run.animate(fps=20)
    assert len(anim) == len(viz.frames(slip_run, fps=20))
    assert 'class="lm-player"' in anim._repr_html_()


def test_rhex_is_shown_in_two_orthographic_views():
    traj = lm.simulate("rhex", t_end=0.1)
    fr = viz.frames(traj, fps=50)
    assert fr.dims == 3 and fr.views == ("side", "top")
    lls = viz.frames(lm.simulate("lls", section="touchdown", crossings=1), fps=100)
    assert lls.dims == 3 and lls.views == ("top",)


def test_bad_shapes_and_options_are_model_errors(slip_run):
    with pytest.raises(lm.ModelError, match="Spring.coils"):
        Spring((0, 0), (1, 1), coils=0)
    with pytest.raises(lm.ModelError, match="Circle.radius"):
        Circle((0, 0), -1.0)
    with pytest.raises(lm.ModelError, match="coordinates"):
        Circle((0, 0, 0, 0), 1.0)
    with pytest.raises(lm.ModelError, match="fps"):
        viz.frames(slip_run, fps=0)
    with pytest.raises(lm.ModelError, match="views"):
        viz.frames(slip_run, views=("oblique",))
    with pytest.raises(lm.ModelError, match="at most"):
        viz.frames(slip_run, fps=240, speed=1e-4)


@pytest.fixture(scope="module")
def run():
    runner = CliRunner()
    return lambda *args: runner.invoke(main, list(args))


def test_animate_writes_html_and_gif(run, tmp_path):
    res = run("animate", "slip", "--crossings", "1", "--fps", "20", "--out", str(tmp_path / "a" / "slip.html"))
    assert res.exit_code == 0, res.output
    text = (tmp_path / "a" / "slip.html").read_text()
    assert 'class="lm-player"' in text and not re.search(r"https?://", text)
    res = run("animate", "simplest-walker", "--t-end", "2", "--fps", "10", "--speed", "1", "--out",
              str(tmp_path / "w.gif"))
    assert res.exit_code == 0, res.output
    from PIL import Image

    with Image.open(tmp_path / "w.gif") as im:
        assert im.n_frames == 21


def test_animate_plays_a_short_run_slowed_to_about_four_seconds(run, tmp_path):
    """Three SLIP strides from the default start last 0.93 s: by default they play in 4 s (81 frames at
    20 fps), not in 0.93 s."""
    import json

    from PIL import Image

    res = run("animate", "slip", "--fps", "20", "--json", "--out", str(tmp_path / "s.gif"))
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert 0.9 < out["t_final"] < 1.0 and out["speed"] == pytest.approx(out["t_final"] / 4.0)
    with Image.open(tmp_path / "s.gif") as im:
        assert im.n_frames == out["frames"] == 81
        shown = sum(im.seek(k) or im.info["duration"] for k in range(im.n_frames))
    assert 3900 <= shown <= 4200   # milliseconds of playback
    # a long run plays in real time, never faster
    from locomotor.viz.frames import playback_speed

    assert playback_speed(60.0) == 1.0 and playback_speed(0.76) == pytest.approx(0.19)


def test_animate_a_fall_animates_what_it_has_and_exits_3(run, tmp_path):
    res = run("animate", "slip", "-p", "alpha=30", "--fps", "20", "--out", str(tmp_path / "fell.html"))
    assert res.exit_code == 3
    assert "fell" in res.output and "animated up to" in res.output
    assert (tmp_path / "fell.html").exists()
    runner = CliRunner(mix_stderr=False) if "mix_stderr" in CliRunner.__init__.__code__.co_varnames else CliRunner()
    res = runner.invoke(main, ["animate", "slip", "-p", "alpha=30", "--fps", "20", "--json",
                               "--out", str(tmp_path / "fell2.html")])
    out = json.loads(res.stdout)
    assert res.exit_code == 3 == out["exit_code"] and out["outcome"]["status"] == "fell"
    traj = lm.simulate("slip", params={"alpha": 30.0}, section="apex", crossings=3)
    assert out["t_final"] == traj.t_final and out["frames"] == len(viz.frames(traj, fps=20))


@pytest.mark.parametrize("args, message", [
    (("--out", "x.txt"), "unknown animation format"),
    (("--crossings", "2", "--t-end", "1", "--out", "x.gif"), "not both"),
    (("--section", "apex", "--t-end", "1", "--out", "x.gif"), "--section"),
    (("--fps", "0", "--out", "x.gif"), "--fps"),
    (("-p", "alpha=120", "--out", "x.gif"), "alpha"),
    (("--t-end", "1e6", "--out", "x.gif"), "at most"),
])
def test_animate_bad_input_is_one_line_and_exit_2(run, args, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = run("animate", "slip", *args)
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and message in lines[0]
    assert not list(tmp_path.iterdir())


def test_animate_mp4_needs_ffmpeg(run, tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    res = run("animate", "slip", "--out", str(tmp_path / "x.mp4"))
    assert res.exit_code == 2 and "ffmpeg" in res.output


# ---------------------------------------------------------------- notebook views
def test_fixed_point_and_stability_reprs_show_their_numbers():
    rm = lm.ReturnMap("slip", "apex")
    fp = lm.find_fixed_point(rm, [1.0])
    page = fp._repr_html_()
    assert f"{fp.z[0]:.12g}" in page and "converged" in page and f"{fp.iterations}" in page
    st = lm.stability(rm, fp)
    page = st._repr_html_()
    assert st.verdict == "stable" and ">stable<" in page
    assert f"{st.eigenvalues[0].real:.10g}" in page and st.characteristic_time < 0
    assert f"{-st.characteristic_time:.6g} time units (a perturbation along the slowest mode decays" in page
    assert "<svg" in page and not re.search(r"https?://", page)


def test_trajectory_repr_shows_outcome_events_and_final_state(slip_run):
    page = slip_run._repr_html_()
    assert "completed" in page and f"{slip_run.t_final:.10g}" in page
    assert f"liftoff {len(slip_run.events_named('liftoff'))}" in page
    assert f"y = {slip_run.x_final[1]:.8g}" in page and "<svg" in page


def test_continuation_and_sweep_reprs_show_their_numbers():
    rm = lm.ReturnMap("simplest-walker", params={"gamma": 0.009})
    res = lm.continuation(rm, "gamma", 0.009, 0.0105, [0.2, -0.2], max_points=6)
    page = res._repr_html_()
    assert f"{len(res.points)} ({int(np.sum(res.stable))} stable)" in page
    assert f"{float(np.max(res.params)):.8g}" in page and "<svg" in page
    ds = lm.sweep("slip", {"k": [18000.0, 20000.0], "alpha": [67.0, 68.0]}, guess=[0.97], t_max=5.0,
                  executor="serial", progress=False)
    page = ds.locomotor._repr_html_()
    stable = int(np.sum(ds["verdict"].values == 0))
    assert "4 of 4" in page and f"<td style='border: 1px solid #ddd; padding: 2px 8px; text-align: left;'>{stable}</td>" in page
    assert "<svg" in page and not re.search(r"https?://", page)


def test_a_run_that_went_non_finite_is_drawn_up_to_its_last_finite_state(slip_run):
    import dataclasses

    broken = dataclasses.replace(slip_run)
    real_sample = slip_run.sample

    def sample(times):
        x, mode = real_sample(times)
        x[len(times) // 2:] = np.nan
        return x, mode

    broken.sample = sample
    fr = viz.frames(broken, fps=40)
    full = viz.frames(slip_run, fps=40)
    assert len(fr) == len(full) // 2
    assert fr.scenes == full.scenes[: len(fr)]


def test_png_overlays_every_frame_fainter_first_and_the_ground_once(tmp_path, slip_run):
    from matplotlib.patches import Circle as CirclePatch

    from locomotor.viz.render import snapshot_figure

    fr = viz.frames(slip_run, fps=10, speed=1.0)
    fig = snapshot_figure(fr, dpi=40)
    ax = fig.axes[0]
    bodies = [a for a in ax.patches if isinstance(a, CirclePatch) and a.get_facecolor()[:3] ==
              pytest.approx((0x4a / 255, 0x78 / 255, 0xc2 / 255))]
    assert len(bodies) == len(fr) > 2
    alphas = [b.get_alpha() for b in bodies]
    assert alphas[0] == pytest.approx(0.2) and alphas[-1] == pytest.approx(1.0)
    assert np.all(np.diff(alphas) > 0)
    centres = np.array([b.center for b in bodies])
    assert centres[:, 0] == pytest.approx([body_center(s)[0] for s in fr.scenes])
    ground_lines = [a for a in ax.lines if a.get_zorder() == 2 and len(a.get_xdata()) == 2 and a.get_linewidth() == 2]
    assert len(ground_lines) == 1
    path = viz.save_animation(fr, str(tmp_path / "slip.png"))
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
