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

test('the 3D canvas shows obstacle pixels where the map has obstacles', async () => {
  await waitState(() => window.__walkguide.state.map.obstacles.length > 0, null, 40000);
  const st = await state();
  const pts = [];
  for (const o of st.map.obstacles) {
    const p = await onCanvas(o.x, o.y, o.z + Math.max(o.height, 0.01));
    if (p.usable) pts.push([p.x, p.y, o.id, o.cls]);
  }
  assert.ok(pts.length > 0, 'at least one map obstacle projects onto the free canvas');
  // Control points on the bare floor, far from every obstacle: must look like floor.
  const floorPts = [];
  for (const [x, y] of [[0.0, 1.6], [1.0, 1.5], [6.8, 1.4], [-0.2, 0.8]]) {
    const p = await onCanvas(x, y, 0);
    if (p.usable) floorPts.push([p.x, p.y]);
  }
  assert.ok(floorPts.length > 0, 'a bare-floor control point is on the canvas');
  const box = await page.locator('.scene3d-canvas').boundingBox();
  const clip = { x: Math.floor(box.x), y: Math.floor(box.y), width: Math.floor(box.width), height: Math.floor(box.height) };
  const px = await screenshotPixels(page, clip, [...pts.map(([x, y]) => [x, y]), ...floorPts]);
  const floor = px.slice(pts.length);
  const obs = px.slice(0, pts.length);
  const background = [0xdf, 0xe5, 0xec];
  for (const f of floor) assert.ok(colourDistance(f, floor[0]) < 30, `floor control points agree: ${f} vs ${floor[0]}`);
  let hits = 0;
  obs.forEach((c, i) => {
    const d = Math.min(...floor.map((f) => colourDistance(c, f)));
    if (d > 40 && colourDistance(c, background) > 40) hits += 1;
    else console.log(`obstacle ${pts[i][2]} (${pts[i][3]}) pixel ${c} too close to floor ${floor[0]}`);
  });
  assert.equal(hits, obs.length, `obstacle pixels differ from floor and background at ${hits}/${obs.length} points`);
});

test('Space stops the robot and the mode reads stopped', async () => {
  await page.locator('body').focus();
  await page.keyboard.press('Space');
  await page.waitForFunction(() => document.querySelector('#mode').dataset.mode === 'stopped', null, { timeout: 15000 });
  const s1 = await stepText();
  await sleep(2500);
  const s2 = await stepText();
  assert.equal(s2, s1, `no further steps after STOP (${s1} -> ${s2})`);
  assert.match(await page.textContent('#mode'), /stopped/);
});

test('a click on the floor sets a goal that the next state reports', async () => {
  await page.click('button[data-tool="goal"]');
  const target = [4.6, 1.2];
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

test('dropping a box in front of the robot puts it into the sim at once and into the map', async () => {
  const st = await state();
  const r = st.robot.stance;
  const ahead = 1.0;
  const target = [r.x + ahead * Math.cos(r.yaw), r.y + ahead * Math.sin(r.yaw)];
  await page.click('button[data-tool="box"]');
  const p = await onCanvas(...target);
  assert.ok(p.usable, `drop point ${target} is on the canvas`);
  const t0 = Date.now();
  await page.mouse.click(p.x, p.y);
  await waitState(() => window.__walkguide.state.truth.obstacles.some((o) => o.id.startsWith('op-box')), null, 5000);
  const ghostMs = Date.now() - t0;
  const dropped = (await state()).truth.obstacles.find((o) => o.id.startsWith('op-box'));
  assert.ok(Math.hypot(dropped.x - target[0], dropped.y - target[1]) < 0.05, 'dropped where clicked');
  assert.ok(ghostMs < 3000, `truth ghost shows the box after ${ghostMs} ms`);
  // The map learns of it only through the camera: let the robot walk (or stand and look) a few steps.
  await page.click('button[data-tool="goal"]');
  await page.click('#btn-start');
  // Matched by the sim id the map carries for evaluation, else by position.
  const match = ({ id, x, y }) => window.__walkguide.state.map.obstacles.find((o) => o.sourceId === id || (!o.sourceId && Math.hypot(o.x - x, o.y - y) < 0.3));
  await page.waitForFunction((d) => {
    const m = window.__walkguide.state.map.obstacles.find((o) => o.sourceId === d.id || (!o.sourceId && Math.hypot(o.x - d.x, o.y - d.y) < 0.3));
    return !!m;
  }, { id: dropped.id, x: dropped.x, y: dropped.y }, { timeout: 60000, polling: 100 });
  const m = await page.evaluate(match, { id: dropped.id, x: dropped.x, y: dropped.y });
  assert.ok(Math.hypot(m.x - dropped.x, m.y - dropped.y) < 0.25, `map box at (${m.x.toFixed(2)}, ${m.y.toFixed(2)}) near true (${dropped.x.toFixed(2)}, ${dropped.y.toFixed(2)})`);
  await page.keyboard.press('Space');
  await page.waitForFunction(() => document.querySelector('#mode').dataset.mode === 'stopped', null, { timeout: 15000 }).catch(() => {});
  await sleep(500);
  const file = path.join(cfg.artifacts, 'dashboard.png');
  await page.screenshot({ path: file, fullPage: true });
  console.log(`screenshot: ${file}`);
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
