// Shared pieces of the browser tests: paths from the environment (set by CMake), a real guidanced on
// a free loopback port, Debian's Chromium driven by playwright-core, and small helpers.
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import { createRequire } from 'node:module';
import net from 'node:net';
import path from 'node:path';

export const SKIP = 77; // ctest SKIP_RETURN_CODE

export function config() {
  const repo = process.env.WALKGUIDE_SOURCE_DIR || path.resolve(path.dirname(new URL(import.meta.url).pathname), '../..');
  const cfg = {
    repo,
    guidanced: process.env.WALKGUIDE_GUIDANCED || '',
    webRoot: process.env.WALKGUIDE_WEB_ROOT || path.join(repo, 'web', 'dist'),
    artifacts: process.env.WALKGUIDE_ARTIFACTS || path.join(repo, 'build', 'artifacts'),
    chromium: process.env.WALKGUIDE_CHROMIUM || '/usr/bin/chromium',
  };
  // Missing pieces: skip on a developer's machine, fail in CI (where a skip would hide a missing step).
  const missing = [];
  if (!cfg.guidanced || !fs.existsSync(cfg.guidanced)) missing.push(`guidanced binary (WALKGUIDE_GUIDANCED='${cfg.guidanced}')`);
  if (!fs.existsSync(path.join(cfg.webRoot, 'index.html'))) missing.push(`built dashboard ${cfg.webRoot}/index.html (run: cd web && npm ci && npm run build)`);
  if (!fs.existsSync(path.join(repo, 'web', 'node_modules', 'playwright-core'))) missing.push('web/node_modules/playwright-core (run: cd web && npm ci)');
  if (!fs.existsSync(cfg.chromium)) missing.push(`chromium at ${cfg.chromium} (apt-get install chromium)`);
  if (missing.length) {
    console.error(`browser tests cannot run: missing ${missing.join('; ')}`);
    process.exit(process.env.CI ? 1 : SKIP);
  }
  fs.mkdirSync(cfg.artifacts, { recursive: true });
  return cfg;
}

export function playwright(cfg) {
  const req = createRequire(path.join(cfg.repo, 'web', 'package.json'));
  return req('playwright-core');
}

export async function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A guidanced child process; resolves once /api/v1/health answers.
export async function startDaemon(cfg, { port, speed = 1, scenario, extra = [], log = 'guidanced.log' } = {}) {
  const p = port ?? (await freePort());
  const args = ['--bind', '127.0.0.1', '--port', String(p), '--web-root', cfg.webRoot, '--speed', String(speed), ...extra];
  if (scenario) args.push('--scenario', scenario);
  const out = fs.createWriteStream(path.join(cfg.artifacts, log), { flags: 'a' });
  const child = spawn(cfg.guidanced, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  child.stdout.pipe(out);
  child.stderr.pipe(out);
  let exited = null;
  child.on('exit', (code, sig) => { exited = { code, sig }; });
  const base = `http://127.0.0.1:${p}`;
  const deadline = Date.now() + 20000;
  for (;;) {
    if (exited) throw new Error(`guidanced exited at start (${JSON.stringify(exited)}); see ${log}`);
    try {
      const r = await fetch(`${base}/api/v1/health`);
      if (r.ok) break;
    } catch { /* not up yet */ }
    if (Date.now() > deadline) { child.kill('SIGKILL'); throw new Error('guidanced did not answer /api/v1/health within 20 s'); }
    await sleep(100);
  }
  return {
    child,
    port: p,
    base,
    async stop() {
      if (exited) return exited;
      const done = new Promise((r) => child.once('exit', (code, sig) => r({ code, sig })));
      child.kill('SIGTERM');
      const t = setTimeout(() => child.kill('SIGKILL'), 5000);
      const res = await done;
      clearTimeout(t);
      return res;
    },
  };
}

export async function api(base, method, p, body) {
  const r = await fetch(`${base}/api/v1/${p}`, {
    method,
    headers: body === undefined ? {} : { 'Content-Type': 'application/json' },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const text = await r.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch { data = text; }
  return { status: r.status, data };
}

export const CHROMIUM_ARGS = [
  '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync',
  '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  '--disable-renderer-backgrounding', '--disable-background-timer-throttling',
  '--disable-backgrounding-occluded-windows', '--enable-precise-memory-info',
];

export async function launch(cfg) {
  const { chromium } = playwright(cfg);
  return chromium.launch({ executablePath: cfg.chromium, args: CHROMIUM_ARGS, headless: true });
}

// Opens the dashboard and records console errors and page errors.
export async function openDashboard(browser, base, { width = 1600, height = 1000 } = {}) {
  const context = await browser.newContext({ viewport: { width, height } });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  await page.goto(base, { waitUntil: 'load' });
  await page.waitForFunction(() => window.__walkguide && window.__walkguide.state && window.__walkguide.hello, null, { timeout: 15000 });
  return { context, page, errors };
}

// RGBA of page pixels (CSS px) from a real screenshot, decoded by the browser itself.
export async function screenshotPixels(page, clip, points) {
  const png = await page.screenshot({ clip, type: 'png' });
  return page.evaluate(async ({ b64, pts, clip: c }) => {
    const img = new Image();
    img.src = `data:image/png;base64,${b64}`;
    await img.decode();
    const cv = document.createElement('canvas');
    cv.width = img.width;
    cv.height = img.height;
    const g = cv.getContext('2d');
    g.drawImage(img, 0, 0);
    return pts.map(([x, y]) => Array.from(g.getImageData(Math.round(x - c.x), Math.round(y - c.y), 1, 1).data));
  }, { b64: png.toString('base64'), pts: points, clip });
}

export function colourDistance(a, b) {
  return Math.max(Math.abs(a[0] - b[0]), Math.abs(a[1] - b[1]), Math.abs(a[2] - b[2]));
}
