"""A self-contained HTML player for :class:`~locomotor.viz.frames.Frames`.

The fragment holds the frames' JSON and a small script that draws them on
canvases (one per view) with play/pause, a scrubber and an overlay of the
time, the mode and the last event.  Nothing is fetched from the network, so
a page works offline and keeps working as long as browsers draw canvases.
The root element (class ``lm-player``) carries the index of the frame on
show in its ``data-frame`` attribute.
"""
from __future__ import annotations

import html
import json
import uuid

from .frames import Frames

__all__ = ["html_player", "html_page", "PLAYER_SCRIPT"]

# One copy per fragment, so that a fragment pasted anywhere (a notebook
# cell, a report section) plays on its own.
PLAYER_SCRIPT = r"""
(function (root) {
  var data = JSON.parse(root.querySelector("script.lm-frames").textContent);
  var n = data.frames.length, fps = data.fps, frame = 0, playing = false, t0 = 0, f0 = 0;
  var axes = {side: [0, 2], top: [0, 1], front: [1, 2]}, axisName = ["x", "y", "z"];
  var button = root.querySelector(".lm-play"), scrub = root.querySelector(".lm-scrub");
  var overlay = root.querySelector(".lm-overlay"), holder = root.querySelector(".lm-views");
  var width = Math.max(240, Math.min(720, holder.clientWidth || 640));
  scrub.max = String(n - 1);
  function p3(p) { return p.length === 2 ? [p[0], 0, p[1]] : p; }
  var views = data.views.map(function (name) {
    var ax = axes[name], c = document.createElement("canvas");
    var hw = data.window.length ? data.window[0][1] - data.window[0][0] : 1;
    var hr = name === "front" ? data.bounds.y : (data.window.length ? [0, hw] : data.bounds.x);
    var vr = data.bounds[axisName[ax[1]]], hSpan = hr[1] - hr[0], vSpan = vr[1] - vr[0];
    var height = Math.max(120, Math.min(420, Math.round(width * vSpan / hSpan)));
    var scale = Math.min(width / hSpan, height / vSpan);
    c.width = width; c.height = height; c.className = "lm-view lm-view-" + name;
    c.style.display = "block"; c.style.border = "1px solid #ddd"; c.style.marginBottom = "4px";
    holder.appendChild(c);
    return {name: name, ax: ax, canvas: c, ctx: c.getContext("2d"), scale: scale,
            vMid: (vr[0] + vr[1]) / 2, fixedH: name === "front" ? hr : null};
  });
  function zigzag(ctx, a, b, coils, r) {
    var dx = b[0] - a[0], dy = b[1] - a[1], len = Math.sqrt(dx * dx + dy * dy);
    ctx.moveTo(a[0], a[1]);
    if (len < 1e-9) { return; }
    var ux = dx / len, uy = dy / len, nx = -uy, ny = ux, m = 2 * coils;
    var lead = 0.15 * len, body = len - 2 * lead;
    ctx.lineTo(a[0] + ux * lead, a[1] + uy * lead);
    for (var i = 0; i < m; i++) {
      var s = lead + body * (i + 0.5) / m, side = (i % 2 ? -1 : 1) * r;
      ctx.lineTo(a[0] + ux * s + nx * side, a[1] + uy * s + ny * side);
    }
    ctx.lineTo(b[0] - ux * lead, b[1] - uy * lead);
    ctx.lineTo(b[0], b[1]);
  }
  function drawView(v, k) {
    var ctx = v.ctx, W = v.canvas.width, H = v.canvas.height, s = v.scale;
    var h = v.fixedH || (data.window.length ? data.window[k] : data.bounds.x);
    var hMid = (h[0] + h[1]) / 2;
    function px(p) { var q = p3(p); return [W / 2 + (q[v.ax[0]] - hMid) * s, H / 2 - (q[v.ax[1]] - v.vMid) * s]; }
    ctx.clearRect(0, 0, W, H);
    ctx.lineJoin = "round"; ctx.lineCap = "round";
    data.frames[k].forEach(function (sh) {
      ctx.beginPath();
      ctx.strokeStyle = sh.color || "black"; ctx.lineWidth = sh.width || 1.5;
      if (sh.kind === "ground") {
        if (v.name !== "side") { return; }
        var xa = hMid - W / (2 * s), xb = hMid + W / (2 * s), tn = Math.tan(sh.slope);
        var a = px([xa, sh.offset + xa * tn]), b = px([xb, sh.offset + xb * tn]);
        ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.lineTo(b[0], H); ctx.lineTo(a[0], H);
        ctx.closePath(); ctx.fillStyle = "#e8e2d8"; ctx.fill();
        ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.lineWidth = 2; ctx.stroke();
        // hatch marks fixed in the world show the motion when the camera follows
        var raw = (xb - xa) / 10, base = Math.pow(10, Math.floor(Math.log10(raw))), step = base;
        [1, 2, 5, 10].forEach(function (m) { if (Math.abs(m * base - raw) < Math.abs(step - raw)) { step = m * base; } });
        ctx.beginPath(); ctx.lineWidth = 1;
        for (var k = Math.ceil(xa / step); k * step <= xb; k++) {
          var h0 = px([k * step, sh.offset + k * step * tn]), h1 = px([k * step - 0.4 * step, sh.offset + k * step * tn - 0.4 * step]);
          ctx.moveTo(h0[0], h0[1]); ctx.lineTo(h1[0], h1[1]);
        }
        ctx.stroke();
        return;
      }
      if (sh.kind === "line" || sh.kind === "polygon") {
        sh.points.forEach(function (p, i) { var q = px(p); if (i) { ctx.lineTo(q[0], q[1]); } else { ctx.moveTo(q[0], q[1]); } });
        if (sh.kind === "polygon") { ctx.closePath(); if (sh.fill) { ctx.fillStyle = sh.fill; ctx.fill(); } }
      } else if (sh.kind === "circle") {
        var c = px(sh.center);
        ctx.arc(c[0], c[1], Math.max(1, sh.radius * s), 0, 2 * Math.PI);
        if (sh.fill) { ctx.fillStyle = sh.fill; ctx.fill(); }
      } else if (sh.kind === "spring") {
        zigzag(ctx, px(sh.start), px(sh.end), sh.coils, sh.radius * s);
      }
      ctx.stroke();
    });
  }
  function lastEvent(t) {
    var last = null;
    for (var i = 0; i < data.events.length && data.events[i][0] <= t + 1e-12; i++) { last = data.events[i]; }
    return last;
  }
  function show(k) {
    frame = ((k % n) + n) % n;
    views.forEach(function (v) { drawView(v, frame); });
    var t = data.times[frame], e = lastEvent(t);
    overlay.textContent = "t = " + t.toFixed(3) + "   mode: " + data.modes[frame] +
      "   last event: " + (e ? e[1] + " (t = " + e[0].toFixed(3) + ")" : "none");
    scrub.value = String(frame);
    root.setAttribute("data-frame", String(frame));
  }
  function tick(now) {
    if (!playing) { return; }
    show(f0 + Math.floor((now - t0) * fps / 1000));
    window.requestAnimationFrame(tick);
  }
  function play() {
    playing = true; button.textContent = "pause"; t0 = performance.now(); f0 = frame;
    window.requestAnimationFrame(tick);
  }
  function pause() { playing = false; button.textContent = "play"; }
  button.addEventListener("click", function () { if (playing) { pause(); } else { play(); } });
  scrub.addEventListener("input", function () { pause(); show(parseInt(scrub.value, 10)); });
  show(0);
  if (root.getAttribute("data-autoplay") === "true" && n > 1) { play(); }
})(document.getElementById(__ROOT_ID__));
"""


