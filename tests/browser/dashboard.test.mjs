// Browser tests of the dashboard against a real guidanced (default scenario) on a loopback port,
// driven through Debian's Chromium: what an operator does and sees, asserted in numbers.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { after, before, test } from 'node:test';
import {
  api, colourDistance, config, launch, openDashboard, screenshotPixels, sleep, startDaemon,
} from './harness.mjs';

const cfg = config();
let daemon;
let browser;
let page;
let errors;

const state = () => page.evaluate(() => window.__walkguide.state);
const stepText = async () => Number(await page.textContent('#step'));

async function waitState(pred, arg, timeout = 20000) {
  await page.waitForFunction(pred, arg, { timeout, polling: 100 });
}

// Page point of a world point, checked to be on the 3D canvas and not under the legend.
async function onCanvas(x, y, z = 0) {
  return page.evaluate(({ x, y, z }) => {
    const p = window.__walkguide.project(x, y, z);
    const c = document.querySelector('.scene3d-canvas').getBoundingClientRect();
    const l = document.querySelector('#legend').getBoundingClientRect();
    const inCanvas = p.x > c.left + 2 && p.x < c.right - 2 && p.y > c.top + 2 && p.y < c.bottom - 2;
    const underLegend = p.x > l.left && p.x < l.right && p.y > l.top && p.y < l.bottom;
    return { ...p, usable: p.visible && inCanvas && !underLegend };
  }, { x, y, z });
}

before(async () => {
  daemon = await startDaemon(cfg, { speed: 2, log: 'guidanced-dashboard.log' });
  browser = await launch(cfg);
  ({ page, errors } = await openDashboard(browser, daemon.base));
});

