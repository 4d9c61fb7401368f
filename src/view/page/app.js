// The live view's script: draws the frames the WebSocket streams (see src/view/frame.rs for
// the messages) and sends STOP.
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("view-data").textContent);
  var F = D.frame, S = F.px_per_mm, NR = D.offsets.length;
  function X(x) { return F.left_px + x * S; }
  function Y(y) { return F.top_px + (F.height_mm - y) * S; }
  var token = new URLSearchParams(location.search).get("token") || "";
  var status = document.getElementById("status");
  var readout = document.getElementById("readout");
  var robot = document.getElementById("robot"), bodyEl = document.getElementById("body");
  var trail = document.getElementById("trail"), trailPts = [];
  var rays = [];
  for (var k = 0; k < 8; k++) for (var j = 0; j < NR; j++) rays.push(document.getElementById("ray-" + k + "-" + j));
  function setStatus(text, cls) { status.textContent = text; status.className = cls || ""; }
  function bars(ir) {
    for (var k = 0; k < 8; k++) {
      document.getElementById("fill-" + k).style.height = (100 * ir[k] / 1023).toFixed(1) + "%";
      document.getElementById("val-" + k).textContent = ir[k];
    }
  }
  function setRays(lengths, ir) {
    for (var k = 0; k < 8; k++) {
      var s = D.sensors[k], x1 = s[0] * S, y1 = -s[1] * S, v = ir ? ir[k] / 1023 : 0;
      for (var j = 0; j < NR; j++) {
        var a = s[2] + D.offsets[j], l = (lengths ? lengths[k * NR + j] : D.range_mm) * S, el = rays[k * NR + j];
        el.setAttribute("x2", (x1 + l * Math.cos(a)).toFixed(2));
        el.setAttribute("y2", (y1 - l * Math.sin(a)).toFixed(2));
        el.setAttribute("stroke-opacity", ((lengths ? 0.3 : 0.1) + 0.7 * v).toFixed(3));
      }
    }
  }
  function place(s, keepTrail) {
    robot.setAttribute("visibility", "visible");
    robot.setAttribute("transform", "translate(" + X(s.x).toFixed(2) + " " + Y(s.y).toFixed(2) + ") rotate(" + (-s.h).toFixed(2) + ")");
    bodyEl.setAttribute("stroke", s.hit ? "#e0201b" : "#1f5fbf");
    if (keepTrail) {
      trailPts.push(X(s.x).toFixed(1) + "," + Y(s.y).toFixed(1));
      if (trailPts.length > 600) trailPts.shift();
      trail.setAttribute("points", trailPts.join(" "));
    }
    setRays(s.rays, s.ir);
    bars(s.ir);
  }
  function stepText(s, what) {
    return (what ? what + "\n" : "") + "step " + s.step + "   t = " + s.time_s.toFixed(1) + " s" +
      "\nx = " + (s.x === null ? "?" : s.x.toFixed(1)) + " mm   y = " + (s.y === null ? "?" : s.y.toFixed(1)) + " mm" +
      "\nheading = " + (s.h === null ? "?" : s.h.toFixed(1)) + " deg" +
      "\nwheels: left " + s.l + ", right " + s.r + " units" +
      "\nzone visits " + s.zones + (s.hit ? "   CONTACT" : "");
  }
  // A team: every robot of a frame's `team`, in a few paths for them all (see page.rs).
  var teamEl = document.getElementById("team"), C = D.colours, NC = C.length, R = D.radius_mm * S;
  function byId(prefix, n) { var a = []; for (var i = 0; i < n; i++) a.push(document.getElementById(prefix + i)); return a; }
  var teamBodies = byId("team-body-", NC), teamTrailEls = byId("team-trail-", NC), teamRayEls = byId("team-rays-", 4);
  var teamHit = document.getElementById("team-hit"), teamHeading = document.getElementById("team-heading");
  // Points kept by all the trails together (600 each for a few robots, fewer for a swarm),
  // a point every 2 px of the way (a swarm's robots are small and slow on the screen: its
  // trails drawn frame by frame would be tangles of dots, slow to paint).
  var TEAM_TRAIL_POINTS = 12000, TRAIL_STEP = 20, teamTrails = [], teamStep = -1;
  // The team's paths are in tenths of a pixel (the layer is scaled by 0.1): whole numbers,
  // which a swarm's thousands of coordinates a frame write much faster than decimals.
  function f1(v) { return Math.round(v * 10); }
  var RT = Math.max(1, f1(R)), ARC = "a" + RT + " " + RT + " 0 1 0 " + 2 * RT + " 0a" + RT + " " + RT + " 0 1 0 -" + 2 * RT + " 0";
  function circle(x, y) { return "M" + (f1(x) - RT) + " " + f1(y) + ARC; }
  // Robot m's rays (its lengths m[4] and readings m[5]) into `rays`, by reading.
  function memberRays(m, x, y, a, rays) {
    var ca = Math.cos(a), sa = Math.sin(a);
    for (var k = 0; k < 8; k++) {
      var s = D.sensors[k], ox = x + S * (ca * s[0] - sa * s[1]), oy = y - S * (sa * s[0] + ca * s[1]);
      var into = rays[Math.min(3, Math.floor(4 * m[5][k] / 1024))];
      for (var j = 0; j < NR; j++) {
        var d = a + s[2] + D.offsets[j], l = m[4][k * NR + j] * S;
        into.push("M" + f1(ox) + " " + f1(oy) + "L" + f1(ox + l * Math.cos(d)) + " " + f1(oy - l * Math.sin(d)));
      }
    }
  }
  function drawTeam(t) {
    if (t.step < teamStep) teamTrails = [];
    teamStep = t.step;
    robot.setAttribute("visibility", "hidden");
    teamEl.setAttribute("visibility", "visible");
    var n = t.robots.length, keep = Math.max(10, Math.min(600, Math.floor(TEAM_TRAIL_POINTS / n)));
    var bodies = [], trails = [], rays = [[], [], [], []], hits = [], heads = [];
    for (var c = 0; c < NC; c++) { bodies.push([]); trails.push([]); }
    for (var i = 0; i < n; i++) {
      var m = t.robots[i];
      if (m[0] === null || m[1] === null || m[2] === null) continue;
      var x = X(m[0]), y = Y(m[1]), a = m[2] * Math.PI / 180, o = circle(x, y);
      bodies[i % NC].push(o);
      if (m[3]) hits.push(o);
      heads.push("M" + f1(x) + " " + f1(y) + "l" + f1(R * Math.cos(a)) + " " + f1(-R * Math.sin(a)));
      var tr = teamTrails[i] || (teamTrails[i] = { pts: [], x: 0, y: 0 }), tx = f1(x), ty = f1(y);
      if (tr.pts.length === 0 || Math.abs(tx - tr.x) + Math.abs(ty - tr.y) >= TRAIL_STEP) {
        tr.pts.push(tx + " " + ty);
        tr.x = tx; tr.y = ty;
        if (tr.pts.length > keep) tr.pts.splice(0, tr.pts.length - keep);
      }
      if (tr.pts.length > 0) trails[i % NC].push("M" + tr.pts.join("L") + "L" + tx + " " + ty);
      if (m.length > 5) memberRays(m, x, y, a, rays);
    }
    for (c = 0; c < NC; c++) {
      teamBodies[c].setAttribute("d", bodies[c].join(""));
      teamTrailEls[c].setAttribute("d", trails[c].join(""));
    }
    for (var b = 0; b < 4; b++) teamRayEls[b].setAttribute("d", rays[b].join(""));
    teamHit.setAttribute("d", hits.join(""));
    teamHeading.setAttribute("d", heads.join(""));
    return hits.length;
  }
  // A frame: the team if there is one (the panel shows robot 0), else the lone robot.
  function show(s, t, what) {
    if (!t) {
      place(s, true);
      readout.textContent = stepText(s, what);
      return;
    }
    var hit = drawTeam(t);
    bars(s.ir);
    readout.textContent = (what ? what + "\n" : "") + t.robots.length + " robots, step " + t.step + ": " + hit +
      " in contact\nrobot 0 (the readings below):\n" + stepText(s, null);
  }
  // Drawing a frame of a large team takes a while: the page draws when the browser is ready
  // to show a new picture (an animation frame, so drawing never outruns painting) and spends
  // at most half its time drawing, keeping only the newest frame (unparsed) meanwhile, as the
  // server sends only the newest to a slow page.
  var lastStep = -1, pending = null, drawAt = 0, scheduled = false;
  function live(text) {
    pending = text;
    if (scheduled) return;
    scheduled = true;
    setTimeout(function () { requestAnimationFrame(drawPending); }, Math.max(0, drawAt - performance.now()));
  }
  function drawPending() {
    scheduled = false;
    var t0 = performance.now(), m = JSON.parse(pending);
    pending = null;
    if (m.now.step < lastStep) trailPts = [];
    lastStep = m.now.step;
    show(m.now, m.team, null);
    drawAt = t0 + 2 * (performance.now() - t0);
  }
  // The champion's episode, replayed at 10 steps per second, over and over.
  var replay = null, ri = 0, timer = null;
  function startReplay(m) {
    replay = m; ri = 0; trailPts = []; teamTrails = [];
    if (timer === null) timer = setInterval(function () {
      if (!replay || replay.steps.length === 0) return;
      if (ri >= replay.steps.length) { ri = 0; trailPts = []; teamTrails = []; }
      show(replay.steps[ri], replay.team ? replay.team[ri] : null, replay.label);
      ri++;
    }, 100);
  }
  function gens(rows) {
    if (rows.length === 0) return;
    // The axis reaches a tenth above the highest value; the label says the best fitness.
    var best = null, top = 0;
    rows.forEach(function (r) {
      if (r[1] !== null && (best === null || r[1] > best)) best = r[1];
      top = Math.max(top, r[1] || 0, r[3] || 0);
    });
    top = top > 0 ? top * 1.1 : 1;
    var n = rows[rows.length - 1][0];
    function px(g) { return (4 + 352 * (n > 1 ? (g - 1) / (n - 1) : 1)).toFixed(1); }
    function py(v) { return (196 - 180 * v / top).toFixed(1); }
    function line(id, i) {
      var pts = [];
      rows.forEach(function (r) { if (r[i] !== null) pts.push(px(r[0]) + "," + py(r[i])); });
      document.getElementById(id).setAttribute("points", pts.join(" "));
    }
    line("fit-best", 1); line("fit-mean", 2); line("fit-champion", 3);
    document.getElementById("fit-top").textContent = best === null ? "" : "best " + best.toFixed(4);
    document.getElementById("fit-gens").textContent = "generation " + n;
    var last = rows[rows.length - 1];
    document.getElementById("fit-readout").textContent = "generation " + last[0] + ": best " + last[1].toFixed(4) +
      "  mean " + last[2].toFixed(4) + (last[3] !== null ? "\nchampion " + last[3].toFixed(4) : "");
  }
  function drive(m) {
    robot.setAttribute("visibility", "visible");
    setRays(null, m.ir);
    bars(m.ir);
    readout.textContent = "step " + m.step + "   t = " + m.time_s.toFixed(2) + " s" +
      "\nspeeds sent: left " + m.l + ", right " + m.r + " units" +
      "\nlate ticks " + m.late + " of " + m.ticks + " (" + m.skipped + " skipped)" +
      "\nworst jitter " + m.jitter_ms.toFixed(1) + " ms" +
      "\nretries " + m.retries + " (" + m.timeouts + " timeouts)";
  }
  var ws = null, stopping = false;
  var stopButton = document.getElementById("stop");
  if (stopButton) stopButton.addEventListener("click", function () {
    stopping = true; stopButton.disabled = true; stopButton.textContent = "STOPPING…";
    if (ws && ws.readyState === 1) ws.send("stop " + token);
    else fetch("/stop" + location.search, { method: "POST" });
  });
  function connect() {
    ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws" + location.search);
    ws.onopen = function () { setStatus("live", "live"); };
    ws.onmessage = function (e) {
      // A live frame is parsed when it is drawn (see live).
      if (e.data.lastIndexOf('{"type":"live"', 0) === 0) { live(e.data); return; }
      var m = JSON.parse(e.data);
      if (m.type === "replay") startReplay(m);
      else if (m.type === "gens") gens(m.rows);
      else if (m.type === "drive") drive(m);
      else if (m.type === "stopping") { setStatus("stopping the robot…", "gone"); if (stopButton) stopButton.disabled = true; }
    };
    ws.onclose = function () {
      setStatus(stopping ? "stopped: the run has ended" : "disconnected: the run has ended (or the server is gone)", "gone");
      if (stopButton) { stopButton.disabled = true; stopButton.textContent = stopping ? "STOPPED: RUN ENDED" : "RUN ENDED"; }
    };
  }
  setRays(null, null);
  connect();
})();
