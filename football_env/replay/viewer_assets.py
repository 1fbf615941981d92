"""The HTML, CSS and JavaScript of the replay viewer page (`football_env.replay.viewer` fills
it in).

A Python string rather than a package data file, so that it ships with the package as it is.
`__TITLE__` is replaced by the escaped page title and `__MATCH_JSON__` by the match data
(`viewer.viewer_data`, with every `<` escaped). The drawing follows `football_env.replay.render`:
`toCanvas` is `render.world_to_pixel`, and every colour and size comes from the data.

DOM contract (the tests and `viewer.py` name these ids): `#pitch` the canvas, with
`data-left`, `data-top` (its page position, CSS px) and `data-scale` (px per pitch unit) set
after each layout; `#score` "2 - 1"; `#step` "step t/T"; `#home-name`, `#away-name`; `#event`
a goal banner; the body's `data-frame` (the frame shown) and `data-playing` ("1" or "0").
"""

from __future__ import annotations

from typing import Final

TEMPLATE: Final = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>__TITLE__</title>
<style>
html, body { margin: 0; background: var(--header, #18181c); color: var(--text, #ebebeb);
  font: 14px/1.4 system-ui, "DejaVu Sans", "Liberation Sans", sans-serif; }
#app { margin: 0 auto; }
#stage { position: relative; }
#pitch { display: block; }
#header { position: absolute; left: 0; right: 0; top: 0; display: flex; align-items: center;
  justify-content: center; white-space: nowrap; font-weight: 600; pointer-events: none; }
#score { margin: 0 0.5em; font-variant-numeric: tabular-nums; }
#step { position: absolute; right: 0.6em; font-weight: 400; font-variant-numeric: tabular-nums; }
#event { position: absolute; left: 0.6em; letter-spacing: 0.08em; }
#controls { display: flex; align-items: center; gap: 6px; padding: 8px 6px 4px; }
#controls button, #controls select { background: #2c2c33; color: inherit; border: 1px solid #44444c;
  border-radius: 4px; font: inherit; padding: 2px 9px; cursor: pointer; }
#controls button:hover, #controls select:hover { background: #3a3a43; }
#play { min-width: 5.5em; }
#timeline { position: relative; flex: 1; height: 22px; margin: 0 6px; }
#scrub { position: absolute; left: 0; right: 0; top: 8px; width: 100%; margin: 0; height: 6px;
  -webkit-appearance: none; appearance: none; background: #44444c; border-radius: 3px; }
