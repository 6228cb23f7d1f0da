// Dashboard performance against real guidanced processes: the frame rate with 20 obstacles added through
// the API (a real-time run; the map holds those its perception has seen), and JS heap and WebGL
// object counts over >= 600 steps of a run at --speed 0 (as fast as the sim can).
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import { api, config, launch, openDashboard, sleep, startDaemon } from './harness.mjs';

const cfg = config();
const OPTIONS = {
  obstacles: 20,
  minFps: 30,
  // WebGL draw calls a frame with the obstacles mapped and in the truth ghost: at most 23 whatever
  // the obstacle count (each kind of obstacle part is one batch), plus one number label per planned
  // foothold (12 at most). Drawn one by one (2 to 3 draws per obstacle) they took 121.
  maxDrawCalls: 40,
  mapWaitMs: 60000,  // ms at most of walking along the rows until all are mapped (about 16 s)
  fpsWindowMs: 5000,
  steps: Number(process.env.WALKGUIDE_PERF_STEPS || 600),
  warmupSteps: 40,
  maxHeapGrowthBytes: 3 * 1024 * 1024,
  timeoutMs: 20 * 60 * 1000,
};
let daemon;
let browser;
let page;
let cdp;
const report = {};

// Two goals the robot walks between, along the middle of the empty floor.
const GOALS = [[6.0, 0.0], [0.5, 0.0]];
// The frame-rate run's goal: over a metre beyond the last box, so that the pan toward it stays near 0
// while the robot passes the rows (a goal beside the last boxes swings the gaze away from one side).
const FPS_GOAL = [7.0, 0.0];

const EMPTY = () => path.join(cfg.repo, 'sim/scenarios/empty-floor.json');

// A daemon and the page on it (the previous ones closed).
async function attach(options) {
  if (page) await page.context().close();
  if (daemon) await daemon.stop();
  daemon = await startDaemon(cfg, options);
  ({ page } = await openDashboard(browser, daemon.base));
  cdp = await page.context().newCDPSession(page);
  await cdp.send('HeapProfiler.enable');
}

before(async () => {
  browser = await launch(cfg);
});

