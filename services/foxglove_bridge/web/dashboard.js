// ecoflight dashboard: live charts of one vehicle's plant, energy and mission state, read from
// ecoflight-foxglove-bridge over the Foxglove WebSocket protocol v1 (JSON encoding).
//
// Plain browser script, no bundler: uPlot comes from node_modules/uplot/dist/uPlot.iife.min.js
// (served by the bridge from its web root) as the global `uPlot`.
//
// URL parameters:
//   ?ws=ws://host:port/   WebSocket of the bridge (default: ws://<this page's host>/)
//   ?vehicle=N            show vehicle_id N only (default: the first vehicle seen)
//   ?prefix=P             use the topics P + "ecoflight/..." (default: the prefix of the first
//                         matching channel advertised; released when all its channels are gone)
//
// window.ecoflightDashboard holds the live state for tests (tests/web/dashboard_screenshot.mjs).
(function () {
  "use strict";

  const SUBPROTOCOL = "foxglove.websocket.v1";
  const MAX_POINTS = 5000; // per series; a full buffer drops every other point
  const REDRAW_INTERVAL_MS = 100; // at most 10 redraws a second
  const RECONNECT_MS = 2000;
  const MAX_LOG = 200; // bound of errors / warnings / status lists
  const MAX_PHASE_MARKS = 64;

  // Channel kinds, matched by topic suffix (the topic prefix may be any string).
  const KINDS = {
    plant: "ecoflight/plant/state",
    energy: "ecoflight/energy/state",
    mission: "ecoflight/mission/state",
  };
  const CHART_KEYS = ["path", "altitude", "airspeed", "power", "soc"];

  const params = new URLSearchParams(window.location.search);
  const wsUrl = params.get("ws") || "ws://" + window.location.host + "/";
  const vehicleParam = parseVehicleParam(params.get("vehicle"));
  const prefixParam = params.has("prefix") ? params.get("prefix") : null;

  // ---------------------------------------------------------------- public state (tests read it)
  const D = {
    connected: false,
    connection: "connecting", // connecting | connected | disconnected
    url: wsUrl,
    serverInfo: null,
    channels: {}, // id -> {id, topic, encoding, schemaName, schemaEncoding, kind, subscriptionId}
    prefix: null,
    vehicle: vehicleParam,
    vehiclesSeen: [],
    samples: { plant: 0, energy: 0, mission: 0 },
    points: { path: 0, altitude: 0, airspeed: 0, power: 0, soc: 0 },
    lastSimTime_s: 0,
    missionPhase: null,
    missionDetail: null,
    latency_ms: null, // bridge receive time -> browser, smoothed
    reconnects: 0,
    redraws: 0,
    drawMs: 0, // smoothed duration of one redraw
    busyFraction: 0, // smoothed share of wall time spent in message handling + redraws
    errors: [],
    warnings: [],
    status: [],
  };
  window.ecoflightDashboard = D;

  const logCounts = new Map();
  function pushLog(list, kind, message) {
    // The same message is kept at most 5 times, so a stream of bad frames cannot flood the list.
    const key = kind + "|" + message;
    const n = (logCounts.get(key) || 0) + 1;
    logCounts.set(key, n);
    if (n > 5) return;
    const line = new Date().toISOString().slice(11, 23) + " " + message + (n === 5 ? " (repeats; further ones not logged)" : "");
    list.push(line);
    if (list.length > MAX_LOG) list.splice(0, list.length - MAX_LOG);
  }
  function logError(message) {
    pushLog(D.errors, "e", message);
    // console.warn, not console.error: the screenshot test fails on console errors and reports
    // D.errors itself.
    console.warn("[ecoflight] " + message);
  }
  function logWarning(message) {
    pushLog(D.warnings, "w", message);
  }

  function parseVehicleParam(text) {
    if (text === null || text === "") return null;
    const v = Number(text);
    return Number.isInteger(v) && v >= 0 ? v : null;
  }

  const $ = (id) => document.getElementById(id);
  function fatal(message) {
    const el = $("fatal");
    el.textContent = message;
    el.hidden = false;
    logError(message);
  }

  if (typeof window.uPlot !== "function") {
    fatal("uPlot did not load (node_modules/uplot/dist/uPlot.iife.min.js): run `npm ci` in the dashboard's web root.");
    return;
  }
  const uPlot = window.uPlot;

  // ---------------------------------------------------------------- bounded, decimating buffers
  // Column store of at most ~max rows. Rows are kept at a stride that doubles whenever the buffer
  // fills (every other row is then dropped), so the kept rows stay evenly spaced over the whole
  // run. The newest row is always present (as a provisional last row when the stride skips it),
  // so a chart reaches the current sample.
  class DecimatingBuffer {
    constructor(ncols, max) {
      this.ncols = ncols;
      this.max = max;
      this.reset();
    }
    reset() {
      this.cols = [];
      for (let i = 0; i < this.ncols; i++) this.cols.push([]);
      this.stride = 1;
      this.seen = 0;
      this.provisional = false;
    }
    get length() {
      return this.cols[0].length;
    }
    push(row) {
      const cols = this.cols;
      if (this.provisional) {
        for (const c of cols) c.pop();
        this.provisional = false;
      }
      const keep = this.seen % this.stride === 0;
      this.seen++;
      for (let i = 0; i < cols.length; i++) {
        const v = row[i];
        cols[i].push(typeof v === "number" && Number.isFinite(v) ? v : null);
      }
      if (!keep) {
        this.provisional = true;
      } else if (cols[0].length > this.max) {
        for (const c of cols) {
          let j = 0;
          for (let i = 0; i < c.length; i += 2) c[j++] = c[i];
          c.length = j;
        }
        this.stride *= 2;
      }
    }
    last(col) {
      const c = this.cols[col];
      return c.length ? c[c.length - 1] : null;
    }
  }

  const buf = {
    path: new DecimatingBuffer(2, MAX_POINTS), // x [m], z [m]
    altitude: new DecimatingBuffer(2, MAX_POINTS), // t [s], z [m]
    airspeed: new DecimatingBuffer(3, MAX_POINTS), // t [s], airspeed, set-point [m/s]
    power: new DecimatingBuffer(2, MAX_POINTS), // t [s], total power [W]
    soc: new DecimatingBuffer(2, MAX_POINTS), // t [s], state of charge [%]
  };
  let phaseMarks = []; // {t, label} at every mission phase change
  const latest = { plant: null, energy: null, mission: null };
  const lastStep = { plant: null, energy: null, mission: null };

  // ---------------------------------------------------------------- charts
  const css = getComputedStyle(document.documentElement);
  const color = (name) => css.getPropertyValue(name).trim();
  const COLORS = {
    path: color("--c-path"),
    marker: color("--c-marker"),
    altitude: color("--c-altitude"),
    airspeed: color("--c-airspeed"),
    setpoint: color("--c-setpoint"),
    power: color("--c-power"),
    soc: color("--c-soc"),
  };
  const AXIS_TEXT = "#8b949e";
  const GRID = "rgba(255,255,255,0.07)";
  const TICKS = "rgba(255,255,255,0.14)";
  const MARK = "rgba(160,168,182,0.55)";
  const MARK_TEXT = "rgba(160,168,182,0.9)";
  const FONT = '11px system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif';

  function axis(extra) {
    return Object.assign(
      {
        stroke: AXIS_TEXT,
        font: FONT,
        grid: { stroke: GRID, width: 1 },
        ticks: { stroke: TICKS, width: 1, size: 4 },
        gap: 4,
      },
      extra
    );
  }
  const xAxis = () => axis({ size: 28 });
  const yAxis = () => axis({ size: 52 });

  // Ranges padded by 5 %; a flat series gets a visible span.
  function padRange(min, max, floor0) {
    if (min === null || max === null || !Number.isFinite(min) || !Number.isFinite(max)) return [0, 1];
    if (floor0) min = Math.min(0, min);
    let span = max - min;
    if (span <= 0) span = Math.max(1, Math.abs(max) * 0.1);
    const lo = floor0 && min >= 0 ? 0 : min - span * 0.05;
    return [lo, max + span * 0.05];
  }

  // Polyline through the points in their order (mode 2 data: [xs, ys], x need not be monotonic).
  function polylinePaths(u, seriesIdx, idx0, idx1) {
    const d = u.data[seriesIdx];
    const xs = d[0];
    const ys = d[1];
    const p = new Path2D();
    let pen = false;
    let lx = NaN;
    let ly = NaN;
    const end = Math.min(idx1, xs.length - 1);
    for (let i = Math.max(0, idx0); i <= end; i++) {
      const x = xs[i];
      const y = ys[i];
      if (x === null || y === null) {
        pen = false;
        continue;
      }
      const px = u.valToPos(x, "x", true);
      const py = u.valToPos(y, "y", true);
      if (!pen) {
        p.moveTo(px, py);
        pen = true;
      } else if (Math.abs(px - lx) >= 0.5 || Math.abs(py - ly) >= 0.5 || i === end) {
        p.lineTo(px, py);
      } else {
        continue; // same pixel as the last vertex
      }
      lx = px;
      ly = py;
    }
    return { stroke: p, fill: null, clip: null, band: null, gaps: null, flags: 0 };
  }

  // A dot at the (single) point of the series: the vehicle's current position.
  function markerPaths(u, seriesIdx) {
    const d = u.data[seriesIdx];
    if (!d || !d[0].length || d[0][0] === null || d[1][0] === null) return null;
    const px = u.valToPos(d[0][0], "x", true);
    const py = u.valToPos(d[1][0], "y", true);
    const p = new Path2D();
    p.arc(px, py, 5 * uPlot.pxRatio, 0, 2 * Math.PI);
    return { stroke: p, fill: p, clip: null, band: null, gaps: null, flags: 0 };
  }

  // Dashed grey lines with labels at the mission phase changes (time charts), drawn after the
  // grid and before the series, so a series passes over them.
  function drawPhaseMarks(u) {
    if (!phaseMarks.length) return;
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    const pr = uPlot.pxRatio;
    ctx.save();
    ctx.beginPath();
    ctx.rect(left, top, width, height);
    ctx.clip();
    ctx.strokeStyle = MARK;
    ctx.lineWidth = pr;
    ctx.setLineDash([4 * pr, 4 * pr]);
    ctx.font = Math.round(10 * pr) + "px system-ui, sans-serif";
    ctx.textAlign = "left";
    ctx.textBaseline = "top";
    let lastLabelEnd = -Infinity;
    for (const m of phaseMarks) {
      const x = Math.round(u.valToPos(m.t, "x", true)) + 0.5;
      if (x < left || x > left + width) continue;
      ctx.beginPath();
      ctx.moveTo(x, top);
      ctx.lineTo(x, top + height);
      ctx.stroke();
      const tw = ctx.measureText(m.label).width;
      // right of the line, or left of it where the label would leave the plot
      const lx = x + 3 * pr + tw > left + width ? x - 3 * pr - tw : x + 3 * pr;
      if (lx > lastLabelEnd && lx >= left) {
        ctx.fillStyle = MARK_TEXT;
        ctx.fillText(m.label, lx, top + 3 * pr);
        lastLabelEnd = lx + tw + 6 * pr;
      }
    }
    ctx.restore();
  }

  function timeChartOptions(series, yRange) {
    return {
      width: 400,
      height: 200,
      legend: { show: false },
      cursor: { drag: { x: true, y: false, setScale: false }, points: { size: 6 } },
      scales: {
        x: { time: false, range: (u, min, max) => (min === null ? [0, 1] : [min, max > min ? max : min + 1]) },
        y: { range: yRange },
      },
      axes: [xAxis(), yAxis()],
      series: [{ label: "sim time [s]" }].concat(series),
      hooks: { drawAxes: [drawPhaseMarks] },
    };
  }

  function line(label, stroke, extra) {
    return Object.assign({ label, stroke, width: 1.6, points: { show: false }, spanGaps: false }, extra);
  }

  const chartDefs = {
    path: {
      opts: {
        mode: 2,
        width: 800,
        height: 220,
        legend: { show: false },
        cursor: { show: false },
        scales: {
          x: { time: false, auto: true, range: (u, min, max) => padRange(min, max, false) },
          y: { auto: true, range: (u, min, max) => padRange(min, max, true) },
        },
        axes: [xAxis(), yAxis()],
        series: [
          {},
          {
            label: "path",
            stroke: COLORS.path,
            width: 2,
            facets: [{ scale: "x", auto: true }, { scale: "y", auto: true }],
            paths: polylinePaths,
            points: { show: false },
          },
          {
            label: "now",
            stroke: COLORS.marker,
            fill: COLORS.marker,
            width: 1,
            facets: [{ scale: "x", auto: true }, { scale: "y", auto: true }],
            paths: markerPaths,
            points: { show: false },
          },
        ],
      },
      data: () => {
        const b = buf.path;
        const lx = b.last(0);
        const lz = b.last(1);
        return [null, [b.cols[0], b.cols[1]], lx === null || lz === null ? [[], []] : [[lx], [lz]]];
      },
      empty: () => [null, [[], []], [[], []]],
    },
    altitude: {
      opts: timeChartOptions([line("altitude [m]", COLORS.altitude, { fill: "rgba(128,237,153,0.08)" })], (u, min, max) =>
        padRange(min, max, true)
      ),
      data: () => buf.altitude.cols,
    },
    airspeed: {
      opts: timeChartOptions(
        [line("airspeed [m/s]", COLORS.airspeed), line("set-point [m/s]", COLORS.setpoint, { dash: [6, 4], width: 1.4 })],
        (u, min, max) => padRange(min, max, true)
      ),
      data: () => buf.airspeed.cols,
    },
    power: {
      opts: timeChartOptions([line("total power [W]", COLORS.power)], (u, min, max) => padRange(min, max, true)),
      data: () => buf.power.cols,
    },
    soc: {
      opts: timeChartOptions([line("state of charge [%]", COLORS.soc, { fill: "rgba(167,139,250,0.10)" })], (u, min, max) => {
        if (min === null || max === null) return [0, 100];
        // 0..100 % normally; a model that overdraws the battery shows below 0 as it is
        const pad = Math.max(1, (max - min) * 0.1);
        const lo = min >= 0 ? Math.max(0, Math.floor(min - pad)) : Math.floor(min - pad);
        return [lo, Math.max(Math.min(100, max + pad), lo + 1)];
      }),
      data: () => buf.soc.cols,
    },
  };

  const charts = {};
  const chartDirty = {};
  for (const key of CHART_KEYS) {
    const el = $("chart-" + key);
    const def = chartDefs[key];
    const opts = Object.assign({}, def.opts, {
      width: Math.max(100, el.clientWidth),
      height: Math.max(60, el.clientHeight),
    });
    const u = new uPlot(opts, def.empty ? def.empty() : def.data(), el);
    charts[key] = u;
    chartDirty[key] = false;
    el.dataset.seriesColors = JSON.stringify(
      u.series.slice(1).map((s) => (typeof s.stroke === "function" ? s.stroke(u, 1) : s.stroke))
    );
  }
  const ro = new ResizeObserver((entries) => {
    for (const entry of entries) {
      const key = entry.target.id.replace("chart-", "");
      const u = charts[key];
      if (!u) continue;
      const w = Math.max(100, Math.floor(entry.contentRect.width));
      const h = Math.max(60, Math.floor(entry.contentRect.height));
      if (w !== u.width || h !== u.height) u.setSize({ width: w, height: h });
    }
  });
  for (const key of CHART_KEYS) ro.observe($("chart-" + key));

  function resetCharts(keys) {
    for (const key of keys) {
      buf[key].reset();
      chartDirty[key] = true;
    }
  }

  // ---------------------------------------------------------------- drawing (<= 10 Hz, rAF)
  let frameScheduled = false;
  let lastDraw = -Infinity;
  let headerDirty = true;

  function scheduleDraw() {
    if (frameScheduled) return;
    frameScheduled = true;
    const wait = Math.max(0, REDRAW_INTERVAL_MS - (performance.now() - lastDraw));
    setTimeout(() => requestAnimationFrame(draw), wait);
  }

  function draw() {
    frameScheduled = false;
    lastDraw = performance.now();
    const t0 = lastDraw;
    let drew = false;
    for (const key of CHART_KEYS) {
      if (!chartDirty[key]) continue;
      chartDirty[key] = false;
      const u = charts[key];
      const data = chartDefs[key].data();
      u.setData(data, true);
      drew = true;
    }
    if (headerDirty) {
      headerDirty = false;
      renderHeader();
    }
    // uPlot draws in a microtask queued by setData: measure after it
    queueMicrotask(() => {
      const dt = performance.now() - t0;
      busyMs += dt;
      if (drew) {
        D.redraws++;
        D.drawMs = D.drawMs ? D.drawMs * 0.8 + dt * 0.2 : dt;
      }
    });
  }

  function touch(keys) {
    for (const key of keys) {
      chartDirty[key] = true;
      D.points[key] = buf[key].length;
    }
    headerDirty = true;
    scheduleDraw();
  }

  // ---------------------------------------------------------------- header
  const fmt = (v, digits) => (typeof v === "number" && Number.isFinite(v) ? v.toFixed(digits) : "–");
  function stripPrefix(s, prefix) {
    return typeof s === "string" && s.startsWith(prefix) ? s.slice(prefix.length) : s;
  }
  function lower(s) {
    return typeof s === "string" ? s.toLowerCase().replace(/_/g, " ") : "–";
  }
  function clock(t) {
    if (!Number.isFinite(t)) return "";
    const m = Math.floor(t / 60);
    const s = t - m * 60;
    return String(m).padStart(2, "0") + ":" + s.toFixed(1).padStart(4, "0");
  }
  function setText(id, text) {
    const el = $(id);
    if (el.textContent !== text) el.textContent = text;
  }

  function renderConnection() {
    const el = $("conn");
    const state = D.connection;
    el.className = "pill pill-" + state;
    el.dataset.state = state;
    let text = state;
    if (state === "disconnected") text = "disconnected – retrying";
    el.textContent = text;
    el.title = wsUrl;
  }

  function renderHeader() {
    const p = latest.plant;
    const e = latest.energy;
    const m = latest.mission;

    const phaseEl = $("mission-phase");
    const phase = m ? m.phase : null;
    const short = phase ? stripPrefix(String(phase), "MISSION_") : "–";
    if (phaseEl.dataset.phase !== (phase || "")) {
      phaseEl.dataset.phase = phase || "";
      phaseEl.textContent = short;
      const known = ["preflight", "takeoff", "cruise", "landing", "landed", "hold", "aborted"];
      const cls = phase ? (known.includes(short.toLowerCase()) ? short.toLowerCase() : "other") : "none";
      phaseEl.className = "phase phase-" + cls;
    }
    const detail = m && typeof m.detail === "string" && m.detail ? m.detail : "\u00a0";
    setText("mission-detail", detail);
    $("mission-detail").title = detail;

    setText("sim-time", D.lastSimTime_s ? fmt(D.lastSimTime_s, 1) : "–");
    const step = p ? p.step : e ? e.step : m ? m.step : null;
    setText("flight-phase", p ? "flight " + lower(stripPrefix(p.phase, "FLIGHT_PHASE_")) + " · mode " + lower(stripPrefix(p.mode, "FLIGHT_MODE_")) : "\u00a0");
    setText("sim-detail", step !== null ? "step " + step : "\u00a0");
    $("sim-detail").title = D.lastSimTime_s ? "sim time " + clock(D.lastSimTime_s) + " (mm:ss)" : "";

    setText("energy", e ? fmt(e.energy_eq28_J / 1000, 1) : "–");
    const verdictKnown = m && typeof m.energy_verdict_ok === "boolean";
    setText(
      "energy-detail",
      (e ? fmt(e.battery_energy_left_J / 1000, 0) + " kJ left" : "") + (verdictKnown ? (m.energy_verdict_ok ? " ✓" : " ✗") : "") || "\u00a0"
    );
    $("energy-detail").classList.toggle("bad", verdictKnown && !m.energy_verdict_ok);
    $("energy-detail").title = verdictKnown
      ? "mission energy verdict: predicted " + fmt(m.predicted_energy_J / 1000, 1) + " kJ vs usable " + fmt(m.usable_energy_J / 1000, 1) + " kJ"
      : "";

    const soc = e && typeof e.state_of_charge === "number" ? e.state_of_charge * 100 : null;
    setText("soc", soc !== null ? fmt(soc, 1) : "–");
    $("soc-fill").style.width = soc !== null ? Math.max(0, Math.min(100, soc)).toFixed(1) + "%" : "0%";

    const x = p && Array.isArray(p.x) ? p.x : null;
    setText("altitude", x ? fmt(x[2], 1) : "–");
    setText("position", x ? "x " + fmt(x[0], 0) + " m" + (p.on_ground ? " · ground" : "") : "\u00a0");
    $("position").title = x ? "x " + fmt(x[0], 1) + " m, y " + fmt(x[1], 1) + " m, z " + fmt(x[2], 1) + " m" : "";

    setText("airspeed", p ? fmt(p.airspeed_mps, 2) : "–");
    setText("airspeed-detail", p ? "set-point " + fmt(p.airspeed_setpoint_mps, 1) : "\u00a0");
    $("airspeed-detail").title = p ? "ground speed " + fmt(p.ground_speed_mps, 2) + " m/s" : "";

    setText("power", e ? fmt(e.total_power_eq28_W, 0) : "–");
    setText("power-detail", e ? "booked: " + lower(stripPrefix(e.phase, "FLIGHT_PHASE_")) : "\u00a0");

    setText("remaining", m ? fmt(m.remaining_m, 0) : "–");
    setText(
      "remaining-detail",
      m ? "along " + fmt(m.along_track_m, 0) + " m" : "\u00a0"
    );

    const others = D.vehiclesSeen.filter((v) => v !== D.vehicle);
    setText("vehicle", "vehicle " + (D.vehicle === null ? "–" : D.vehicle) + (others.length ? " (also: " + others.join(", ") + ")" : ""));
    const lat = D.latency_ms === null ? "" : "  ·  latency " + fmt(D.latency_ms, 0) + " ms";
    setText("rates", "samples: plant " + D.samples.plant + " · energy " + D.samples.energy + " · mission " + D.samples.mission + lat);

    setText("ro-path", x ? "x " + fmt(x[0], 1) + " m, z " + fmt(x[2], 1) + " m" : "–");
    setText("ro-altitude", x ? fmt(x[2], 1) + " m" : "–");
    setText("ro-airspeed", p ? fmt(p.airspeed_mps, 2) + " / " + fmt(p.airspeed_setpoint_mps, 2) + " m/s" : "–");
    setText("ro-power", e ? fmt(e.total_power_eq28_W, 1) + " W" : "–");
    setText("ro-soc", soc !== null ? fmt(soc, 2) + " %" : "–");
  }

  // ---------------------------------------------------------------- samples
  function acceptVehicle(id) {
    if (typeof id !== "number") return false;
    if (!D.vehiclesSeen.includes(id)) {
      if (D.vehiclesSeen.length < 64) D.vehiclesSeen.push(id);
      headerDirty = true;
    }
    if (D.vehicle === null) D.vehicle = id;
    return id === D.vehicle;
  }

  // Ordering per kind: a step below the last one means a new run (reset), the same step again a
  // repeat (e.g. the transient-local mission state after a reconnect; not plotted twice).
  function orderCheck(kind, s, resetKeys) {
    const step = s.step;
    if (typeof step !== "number") return true;
    const last = lastStep[kind];
    lastStep[kind] = step;
    if (last === null || step > last) return true;
    if (step === last) return false;
    resetCharts(resetKeys);
    if (kind === "mission") phaseMarks = [];
    return true;
  }

  function noteSimTime(s) {
    if (typeof s.sim_time_ns === "number" && Number.isFinite(s.sim_time_ns)) {
      const t = s.sim_time_ns * 1e-9;
      if (t > D.lastSimTime_s || Math.abs(t - D.lastSimTime_s) > 1) D.lastSimTime_s = t;
      return t;
    }
    return null;
  }

  function onPlant(s) {
    if (!Array.isArray(s.x) || s.x.length < 3 || typeof s.sim_time_ns !== "number") {
      logError("PlantState without x[16] or sim_time_ns");
      return;
    }
    if (!acceptVehicle(s.vehicle_id)) return;
    D.samples.plant++;
    if (!orderCheck("plant", s, ["path", "altitude", "airspeed"])) return;
    latest.plant = s;
    const t = noteSimTime(s);
    buf.path.push([s.x[0], s.x[2]]);
    buf.altitude.push([t, s.x[2]]);
    buf.airspeed.push([t, s.airspeed_mps, s.airspeed_setpoint_mps]);
    touch(["path", "altitude", "airspeed"]);
  }

  function onEnergy(s) {
    if (typeof s.sim_time_ns !== "number") {
      logError("EnergyState without sim_time_ns");
      return;
    }
    if (!acceptVehicle(s.vehicle_id)) return;
    D.samples.energy++;
    if (!orderCheck("energy", s, ["power", "soc"])) return;
    latest.energy = s;
    const t = noteSimTime(s);
    buf.power.push([t, s.total_power_eq28_W]);
    buf.soc.push([t, typeof s.state_of_charge === "number" ? s.state_of_charge * 100 : null]);
    touch(["power", "soc"]);
  }

  function onMission(s) {
    if (typeof s.phase !== "string") {
      logError("MissionState without phase");
      return;
    }
    if (!acceptVehicle(s.vehicle_id)) return;
    D.samples.mission++;
    const fresh = orderCheck("mission", s, []);
    const prev = latest.mission;
    latest.mission = s;
    D.missionPhase = s.phase;
    D.missionDetail = typeof s.detail === "string" ? s.detail : null;
    const t = noteSimTime(s);
    // a mark at every phase change seen (not at the first sample: the page may join mid-run)
    if (fresh && t !== null && prev && prev.phase !== s.phase) {
      phaseMarks.push({ t, label: stripPrefix(s.phase, "MISSION_").toLowerCase() });
      if (phaseMarks.length > MAX_PHASE_MARKS) phaseMarks.shift();
      for (const key of CHART_KEYS) if (key !== "path") chartDirty[key] = true;
    }
    headerDirty = true;
    scheduleDraw();
  }

  const handlers = { plant: onPlant, energy: onEnergy, mission: onMission };

  // ---------------------------------------------------------------- protocol
  let ws = null;
  let nextSubscriptionId = 0;
  const subscriptions = new Map(); // subscription id -> {kind, channelId}
  const subscribedByKind = { plant: null, energy: null, mission: null }; // kind -> {subId, channelId}
  let lastPrefix = null; // prefix of the previous data (a different one resets the charts)
  const textDecoder = new TextDecoder("utf-8", { fatal: true });

  function kindOf(topic) {
    for (const kind of Object.keys(KINDS)) {
      if (topic.endsWith(KINDS[kind])) return { kind, prefix: topic.slice(0, topic.length - KINDS[kind].length) };
    }
    return null;
  }

  function send(obj) {
    if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(obj));
  }

  function choosePrefix() {
    if (prefixParam !== null) return prefixParam;
    if (D.prefix !== null) {
      // keep it while one of its channels is advertised
      for (const ch of Object.values(D.channels)) if (ch.kind && ch.prefix === D.prefix) return D.prefix;
    }
    let best = null;
    for (const ch of Object.values(D.channels)) {
      if (!ch.kind) continue;
      if (ch.kind === "plant") return ch.prefix;
      if (best === null) best = ch.prefix;
    }
    return best;
  }

  function updateSubscriptions() {
    const prefix = choosePrefix();
    if (prefix !== D.prefix) {
      D.prefix = prefix;
      if (prefix !== null && lastPrefix !== null && prefix !== lastPrefix) {
        // another run: start over
        resetCharts(CHART_KEYS);
        phaseMarks = [];
        latest.plant = latest.energy = latest.mission = null;
        lastStep.plant = lastStep.energy = lastStep.mission = null;
        if (vehicleParam === null) D.vehicle = null;
        D.vehiclesSeen = [];
        touch(CHART_KEYS);
      }
      if (prefix !== null) lastPrefix = prefix;
    }
    for (const kind of Object.keys(KINDS)) {
      let want = null;
      if (prefix !== null) {
        for (const ch of Object.values(D.channels)) {
          if (ch.topic === prefix + KINDS[kind] && ch.encoding === "json") {
            want = ch;
            break;
          }
        }
      }
      const have = subscribedByKind[kind];
      if (have && want && have.channelId === want.id) continue;
      if (have) {
        if (D.channels[have.channelId]) send({ op: "unsubscribe", subscriptionIds: [have.subId] });
        subscriptions.delete(have.subId);
        if (D.channels[have.channelId]) D.channels[have.channelId].subscriptionId = null;
        subscribedByKind[kind] = null;
      }
      if (want) {
        const subId = nextSubscriptionId++;
        subscriptions.set(subId, { kind, channelId: want.id });
        subscribedByKind[kind] = { subId, channelId: want.id };
        want.subscriptionId = subId;
        send({ op: "subscribe", subscriptions: [{ id: subId, channelId: want.id }] });
      }
    }
  }

  function onAdvertise(msg) {
    if (!Array.isArray(msg.channels)) {
      logError("advertise without a channels array");
      return;
    }
    for (const ch of msg.channels) {
      if (!ch || typeof ch.id !== "number" || typeof ch.topic !== "string") {
        logError("advertise: channel without numeric id or topic: " + JSON.stringify(ch).slice(0, 200));
        continue;
      }
      const k = kindOf(ch.topic);
      const entry = {
        id: ch.id,
        topic: ch.topic,
        encoding: ch.encoding,
        schemaName: ch.schemaName,
        schemaEncoding: ch.schemaEncoding,
        kind: k ? k.kind : null,
        prefix: k ? k.prefix : null,
        subscriptionId: null,
      };
      if (k && ch.encoding !== "json") logError("channel " + ch.topic + " has encoding " + ch.encoding + ", expected json");
      const old = D.channels[ch.id];
      if (old && old.subscriptionId !== null) {
        // re-advertised under the same id: the server keeps the subscription
        entry.subscriptionId = old.subscriptionId;
      }
      D.channels[ch.id] = entry;
    }
    updateSubscriptions();
    headerDirty = true;
    scheduleDraw();
  }

  function onUnadvertise(msg) {
    if (!Array.isArray(msg.channelIds)) {
      logError("unadvertise without a channelIds array");
      return;
    }
    for (const id of msg.channelIds) {
      delete D.channels[id];
      for (const kind of Object.keys(KINDS)) {
        const have = subscribedByKind[kind];
        if (have && have.channelId === id) {
          // the server drops the subscription with the channel: no unsubscribe
          subscriptions.delete(have.subId);
          subscribedByKind[kind] = null;
        }
      }
    }
    updateSubscriptions();
  }

  function onText(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch (err) {
      logError("text frame is not JSON: " + String(err.message || err));
      return;
    }
    if (!msg || typeof msg.op !== "string") {
      logError("text frame without op");
      return;
    }
    switch (msg.op) {
      case "serverInfo":
        D.serverInfo = { name: msg.name, capabilities: msg.capabilities, metadata: msg.metadata, sessionId: msg.sessionId };
        if (typeof msg.name !== "string") logError("serverInfo without name");
        break;
      case "advertise":
        onAdvertise(msg);
        break;
      case "unadvertise":
        onUnadvertise(msg);
        break;
      case "status": {
        const line = "status level " + msg.level + ": " + msg.message;
        pushLog(D.status, "s", line);
        if (msg.level === 2) logError("server " + line);
        break;
      }
      case "removeStatus":
      case "advertiseServices":
      case "unadvertiseServices":
      case "parameterValues":
      case "connectionGraphUpdate":
      case "serviceCallFailure":
        break;
      default:
        logWarning("unknown op " + msg.op);
    }
  }

  let latencyEma = null;
  let busyMs = 0;
  let busySince = performance.now();
  setInterval(() => {
    const now = performance.now();
    const f = busyMs / Math.max(1, now - busySince);
    D.busyFraction = Math.round((D.busyFraction ? D.busyFraction * 0.5 + f * 0.5 : f) * 1000) / 1000;
    busyMs = 0;
    busySince = now;
  }, 1000);
  function onBinary(buffer) {
    const t0 = performance.now();
    onBinaryFrame(buffer);
    busyMs += performance.now() - t0;
  }
  function onBinaryFrame(buffer) {
    const view = new DataView(buffer);
    if (view.byteLength < 1) {
      logError("empty binary frame");
      return;
    }
    const op = view.getUint8(0);
    if (op === 0x02) return; // Time
    if (op !== 0x01) {
      logWarning("binary opcode " + op + " ignored");
      return;
    }
    if (view.byteLength < 13) {
      logError("Message Data frame of " + view.byteLength + " bytes (< 13)");
      return;
    }
    const subId = view.getUint32(1, true);
    const tsNs = view.getBigUint64(5, true);
    const sub = subscriptions.get(subId);
    if (!sub) {
      logWarning("message for unknown subscription " + subId);
      return;
    }
    const lat = Date.now() - Number(tsNs / 1000000n);
    if (Number.isFinite(lat)) latencyEma = latencyEma === null ? lat : latencyEma * 0.95 + lat * 0.05;
    D.latency_ms = latencyEma;
    let sample;
    try {
      sample = JSON.parse(textDecoder.decode(new Uint8Array(buffer, 13)));
    } catch (err) {
      logError("payload on " + sub.kind + " is not UTF-8 JSON: " + String(err.message || err));
      return;
    }
    if (!sample || typeof sample !== "object") {
      logError("payload on " + sub.kind + " is not a JSON object");
      return;
    }
    handlers[sub.kind](sample);
  }

  let reconnectTimer = null;
  function setConnection(state) {
    D.connection = state;
    D.connected = state === "connected";
    renderConnection();
  }

  function dropConnectionState() {
    D.channels = {};
    subscriptions.clear();
    subscribedByKind.plant = subscribedByKind.energy = subscribedByKind.mission = null;
    D.prefix = null;
  }

  function scheduleReconnect() {
    if (reconnectTimer !== null) return;
    reconnectTimer = setTimeout(() => {
      reconnectTimer = null;
      D.reconnects++;
      connect();
    }, RECONNECT_MS);
  }

  function connect() {
    setConnection("connecting");
    let sock;
    try {
      sock = new WebSocket(wsUrl, [SUBPROTOCOL]);
    } catch (err) {
      logError("cannot open " + wsUrl + ": " + String(err.message || err));
      setConnection("disconnected");
      scheduleReconnect();
      return;
    }
    ws = sock;
    sock.binaryType = "arraybuffer";
    sock.onopen = () => {
      if (sock !== ws) return;
      if (sock.protocol !== SUBPROTOCOL) logError("server chose subprotocol '" + sock.protocol + "', expected " + SUBPROTOCOL);
      setConnection("connected");
    };
    sock.onmessage = (ev) => {
      if (sock !== ws) return;
      if (typeof ev.data === "string") onText(ev.data);
      else if (ev.data instanceof ArrayBuffer) onBinary(ev.data);
      else logError("unexpected frame type");
    };
    sock.onerror = () => {
      // followed by close; the browser logs the reason itself
    };
    sock.onclose = () => {
      if (sock !== ws) return;
      ws = null;
      dropConnectionState();
      setConnection("disconnected");
      headerDirty = true;
      scheduleDraw();
      scheduleReconnect();
    };
  }

  renderConnection();
  renderHeader();
  if (!window.location.host && !params.get("ws")) {
    fatal("Open this page from the bridge (http://host:8765/) or give ?ws=ws://host:port/.");
  } else {
    connect();
  }
})();
