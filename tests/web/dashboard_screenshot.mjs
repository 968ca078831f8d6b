#!/usr/bin/env node
// Loads the ecoflight dashboard in headless Chromium, waits until its five charts have data,
// takes a screenshot and checks that every chart really drew its series.
//
//   node dashboard_screenshot.mjs --url http://127.0.0.1:8765/ --out shot.png --min-points 200
//        --timeout 90 [--until-phase MISSION_LANDED] [--min-pixels 150] [--chromium /usr/bin/chromium]
//
// Waits for window.ecoflightDashboard.connected, every chart with >= --min-points points and, with
// --until-phase, the header's mission phase equal to it (the MISSION_ prefix may be left out).
// Then, per chart canvas, it counts the pixels of the plot area (axes excluded) that differ from
// the canvas background and are coloured (the dashboard draws grid, axes and phase marks in grey,
// series in saturated colours): each chart needs more than --min-pixels of them.
// Page errors, console errors, failed requests, HTTP errors and entries in the dashboard's
// `errors` list fail the run.
//
// Exit status: 0 passed (JSON summary on stdout); 1 a check failed; 2 timeout (stderr says which
// condition was not met). The screenshot is written in every case once the page loaded.
import fs from "node:fs";
import path from "node:path";
import { chromium } from "playwright-core";
import { makeCli } from "./cli.mjs";

const CHARTS = ["path", "altitude", "airspeed", "power", "soc"];
const USAGE = `usage: node dashboard_screenshot.mjs [--url http://127.0.0.1:8765/] [--out shot.png]
       [--min-points 200] [--timeout 90] [--until-phase PHASE] [--min-pixels 150]
       [--chromium /usr/bin/chromium] [--settle-ms 400]`;

const cli = makeCli("dashboard_screenshot", USAGE);
function parseArgs(argv) {
  const opts = {
    url: "http://127.0.0.1:8765/",
    out: "shot.png",
    minPoints: 200,
    timeout: 90,
    untilPhase: null,
    minPixels: 150,
    chromium: process.env.CHROMIUM || "/usr/bin/chromium",
    settleMs: 400,
  };
  const valued = {
    "--url": (v) => (opts.url = v),
    "--out": (v) => (opts.out = v),
    "--min-points": (v) => (opts.minPoints = int(v, "--min-points")),
    "--timeout": (v) => (opts.timeout = num(v, "--timeout")),
    "--until-phase": (v) => (opts.untilPhase = v),
    "--min-pixels": (v) => (opts.minPixels = int(v, "--min-pixels")),
    "--chromium": (v) => (opts.chromium = v),
    "--settle-ms": (v) => (opts.settleMs = int(v, "--settle-ms")),
  };
  cli.parse(argv, valued);
  return opts;
}
const int = cli.nonNegativeInt;
const num = cli.positiveNumber;
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const opts = parseArgs(process.argv.slice(2));
const deadline = Date.now() + opts.timeout * 1000;
const pageProblems = []; // console errors, page errors, failed requests
let browser = null;
let page = null;

function phaseMatches(phase) {
  if (!opts.untilPhase) return true;
  if (!phase) return false;
  const want = opts.untilPhase;
  return phase === want || phase === "MISSION_" + want || "MISSION_" + phase === want;
}

// Snapshot of the dashboard state the wait loop needs (JSON-safe).
async function readState() {
  return page.evaluate(() => {
    const d = window.ecoflightDashboard;
    const phaseEl = document.getElementById("mission-phase");
    if (!d) return { present: false, phase: phaseEl ? phaseEl.dataset.phase || null : null };
    return {
      present: true,
      connected: d.connected,
      connection: d.connection,
      samples: Object.assign({}, d.samples),
      points: Object.assign({}, d.points),
      lastSimTime_s: d.lastSimTime_s,
      prefix: d.prefix,
      vehicle: d.vehicle,
      redraws: d.redraws,
      reconnects: d.reconnects,
      channels: Object.values(d.channels || {}).map((c) => c.topic),
      errors: d.errors.slice(0, 20),
      phase: phaseEl ? phaseEl.dataset.phase || null : null,
      phaseText: phaseEl ? phaseEl.textContent : null,
    };
  });
}