after(async () => {
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

test('the page loads with no console error and shows live data', async () => {
  await sleep(1500);
  assert.deepEqual(errors, [], `console errors on load: ${errors.join(' | ')}`);
  assert.equal(await page.evaluate(() => window.__walkguide.connection), 'live');
  assert.equal(await page.evaluate(() => window.__walkguide.stale()), false);
  const hello = await page.evaluate(() => window.__walkguide.hello);
  assert.ok(hello.camera.width > 0 && hello.camera.fx > 0, 'hello carries camera intrinsics');
  const st = await state();
  assert.ok(st.truth && st.truth.obstacles.length >= 3, `truth has the scenario's obstacles (${st.truth && st.truth.obstacles.length})`);
  assert.ok(await page.isVisible('#btn-stop'), 'STOP is visible');
});

// First, so that the walk below turns away from the scenario's obstacles onto open floor: what is
// tested there is Start and Stop, not the way past the barrier.
test('a click on the floor sets a goal that the next state reports', async () => {
  await page.click('button[data-tool="goal"]');
  const target = [0.6, 1.2];
  const p = await onCanvas(...target);
  assert.ok(p.usable, 'goal point is on the canvas');
  const seq0 = (await state()).seq;
  await page.mouse.click(p.x, p.y);
  await waitState(({ x, y, seq }) => {
    const s = window.__walkguide.state;
    return s.seq > seq && s.goal && Math.hypot(s.goal.x - x, s.goal.y - y) < 0.05;
  }, { x: target[0], y: target[1], seq: seq0 }, 10000);
  const rest = await api(daemon.base, 'GET', 'state');
  assert.equal(rest.status, 200);
  assert.ok(Math.hypot(rest.data.goal.x - target[0], rest.data.goal.y - target[1]) < 0.05, `REST state goal ${JSON.stringify(rest.data.goal)}`);
});

test('Start makes the step counter rise and the camera image changes between steps', async () => {
  const s0 = await stepText();
  await page.click('#btn-start');
  await page.waitForFunction((s) => Number(document.querySelector('#step').textContent) >= s + 1, s0, { timeout: 30000 });
  const a = await page.evaluate(() => ({ seq: window.__walkguide.imageSeq.left, fp: window.__walkguide.cameraFingerprint(), step: window.__walkguide.state.step, count: window.__walkguide.imageCount }));
  await page.waitForFunction((s) => Number(document.querySelector('#step').textContent) >= s + 2, a.step, { timeout: 30000 });
  const b = await page.evaluate(() => ({ seq: window.__walkguide.imageSeq.left, fp: window.__walkguide.cameraFingerprint(), step: window.__walkguide.state.step, count: window.__walkguide.imageCount }));
  assert.ok(b.step >= s0 + 3, `step rose from ${s0} to ${b.step}`);
  assert.ok(a.count > 0, 'camera images arrived');
  assert.ok(b.seq > a.seq, `image seq advanced ${a.seq} -> ${b.seq}`);
  assert.notEqual(a.fp, b.fp, 'the camera picture differs two steps later');
});

test('Space stops the robot and the mode reads stopped', async () => {
  await page.locator('body').focus();
  const before = await state();
  assert.equal(before.mode, 'walking', `the robot walks before STOP (outcome '${before.outcome}')`);
  await page.keyboard.press('Space');
  try {
    await page.waitForFunction(() => document.querySelector('#mode').dataset.mode === 'stopped', null, { timeout: 30000 });
  } catch (e) {
    const s = await state();
    throw new Error(`mode ${s.mode} (outcome '${s.outcome}', step ${s.step}) 30 s after Space: ${e.message}`);
  }
  const s1 = await stepText();
  await sleep(2500);
  const s2 = await stepText();
  assert.equal(s2, s1, `no further steps after STOP (${s1} -> ${s2})`);
  assert.match(await page.textContent('#mode'), /stopped/);
});

// Obstacle pixels: on the projected top face of each obstacle (its centre and four points half way to
// its corners) the screenshot must differ from the bare floor (sampled at control points far from
// every obstacle) and from the background at three points of five at least: a foothold's number or
// the ghost's outline may cover one or two of them.
async function obstaclePixels(list, minDistance) {
  const pts = [];
  for (const [k, o] of list.entries()) {
    const c = Math.cos(o.yaw || 0), s = Math.sin(o.yaw || 0);
    for (const [a, b] of [[0, 0], [0.25, 0.25], [0.25, -0.25], [-0.25, 0.25], [-0.25, -0.25]]) {
      const dx = a * (o.length || 0), dy = b * (o.width || 0);
      const p = await onCanvas(o.x + c * dx - s * dy, o.y + s * dx + c * dy, o.z + Math.max(o.height, 0.01));
      if (p.usable) pts.push([p.x, p.y, o.id, o.cls, k]);
    }
  }
  const floorPts = [];
  // Bare floor away from the path to the clicked goal (0.6, 1.2), the obstacles and the grid lines.
  for (const [x, y] of [[2.5, 1.55], [4.5, 1.45], [6.8, 1.4], [5.5, 0.6]]) {
    const p = await onCanvas(x, y, 0);
    if (p.usable) floorPts.push([p.x, p.y]);
  }
  assert.ok(pts.length > 0, 'at least one obstacle projects onto the free canvas');
  assert.ok(floorPts.length > 0, 'a bare-floor control point is on the canvas');
  const box = await page.locator('.scene3d-canvas').boundingBox();
  const clip = { x: Math.floor(box.x), y: Math.floor(box.y), width: Math.floor(box.width), height: Math.floor(box.height) };
  const px = await screenshotPixels(page, clip, [...pts.map(([x, y]) => [x, y]), ...floorPts]);
  // The walking robot may cover one control point at the instant of the screenshot: the floor is the
  // colour most of them agree on, and all but one must.
  const sampled = px.slice(pts.length);
  const agreeing = (f) => sampled.filter((g) => colourDistance(f, g) < 30);
  const reference = sampled.reduce((best, f) => (agreeing(f).length > agreeing(best).length ? f : best), sampled[0]);
  const floor = agreeing(reference);
  const background = [0xdf, 0xe5, 0xec];
  assert.ok(floor.length >= Math.max(1, sampled.length - 1), `floor control points agree: ${sampled.map(String).join(' | ')}`);
  const seen = new Map();
  px.slice(0, pts.length).forEach((c, i) => {
    const d = Math.min(...floor.map((f) => colourDistance(c, f)));
    const k = pts[i][4];
    const r = seen.get(k) || { id: pts[i][2], cls: pts[i][3], good: 0, all: 0, looks: [] };
    r.all += 1;
    if (d >= minDistance && colourDistance(c, background) >= minDistance) r.good += 1;
    else r.looks.push(String(c));
    seen.set(k, r);
  });
  const bad = [...seen.values()].filter((r) => r.good < Math.min(3, r.all)).map((r) => `${r.id} (${r.cls}): ${r.good}/${r.all} on the obstacle, others ${r.looks.join(' | ')} vs floor ${floor[0]}`);
  assert.deepEqual(bad, [], `obstacles that look like floor or background: ${bad.join('; ')}`);
  return seen.size;
}

test('the 3D canvas shows the true obstacles (ghost) and the map obstacles where they are', async () => {
  const st = await state();
  const n = await obstaclePixels(st.truth.obstacles, 20);
  console.log(`truth ghost: ${n} obstacles checked on the canvas`);
  const mapSt = await state();
  if (mapSt.map.obstacles.length === 0) {
    console.log('map is empty at this point: map obstacle pixels are checked in the drop test');
    return;
  }
  const m = await obstaclePixels(mapSt.map.obstacles, 40);
  console.log(`map: ${m} obstacles checked on the canvas`);
});

let dropped = null;

test('Reset restarts the world of the selected scenario', async () => {
  const before = await state();
  await page.click('#btn-reset');
  await page.waitForFunction((seq) => {
    const s = window.__walkguide.state;
    return s.seq > seq && s.step === 0 && (s.mode === 'idle' || s.mode === 'walking');
  }, before.seq, { timeout: 15000 });
  const st = await state();
  assert.equal(st.step, 0);
  assert.ok(Math.hypot(st.robot.stance.x - 0.0, st.robot.stance.y + 1.3) < 0.2, `robot back at the start: ${JSON.stringify(st.robot.stance)}`);
});

test('dropping a box in front of the robot puts it into the sim at once', async () => {
  const st = await state();
  const r = st.robot.stance;
  const ahead = 1.0;
  const target = [r.x + ahead * Math.cos(r.yaw), r.y + 0.1 + ahead * Math.sin(r.yaw)];
  await page.click('button[data-tool="box"]');
  const p = await onCanvas(...target);
  assert.ok(p.usable, `drop point ${target} is on the canvas`);
  const t0 = Date.now();
  await page.mouse.click(p.x, p.y);
  await waitState(() => window.__walkguide.state.truth.obstacles.some((o) => o.id.startsWith('op-box')), null, 5000);
  const ghostMs = Date.now() - t0;
  dropped = (await state()).truth.obstacles.find((o) => o.id.startsWith('op-box'));
  await page.click('button[data-tool="goal"]');
  assert.ok(Math.hypot(dropped.x - target[0], dropped.y - target[1]) < 0.05, `dropped at (${dropped.x}, ${dropped.y}), clicked ${target}`);
  assert.ok(ghostMs < 3000, `truth ghost shows the box after ${ghostMs} ms`);
  assert.equal(dropped.kind, 'box');
  assert.ok(Math.abs(dropped.height - 0.45) < 1e-6, 'box of the template size');
});

test('the dropped box appears in the map once the robot has looked at it', async () => {
  assert.ok(dropped, 'a box was dropped');
  await page.click('#btn-start');
  // Matched by the sim id the map carries for evaluation, else by position.
  const arg = { id: dropped.id, x: dropped.x, y: dropped.y };
  const find = (d) => window.__walkguide.state.map.obstacles.find((o) => o.sourceId === d.id || (!o.sourceId && Math.hypot(o.x - d.x, o.y - d.y) < 0.3));
  try {
    await page.waitForFunction(find, arg, { timeout: 60000, polling: 100 });
  } finally {
    await page.keyboard.press('Space');
  }
  const m = await page.evaluate(find, arg);
  assert.ok(Math.hypot(m.x - dropped.x, m.y - dropped.y) < 0.25, `map box at (${m.x.toFixed(2)}, ${m.y.toFixed(2)}) near true (${dropped.x.toFixed(2)}, ${dropped.y.toFixed(2)})`);
  await obstaclePixels([m], 40);
  // No foothold the page draws stands in the map's box: those planned before it was seen are marked
  // outdated by the daemon and left out (a plan drawn through the box had looked like a step into it).
  await sleep(500);
  const inBox = await page.evaluate((id) => {
    const st = window.__walkguide.state;
    const b = st.map.obstacles.find((o) => o.id === id);
    const drawn = st.plan ? st.plan.footholds.slice(0, st.plan.outdatedFrom) : [];
    return drawn.filter((f) => {
      const c = Math.cos(-b.yaw), s = Math.sin(-b.yaw);
      const u = c * (f.x - b.x) - s * (f.y - b.y), v = s * (f.x - b.x) + c * (f.y - b.y);
      return Math.abs(u) < b.length / 2 && Math.abs(v) < b.width / 2;
    }).map((f) => `(${f.x.toFixed(2)}, ${f.y.toFixed(2)})`);
  }, m.id);
  assert.deepEqual(inBox, [], `footholds drawn inside the map's box: ${inBox.join(' ')}`);
});

test('a full-page screenshot is written and the session had no console error', async () => {
  await sleep(800);
  const file = path.join(cfg.artifacts, 'dashboard.png');
  await page.screenshot({ path: file, fullPage: true });
  console.log(`screenshot: ${file}`);
  assert.ok(fs.statSync(file).size > 20000, 'screenshot has content');
  assert.deepEqual(errors, [], `console errors during the session: ${errors.join(' | ')}`);
});

test('after the daemon restarts the page marks itself stale, then reconnects by itself', async () => {
  const port = daemon.port;
  await daemon.stop();
  await page.waitForFunction(() => window.__walkguide.stale(), null, { timeout: 5000 });
  assert.notEqual(await page.evaluate(() => window.__walkguide.connection), 'live');
  assert.ok(await page.isVisible('#stale-banner'), 'stale banner visible');
  await page.screenshot({ path: path.join(cfg.artifacts, 'dashboard-stale.png'), fullPage: false });
  const hellos = await page.evaluate(() => window.__walkguide.stats.hellos);
  daemon = await startDaemon(cfg, { port, speed: 2, log: 'guidanced-dashboard.log' });
  const t0 = Date.now();
  await page.waitForFunction((h) => window.__walkguide.stats.hellos > h && !window.__walkguide.stale(), hellos, { timeout: 15000 });
  console.log(`reconnected ${Date.now() - t0} ms after the daemon was back`);
  assert.equal(await page.evaluate(() => window.__walkguide.connection), 'live');
});

test('with a token configured the page asks for it, then goes live with it', async () => {
  const tokenFile = path.join(cfg.artifacts, 'browser-test.token');
  const token = `t-${process.pid}-${Date.now()}`;
  fs.writeFileSync(tokenFile, `${token}\n`, { mode: 0o600 });
  const guarded = await startDaemon(cfg, { speed: 2, extra: ['--token-file', tokenFile], log: 'guidanced-token.log' });
  const context = await browser.newContext({ viewport: { width: 1600, height: 1000 } });
  try {
    const p = await context.newPage();
    await p.goto(guarded.base, { waitUntil: 'load' });
    await p.waitForSelector('.token-box:not(.hidden)', { timeout: 10000 });
    assert.equal(await p.evaluate(() => window.__walkguide.stats.hellos), 0, 'no hello without the token');
    await p.fill('#token', token);
    await p.click('.token-box button');
    await p.waitForFunction(() => window.__walkguide.stats.hellos > 0 && window.__walkguide.connection === 'live', null, { timeout: 15000 });
    assert.ok(await p.isHidden('.token-box'), 'token field hidden once live');
    const unauth = await api(guarded.base, 'POST', 'start');
    assert.equal(unauth.status, 401, 'a mutation without the token is refused');
    await p.click('#btn-start');
    await p.waitForFunction(() => window.__walkguide.state.mode === 'walking', null, { timeout: 15000 });
  } finally {
    await context.close();
    await guarded.stop();
  }
});