after(async () => {
  fs.writeFileSync(path.join(cfg.artifacts, 'dashboard-perf.json'), `${JSON.stringify(report, null, 2)}\n`);
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

async function heap() {
  await cdp.send('HeapProfiler.collectGarbage');
  await sleep(200);
  await cdp.send('HeapProfiler.collectGarbage');
  const u = await cdp.send('Runtime.getHeapUsage');
  return u.usedSize;
}

// `covered`: true obstacles with a map obstacle's centre within 0.3 m of theirs (the boxes are 0.25 m, a
// row's 0.5 m apart). The map's count alone runs ahead of it: a box's first views can leave a second track.
const pageState = () => page.evaluate(() => {
  const w = window.__walkguide;
  const map = w.state.map.obstacles;
  const truth = w.state.truth ? w.state.truth.obstacles : [];
  const unmapped = truth.filter((t) => !map.some((o) => Math.hypot(o.x - t.x, o.y - t.y) <= 0.3)).map((t) => t.id);
  return { step: w.state.step, mode: w.state.mode, map: map.length, truth: truth.length, covered: truth.length - unmapped.length, unmapped, goal: w.state.goal };
});

// Two rows of small boxes along the sides of the walking path. `seen`: one row a side at 0.7 m, within
// the gaze's path width (0.8 m), so that the head looks down at each box as it comes near and the map
// keeps it; the sides staggered, x 1.0 to 5.75 m. A second row farther out is then seen only cut by the
// image's side edge (rejected), and a row seen only far ahead with the head up leaves the view through
// its side while its footprint is still in view, where the map drops some boxes as unseen.
// Else out of the blind walker's way (y beyond 1.2 m).
async function addObstacles({ seen = false } = {}) {
  for (let i = 0; i < OPTIONS.obstacles; i += 1) {
    const side = i % 2 ? 1 : -1;
    const k = Math.floor(i / 2);
    const at = seen ? { x: 1.0 + 0.5 * k + (side > 0 ? 0.25 : 0), y: side * 0.7 } : { x: 0.6 + 0.65 * k, y: side * (1.2 + 0.25 * (k % 3)) };
    const body = { id: `perf-${i}`, kind: 'box', ...at, yaw_deg: 15 * k, length: 0.25, width: 0.25, height: 0.2, gray: 70 };
    const r = await api(daemon.base, 'POST', 'obstacles', body);
    // 409: still there (a reset queued before it has not been applied yet).
    assert.ok(r.status === 201 || r.status === 409, `POST obstacles ${body.id}: ${r.status} ${JSON.stringify(r.data)}`);
  }
}

test(`>= ${OPTIONS.minFps} fps with ${OPTIONS.obstacles} obstacles in the sim and those perception mapped`, async () => {
  // Real time and the real guidance: the robot walks between the rows and its perception maps them.
  await attach({ speed: 1, scenario: EMPTY(), log: 'guidanced-perf-fps.log' });
  await addObstacles({ seen: true });
  await api(daemon.base, 'POST', 'goal', { x: FPS_GOAL[0], y: FPS_GOAL[1] });
  await api(daemon.base, 'POST', 'start');
  await page.waitForFunction((n) => window.__walkguide.state.truth.obstacles.length >= n, OPTIONS.obstacles, { timeout: 10000 });
  const t0 = Date.now();
  let s = await pageState();
  while (s.covered < OPTIONS.obstacles && Date.now() - t0 < OPTIONS.mapWaitMs) {
    await sleep(500);
    s = await pageState();
  }
  const mappedS = (Date.now() - t0) / 1000;
  const measure = () => page.evaluate(async (ms) => {
    const f0 = window.__walkguide.frames;
    const t = performance.now();
    await new Promise((r) => setTimeout(r, ms));
    return ((window.__walkguide.frames - f0) * 1000) / (performance.now() - t);
  }, OPTIONS.fpsWindowMs);
  // Walking, the daemon's perception and sim share this machine's 2 cores with the browser: reported.
  // Stopped, the page alone draws the same map every frame: asserted.
  const walkingFps = await measure();
  await api(daemon.base, 'POST', 'stop');
  await page.waitForFunction(() => window.__walkguide.state.mode === 'stopped', null, { timeout: 10000 });
  const fps = await measure();
  const after = await pageState();
  const drawCalls = await page.evaluate(() => window.__walkguide.drawCalls());
  report.fps = { fps: +fps.toFixed(1), walkingFps: +walkingFps.toFixed(1), drawCalls, mapObstacles: after.map, truthObstacles: after.truth, truthMapped: after.covered, windowMs: OPTIONS.fpsWindowMs, mapWaitS: mappedS };
  console.log(`fps ${fps.toFixed(1)} stopped (${walkingFps.toFixed(1)} walking), ${drawCalls} draw calls a frame, with ${after.map} obstacles in the map (on ${after.covered} of the true ones; ${s.covered} after ${mappedS.toFixed(1)} s of walking), ${after.truth} in the truth ghost`);
  assert.ok(after.truth >= OPTIONS.obstacles, `${after.truth} true obstacles drawn`);
  assert.ok(drawCalls <= OPTIONS.maxDrawCalls, `${drawCalls} draw calls a frame > ${OPTIONS.maxDrawCalls}`);
  const mapped = `${after.map} obstacles in the map, on ${after.covered} true ones (${s.covered} after ${mappedS.toFixed(1)} s of walking, mode ${after.mode}); not mapped: ${after.unmapped.join(', ')}`;
  assert.ok(after.map >= OPTIONS.obstacles, mapped);
  assert.ok(after.covered >= OPTIONS.obstacles, mapped);
  assert.ok(fps >= OPTIONS.minFps, `${fps.toFixed(1)} fps < ${OPTIONS.minFps}`);
});

test(`JS heap and WebGL object counts stay flat over ${OPTIONS.steps} steps`, async () => {
  // The page is measured, not the guidance: the blind walker keeps the steps coming fastest.
  await attach({ speed: 0, scenario: EMPTY(), extra: ['--walker', 'nominal'], log: 'guidanced-perf.log' });
  await addObstacles();
  let goal = 0;
  let total = 0;
  let last = (await pageState()).step;
  let warm = null;
  const samples = [];
  const t0 = Date.now();
  let lastMove = Date.now();
  let lastCommand = 0;
  let commands = 0;
  let resets = 0;
  // Measured from the warm sample (taken at the first poll past warmupSteps) over a full OPTIONS.steps.
  while (!warm || total - warm.steps < OPTIONS.steps) {
    assert.ok(Date.now() - t0 < OPTIONS.timeoutMs, `only ${total} steps in ${OPTIONS.timeoutMs / 1000} s`);
    await sleep(250);
    const s = await pageState();
    if (s.step > last) { total += s.step - last; lastMove = Date.now(); } else if (s.step < last) lastMove = Date.now();
    last = s.step;
    // At the goal (or blocked, or stuck): walk to the other one; give each command time to act.
    if ((s.mode !== 'walking' || Date.now() - lastMove > 8000) && Date.now() - lastCommand > 2000) {
      goal = 1 - goal;
      if (Date.now() - lastMove > 8000) {
        // No step for 8 s although commanded (e.g. the scenario's step limit ended the run): restart
        // the world and put the obstacles back.
        const r = await api(daemon.base, 'POST', 'reset');
        assert.equal(r.status, 202, `reset: ${JSON.stringify(r.data)}`);
        await sleep(500);
        await addObstacles();
        resets += 1;
      }
      await api(daemon.base, 'POST', 'goal', { x: GOALS[goal][0], y: GOALS[goal][1] });
      await api(daemon.base, 'POST', 'start');
      lastCommand = lastMove = Date.now();
      commands += 1;
    }
    if (!warm && total >= OPTIONS.warmupSteps) {
      warm = { steps: total, heap: await heap(), gl: await page.evaluate(() => window.__walkguide.memory()) };
      console.log(`warm: ${JSON.stringify(warm)}`);
    }
    if (warm && samples.length < Math.floor((total - warm.steps) / 100)) {
      const h = await heap();
      samples.push({ steps: total, heap: h, gl: await page.evaluate(() => window.__walkguide.memory()) });
      console.log(`steps ${total}: heap ${(h / 1048576).toFixed(2)} MiB ${JSON.stringify(samples[samples.length - 1].gl)}`);
    }
  }
  const end = { steps: total, heap: await heap(), gl: await page.evaluate(() => window.__walkguide.memory()) };
  const growth = end.heap - warm.heap;
  report.memory = { warm, end, samples, heapGrowthBytes: growth, goalChanges: commands, resets, wallSeconds: (Date.now() - t0) / 1000 };
  console.log(`heap ${(warm.heap / 1048576).toFixed(2)} -> ${(end.heap / 1048576).toFixed(2)} MiB over ${end.steps - warm.steps} steps; GL ${JSON.stringify(warm.gl)} -> ${JSON.stringify(end.gl)}`);
  assert.ok(end.steps - warm.steps >= OPTIONS.steps, `measured over ${end.steps - warm.steps} steps`);
  assert.ok(growth < OPTIONS.maxHeapGrowthBytes, `heap grew ${(growth / 1048576).toFixed(2)} MiB`);
  assert.equal(end.gl.geometries, warm.gl.geometries, 'WebGL geometries flat');
  assert.equal(end.gl.textures, warm.gl.textures, 'WebGL textures flat');
});