#scrub::-webkit-slider-thumb { -webkit-appearance: none; width: 14px; height: 14px;
  border-radius: 50%; background: var(--text, #ebebeb); cursor: pointer; }
#scrub::-moz-range-thumb { width: 14px; height: 14px; border: 0; border-radius: 50%;
  background: var(--text, #ebebeb); }
.tick { position: absolute; top: 0; width: 3px; height: 7px; margin-left: -1px;
  border-radius: 1px; cursor: pointer; }
#help { padding: 0 6px 8px; font-size: 12px; opacity: 0.65; }
kbd { font: inherit; border: 1px solid #55555d; border-radius: 3px; padding: 0 3px; }
</style>
</head>
<body data-frame="0" data-playing="0">
<div id="app">
  <div id="stage">
    <canvas id="pitch" width="880" height="672"></canvas>
    <div id="header">
      <span id="event"></span>
      <span id="home-name"></span><span id="score">0 - 0</span><span id="away-name"></span>
      <span id="step"></span>
    </div>
  </div>
  <div id="controls">
    <button id="first" title="first frame (Home)">&laquo;</button>
    <button id="back" title="step back (&larr;, shift: 10)">&lsaquo;</button>
    <button id="play" title="play / pause (space)">play</button>
    <button id="forward" title="step forward (&rarr;, shift: 10)">&rsaquo;</button>
    <button id="last" title="last frame (End)">&raquo;</button>
    <div id="timeline"><input id="scrub" type="range" min="0" max="0" value="0"
      aria-label="frame"><div id="ticks"></div></div>
    <select id="speed" title="speed (&uarr; / &darr;)" aria-label="speed"></select>
  </div>
  <div id="help"><kbd>space</kbd> play/pause &middot; <kbd>&larr;</kbd> <kbd>&rarr;</kbd> step
    (<kbd>shift</kbd> 10) &middot; <kbd>&uarr;</kbd> <kbd>&darr;</kbd> speed &middot;
    <kbd>Home</kbd> <kbd>End</kbd> &middot; open at a frame with <code>#step=N</code></div>
</div>
<noscript>This replay needs JavaScript.</noscript>
<script id="match-data" type="application/json">__MATCH_JSON__</script>
<script>
(function () {
  "use strict";
  const M = JSON.parse(document.getElementById("match-data").textContent);
  const D = M.draw, C = M.colours;
  const N_HOME = M.team_sizes[0], P = M.team_sizes[0] + M.team_sizes[1];
  const T = M.frames - 1;
  const HL = M.pitch.length / 2, HW = M.pitch.width / 2;
  const FRAME_W = M.pitch.length + 2 * D.margin;  // pitch units across the canvas
  const FRAME_H = M.pitch.width + 2 * D.margin + D.header_units;
  const SPEEDS = [0.25, 0.5, 1, 2, 4];
  const GOAL_BANNER_FRAMES = 20;

  const el = (id) => document.getElementById(id);
  const canvas = el("pitch"), ctx = canvas.getContext("2d");
  const background = document.createElement("canvas");
  const scrub = el("scrub"), speedSelect = el("speed"), playButton = el("play");
  let scale = 8, fixedScale = null, dpr = 1;
  let frame = 0, playing = false, timer = null, speed = 1, clock = 0, carry = 0;

  // World (x right, y up) to canvas CSS pixels: football_env.replay.render.world_to_pixel.
  function toCanvas(x, y) {
    return [(x + HL + D.margin) * scale, (D.header_units + D.margin + HW - y) * scale];
  }

  function player(k, p) {  // [x, y, heading] of player p in frame k
    const i = k * P + p;
    return [M.pos[2 * i] / M.pos_scale, M.pos[2 * i + 1] / M.pos_scale,
      M.heading[i] / M.heading_scale];
  }

  function box(g, x0, y0, x1, y1, fill, stroke, width) {
    const [c0, r0] = toCanvas(x0, y1), [c1, r1] = toCanvas(x1, y0);
    if (fill) { g.fillStyle = fill; g.fillRect(c0, r0, c1 - c0, r1 - r0); }
    if (stroke) {
      g.strokeStyle = stroke; g.lineWidth = width;
      g.strokeRect(c0 + width / 2, r0 + width / 2, c1 - c0 - width, r1 - r0 - width);
    }
  }

  function segment(g, x0, y0, x1, y1, colour, width) {
    const [c0, r0] = toCanvas(x0, y0), [c1, r1] = toCanvas(x1, y1);
    g.strokeStyle = colour; g.lineWidth = width; g.lineCap = "butt";
    g.beginPath(); g.moveTo(c0, r0); g.lineTo(c1, r1); g.stroke();
  }

  function disc(g, x, y, radius, fill, stroke, width) {
    const [c, r] = toCanvas(x, y);
    g.beginPath(); g.arc(c, r, radius * scale, 0, 2 * Math.PI);
    if (fill) { g.fillStyle = fill; g.fill(); }
    if (stroke) { g.strokeStyle = stroke; g.lineWidth = width; g.stroke(); }
  }

  function drawPitch(g) {  // the static part: surround, striped grass, lines, goals, header
    const line = Math.max(1, Math.round(D.line_width * scale));
    g.fillStyle = C.surround; g.fillRect(0, 0, FRAME_W * scale, FRAME_H * scale);
    box(g, -HL, -HW, HL, HW, C.grass);
    for (let k = 0, x = -HL; x < HL; k += 1, x += D.stripe_length) {
      if (k % 2) box(g, x, -HW, Math.min(x + D.stripe_length, HL), HW, C.stripe);
    }
    const halfGoal = M.pitch.goal_width / 2;
    for (const side of [-1, 1]) {
      const a = side * HL, b = side * (HL + D.goal_depth);
      box(g, Math.min(a, b), -halfGoal, Math.max(a, b), halfGoal, C.net, C.line, line);
    }
    box(g, -HL, -HW, HL, HW, null, C.line, line);
    segment(g, 0, -HW, 0, HW, C.line, line);
    disc(g, 0, 0, D.centre_circle_radius, null, C.line, line);
    disc(g, 0, 0, 0.4, C.line);
    g.fillStyle = C.header; g.fillRect(0, 0, FRAME_W * scale, Math.round(D.header_units * scale));
  }

  function drawFrame() {
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.drawImage(background, 0, 0);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const players = [];
    for (let p = 0; p < P; p += 1) players.push(player(frame, p));
    const colour = (p) => C.teams[p < N_HOME ? 0 : 1];
    const legWidth = Math.max(1, Math.round(D.leg_width * scale));
    const lineWidth = Math.max(1, Math.round(D.line_width * scale));
    const leg = M.pitch.leg_length;
    players.forEach(([x, y, h], p) => {
      const lx = -Math.sin(h) * leg, ly = Math.cos(h) * leg;  // along the player's left
      segment(ctx, x - lx, y - ly, x + lx, y + ly, colour(p), legWidth);
    });
    players.forEach(([x, y], p) => disc(ctx, x, y, M.pitch.radius, colour(p), C.outline, 1));
    players.forEach(([x, y, h]) => {
      const fx = Math.cos(h), fy = Math.sin(h);
      segment(ctx, x + D.facing_from * fx, y + D.facing_from * fy,
        x + D.facing_to * fx, y + D.facing_to * fy, C.facing, lineWidth);
    });
    if (scale >= 5) {  // shirt numbers, 1..n per team
      ctx.fillStyle = C.number; ctx.textAlign = "center"; ctx.textBaseline = "middle";
      ctx.font = "bold " + Math.round(1.1 * scale) + "px system-ui, 'DejaVu Sans', sans-serif";
      players.forEach(([x, y], p) => {
        const [c, r] = toCanvas(x, y);
        ctx.fillText(String(p < N_HOME ? p + 1 : p - N_HOME + 1), c, r + 0.5);
      });
    }
    const ball = [M.ball[2 * frame] / M.pos_scale, M.ball[2 * frame + 1] / M.pos_scale];
    disc(ctx, ball[0], ball[1], M.pitch.radius, C.ball, C.outline, 1);
    showHeader();
  }

  function showHeader() {
    el("score").textContent = M.score[2 * frame] + " - " + M.score[2 * frame + 1];
    el("step").textContent = "step " + (M.start_step + frame) + "/" + M.episode_length;
    const goal = M.goals.filter(([s]) => s <= frame && frame < s + GOAL_BANNER_FRAMES).pop();
    const banner = el("event");
    banner.textContent = goal ? "GOAL " + M.team_names[goal[1]] : "";
    banner.style.color = goal ? C.teams[goal[1]] : "";
    scrub.value = String(frame);
    document.body.dataset.frame = String(frame);
  }

  function layout() {
    const below = el("controls").offsetHeight + el("help").offsetHeight;
    const fit = Math.min((window.innerWidth - 16) / FRAME_W,
      (window.innerHeight - below - 16) / FRAME_H);
    scale = fixedScale || Math.max(2, Math.floor(fit * 2) / 2);  // whole CSS pixels
    dpr = window.devicePixelRatio || 1;
    const w = FRAME_W * scale, h = FRAME_H * scale;
    for (const c of [canvas, background]) {
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
    }
    canvas.style.width = w + "px"; canvas.style.height = h + "px";
    el("app").style.width = w + "px";
    const header = el("header"), headerHeight = Math.round(D.header_units * scale);
    header.style.height = headerHeight + "px";
    header.style.fontSize = Math.max(8, Math.round(0.6 * headerHeight)) + "px";
    const g = background.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    drawPitch(g);
    const rect = canvas.getBoundingClientRect();
    canvas.dataset.left = String(rect.left + window.scrollX);
    canvas.dataset.top = String(rect.top + window.scrollY);
    canvas.dataset.scale = String(scale);
    drawFrame();
  }

  function seek(k) {
    frame = Math.max(0, Math.min(T, Math.round(Number(k) || 0)));
    drawFrame();
  }

  // Playback runs on timers against the clock (frames due = elapsed time x fps x speed).
  function setPlaying(on) {
    if (on && frame >= T) seek(0);
    playing = on && T > 0; carry = 0; clock = performance.now();
    if (timer !== null) { clearTimeout(timer); timer = null; }
    playButton.textContent = playing ? "\\u275a\\u275a pause" : "\\u25b6 play";
    document.body.dataset.playing = playing ? "1" : "0";
    if (playing) timer = setTimeout(tick, 1000 / (M.fps * speed));
  }

  function tick() {
    timer = null;
    const now = performance.now();
    carry += (now - clock) / 1000 * M.fps * speed; clock = now;
    const due = Math.floor(carry);
    if (due > 0) {
      carry -= due; seek(frame + due);
      if (frame >= T) { setPlaying(false); return; }
    }
    timer = setTimeout(tick, Math.max(4, (1 - carry) * 1000 / (M.fps * speed)));
  }

  function step(n) { setPlaying(false); seek(frame + n); }

  function setSpeed(s) {
    speed = SPEEDS.includes(s) ? s : 1;
    speedSelect.value = String(speed);
    if (playing) setPlaying(true);  // restart the clock at the new speed
  }

  function applyHash() {
    const query = new URLSearchParams(window.location.hash.slice(1));
    const forced = Number(query.get("scale"));
    fixedScale = forced > 0 ? forced : null;
    if (query.has("speed")) setSpeed(Number(query.get("speed")));
    layout();
    if (query.has("step")) {
      seek(query.get("step"));
      setPlaying(query.get("paused") === "0");
    } else {
      setPlaying(query.get("paused") !== "1");
    }
  }

  function setUp() {
    const style = document.documentElement.style;
    style.setProperty("--header", C.header); style.setProperty("--text", C.text);
    el("home-name").textContent = M.team_names[0]; el("home-name").style.color = C.teams[0];
    el("away-name").textContent = M.team_names[1]; el("away-name").style.color = C.teams[1];
    scrub.max = String(T);
    for (const s of SPEEDS) {
      const option = document.createElement("option");
      option.value = String(s); option.textContent = s + "\\u00d7";
      speedSelect.appendChild(option);
    }
    setSpeed(1);
    const ticks = el("ticks");
    for (const [s, team] of M.goals) {
      const tick = document.createElement("div");
      tick.className = "tick";
      tick.style.left = "calc(7px + (100% - 14px) * " + (T > 0 ? s / T : 0) + ")";
      tick.style.background = C.teams[team];
      tick.title = M.team_names[team] + " goal, step " + (M.start_step + s);
      tick.addEventListener("click", () => { setPlaying(false); seek(s); });
      ticks.appendChild(tick);
    }
    playButton.addEventListener("click", () => setPlaying(!playing));
    el("back").addEventListener("click", () => step(-1));
    el("forward").addEventListener("click", () => step(1));
    el("first").addEventListener("click", () => step(-T));
    el("last").addEventListener("click", () => step(T));
    scrub.addEventListener("input", () => { setPlaying(false); seek(scrub.value); });
    speedSelect.addEventListener("change", () => setSpeed(Number(speedSelect.value)));
    document.addEventListener("keydown", (event) => {
      if (event.target instanceof HTMLSelectElement) return;
      const jump = event.shiftKey ? 10 : 1, at = SPEEDS.indexOf(speed);
      const actions = {
        " ": () => setPlaying(!playing),
        ArrowLeft: () => step(-jump),
        ArrowRight: () => step(jump),
        ArrowUp: () => setSpeed(SPEEDS[Math.min(SPEEDS.length - 1, at + 1)]),
        ArrowDown: () => setSpeed(SPEEDS[Math.max(0, at - 1)]),
        Home: () => step(-T),
        End: () => step(T),
      };
      const action = actions[event.key];
      if (action) { event.preventDefault(); action(); }
    }, true);
    document.addEventListener("keyup", (event) => {  // no second toggle by a focused button
      if (event.key === " " && !(event.target instanceof HTMLSelectElement)) {
        event.preventDefault();
      }
    }, true);
    window.addEventListener("resize", layout);
    window.addEventListener("hashchange", applyHash);
    applyHash();
  }

  setUp();
}());
</script>
</body>
</html>
"""

__all__ = ["TEMPLATE"]