// Per chart: drawn (coloured, non-background) pixels inside the plot area.
async function measureCharts() {
  return page.evaluate((keys) => {
    const result = {};
    for (const key of keys) {
      const el = document.getElementById("chart-" + key);
      const canvas = el ? el.querySelector("canvas") : null;
      const over = el ? el.querySelector(".u-over") : null;
      if (!canvas || !over) {
        result[key] = { error: "no uPlot canvas in #chart-" + key };
        continue;
      }
      const cr = canvas.getBoundingClientRect();
      const or = over.getBoundingClientRect();
      const sx = canvas.width / cr.width;
      const sy = canvas.height / cr.height;
      // plot area in canvas pixels, 2 px inside so the axes' edge is not counted
      const x0 = Math.max(0, Math.round((or.left - cr.left) * sx) + 2);
      const y0 = Math.max(0, Math.round((or.top - cr.top) * sy) + 2);
      const x1 = Math.min(canvas.width, Math.round((or.right - cr.left) * sx) - 2);
      const y1 = Math.min(canvas.height, Math.round((or.bottom - cr.top) * sy) - 2);
      const w = x1 - x0;
      const h = y1 - y0;
      if (w <= 0 || h <= 0) {
        result[key] = { error: "empty plot area" };
        continue;
      }
      const px = canvas.getContext("2d").getImageData(x0, y0, w, h).data;
      // background: the most frequent RGBA value of the plot area
      const freq = new Map();
      for (let i = 0; i < px.length; i += 4 * 7) {
        const k = (px[i] << 24) ^ (px[i + 1] << 16) ^ (px[i + 2] << 8) ^ px[i + 3];
        freq.set(k, (freq.get(k) || 0) + 1);
      }
      let bgKey = 0;
      let bgN = -1;
      for (const [k, n] of freq) if (n > bgN) (bgKey = k), (bgN = n);
      let bgIdx = 0;
      for (let i = 0; i < px.length; i += 4 * 7) {
        if (((px[i] << 24) ^ (px[i + 1] << 16) ^ (px[i + 2] << 8) ^ px[i + 3]) === bgKey) {
          bgIdx = i;
          break;
        }
      }
      const bg = [px[bgIdx], px[bgIdx + 1], px[bgIdx + 2], px[bgIdx + 3]];
      let differing = 0;
      let drawn = 0;
      for (let i = 0; i < px.length; i += 4) {
        const r = px[i];
        const g = px[i + 1];
        const b = px[i + 2];
        const a = px[i + 3];
        const diff = Math.abs(r - bg[0]) + Math.abs(g - bg[1]) + Math.abs(b - bg[2]) + Math.abs(a - bg[3]);
        if (diff <= 24) continue;
        differing++;
        const chroma = Math.max(r, g, b) - Math.min(r, g, b);
        if (a >= 64 && chroma >= 40) drawn++;
      }
      result[key] = {
        plot_area_px: [w, h],
        background_rgba: bg,
        differing_px: differing,
        drawn_px: drawn,
        series_colors: el.dataset.seriesColors ? JSON.parse(el.dataset.seriesColors) : null,
      };
    }
    return result;
  }, CHARTS);
}

async function screenshot() {
  if (!page) return null;
  try {
    fs.mkdirSync(path.dirname(path.resolve(opts.out)), { recursive: true });
    await page.screenshot({ path: opts.out });
    return opts.out;
  } catch (err) {
    console.error(`dashboard_screenshot: screenshot failed: ${err.message}`);
    return null;
  }
}

async function finish(code, reason, extra = {}) {
  const shot = await screenshot();
  const summary = Object.assign({ ok: code === 0 }, code === 0 ? {} : { exit_code: code, reason }, { url: opts.url, screenshot: shot }, extra, {
    page_problems: pageProblems.slice(0, 20),
  });
  process.stdout.write(JSON.stringify(summary) + "\n");
  if (code !== 0) console.error(`dashboard_screenshot: ${code === 2 ? "TIMEOUT" : "FAIL"}: ${reason}`);
  try {
    if (browser) await browser.close();
  } catch {
    // already gone
  }
  process.exit(code);
}