def html_player(frames: Frames, element_id: str | None = None, autoplay: bool = True) -> str:
    """A self-contained HTML fragment that plays ``frames`` (see the module
    docstring); ``element_id`` is the id of its root element (default: a
    fresh unique one).

    Parameters
    ----------
    frames : Frames
        The animation (:func:`~locomotor.viz.frames`).
    element_id : str, optional
        The id of the root element.
    autoplay : bool, optional
        Start playing when shown.

    Returns
    -------
    str
        HTML with its own script and styles, needing nothing online.
    """
    element_id = element_id or f"lm-player-{uuid.uuid4().hex[:12]}"
    payload = json.dumps(frames.to_json(), separators=(",", ":"), allow_nan=False)
    # "</" would end the script element early
    payload = payload.replace("</", "<\\/")
    title = html.escape(f"{frames.model}: {len(frames)} frames, {frames.speed:g} model time units "
                        "per second of playback")
    script = PLAYER_SCRIPT.replace("__ROOT_ID__", json.dumps(element_id))
    return (
        f'<div class="lm-player" id="{html.escape(element_id)}" data-frame="0" '
        f'data-frames="{len(frames)}" data-autoplay="{"true" if autoplay else "false"}" '
        f'style="font-family: sans-serif; font-size: 13px; max-width: 724px;">\n'
        f'<div class="lm-title" style="color: #555;">{title}</div>\n'
        f'<div class="lm-views"></div>\n'
        f'<div class="lm-controls"><button type="button" class="lm-play">play</button> '
        f'<input type="range" class="lm-scrub" min="0" max="{max(0, len(frames) - 1)}" value="0" '
        f'step="1" style="width: 60%; vertical-align: middle;" aria-label="frame"></div>\n'
        f'<div class="lm-overlay" style="font-family: monospace; white-space: pre;"></div>\n'
        f'<script type="application/json" class="lm-frames">{payload}</script>\n'
        f"<script>{script}</script>\n"
        f"</div>"
    )


def html_page(frames: Frames, title: str) -> str:
    """A whole standalone HTML page holding one :func:`html_player`.

    Parameters
    ----------
    frames : Frames
        The animation.
    title : str
        The page's title.

    Returns
    -------
    str
    """
    t = html.escape(title)
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{t}</title>\n</head>\n<body style=\"margin: 16px;\">\n<h1 style=\"font-family: sans-serif; "
        f"font-size: 18px;\">{t}</h1>\n{html_player(frames)}\n</body>\n</html>\n"
    )