async function main() {
  if (!fs.existsSync(opts.chromium)) {
    console.error(`dashboard_screenshot: no Chromium at ${opts.chromium} (apt-get install -y chromium, or --chromium PATH)`);
    process.exit(1);
  }
  // playwright's launch() runs Chromium with a fresh temporary profile and removes it on close.
  browser = await chromium.launch({
    executablePath: opts.chromium,
    headless: true,
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
  const context = await browser.newContext({ viewport: { width: 1280, height: 900 }, deviceScaleFactor: 1 });
  page = await context.newPage();
  page.on("pageerror", (err) => pageProblems.push(`page error: ${err.message}`));
  page.on("console", (msg) => {
    if (msg.type() === "error") pageProblems.push(`console error: ${msg.text()}`);
  });
  page.on("requestfailed", (req) => {
    // the WebSocket is not a page request; a failed one shows as a console error anyway
    pageProblems.push(`request failed: ${req.url()} (${req.failure() ? req.failure().errorText : "?"})`);
  });
  page.on("response", (res) => {
    if (res.status() >= 400) pageProblems.push(`HTTP ${res.status()} for ${res.url()}`);
  });

  // The bridge may still be starting: retry the page load until the deadline.
  let loaded = false;
  let lastLoadError = null;
  while (!loaded) {
    try {
      const res = await page.goto(opts.url, { waitUntil: "load", timeout: Math.max(1000, deadline - Date.now()) });
      if (res && res.status() >= 400) {
        await finish(1, `${opts.url} answered HTTP ${res.status()}`);
      }
      loaded = true;
    } catch (err) {
      lastLoadError = err.message.split("\n")[0];
      if (Date.now() + 500 >= deadline) {
        page = null; // nothing to screenshot
        await finish(2, `page ${opts.url} did not load within ${opts.timeout} s (${lastLoadError})`);
      }
      await sleep(500);
    }
  }
  // the failed attempts' errors are not the page's
  if (lastLoadError) pageProblems.length = 0;

  let state = null;
  for (;;) {
    state = await readState();
    if (pageProblems.length) {
      await finish(1, `page problem: ${pageProblems[0]}`, { state });
    }
    if (state.present && state.errors.length) {
      await finish(1, `dashboard error: ${state.errors[0]}`, { state });
    }
    const pointsOk = state.present && CHARTS.every((k) => state.points[k] >= opts.minPoints);
    if (state.present && state.connected && pointsOk && phaseMatches(state.phase)) break;
    if (Date.now() >= deadline) {
      let why;
      if (!state.present) why = "window.ecoflightDashboard never appeared";
      else if (!pointsOk) {
        const short = CHARTS.filter((k) => state.points[k] < opts.minPoints).map((k) => `${k} ${state.points[k]}`);
        why = `charts below ${opts.minPoints} points: ${short.join(", ")}${state.connected ? "" : " (not connected)"}`;
      } else if (!phaseMatches(state.phase)) why = `mission phase is ${state.phase || "none"}, waiting for ${opts.untilPhase}`;
      else why = `dashboard not connected (${state.connection})`;
      await finish(2, `after ${opts.timeout} s: ${why}`, { state });
    }
    await sleep(250);
  }

  // let the throttled redraw catch up with the last samples
  const redraws = state.redraws;
  const settleEnd = Date.now() + opts.settleMs;
  while (Date.now() < settleEnd) {
    await sleep(50);
    const r = await page.evaluate(() => window.ecoflightDashboard.redraws);
    if (r > redraws + 1) break;
  }
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));

  const pixels = await measureCharts();
  state = await readState();
  const drawn = Object.fromEntries(CHARTS.map((k) => [k, pixels[k].drawn_px ?? 0]));
  const extra = {
    points: state.points,
    drawn_px: drawn,
    samples: state.samples,
    mission_phase: state.phase,
    last_sim_time_s: state.lastSimTime_s,
    prefix: state.prefix,
    vehicle: state.vehicle,
    min_pixels: opts.minPixels,
    charts: pixels,
  };
  const missing = CHARTS.filter((k) => pixels[k].error || !(pixels[k].drawn_px > opts.minPixels));
  if (missing.length) {
    await finish(
      1,
      `charts without a drawn series (<= ${opts.minPixels} coloured px in the plot area): ` +
        missing.map((k) => `${k} ${pixels[k].error || pixels[k].drawn_px}`).join(", "),
      extra
    );
  }
  if (pageProblems.length) await finish(1, `page problem: ${pageProblems[0]}`, extra);
  if (state.errors.length) await finish(1, `dashboard error: ${state.errors[0]}`, extra);
  await finish(0, null, extra);
}

main().catch(async (err) => {
  console.error(`dashboard_screenshot: ${err.stack || err.message}`);
  try {
    if (browser) await browser.close();
  } catch {
    // ignore
  }
  process.exit(1);
});
