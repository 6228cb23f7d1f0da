// Dashboard entry: wires the API client, the WebSocket connection, the panels and the controls.
import './style.css';
import { Api } from './api.js';
import { Connection } from './connection.js';
import { Controls } from './controls.js';
import { CameraPanel } from './panels/camera.js';
import { PlotsPanel } from './panels/plots.js';
import { Scene3D } from './panels/scene3d.js';
import { StatusPanel } from './panels/status.js';
import { Legend } from './legend.js';

export const STALE_AFTER_MS = 1500; // no state for this long: what is on screen is marked stale

const $ = (id) => document.getElementById(id);

const toastBox = $('toasts');
function toast(text, kind = 'info') {
  const t = document.createElement('div');
  t.className = `toast toast-${kind}`;
  t.textContent = text;
  toastBox.appendChild(t);
  while (toastBox.children.length > 4) toastBox.firstChild.remove();
  window.setTimeout(() => t.remove(), kind === 'error' ? 6000 : 3000);
}

let latest = null;
let lastStateAt = 0;
let scenarioName = '';
let hello = null;
const stats = { states: 0, images: 0, hellos: 0 };

const api = new Api({ onUnauthorized: () => controls.showToken(true) });
const scene = new Scene3D();
const camera = new CameraPanel();
const status = new StatusPanel();
const plots = new PlotsPanel();
const legend = new Legend();
const controls = new Controls({
  api,
  onToast: toast,
  onToken: () => { conn.restart(); controls.showToken(false); },
  onToggleTruth: (on) => scene.setShowTruth(on),
  onToggleRight: (on) => { camera.setShowRight(on); conn.subscribe(on ? 'both' : 'left'); },
  onToggleFollow: (on) => scene.setFollow(on),
  getState: () => latest,
});

scene.init($('scene3d'));
camera.init($('camera'));
status.init($('status'));
plots.init($('plots'));
legend.init($('legend'));
controls.init({ header: $('controls'), toolbar: $('toolbar') });
scene.onPick = (p) => controls.onPick(p);

async function loadScenario() {
  try {
    const sc = await api.scenario();
    const s = sc && sc.scenario && typeof sc.scenario === 'object' ? sc.scenario : sc;
    if (s && s.area && Array.isArray(s.area.polygon)) {
      scene.setArea(s.area.polygon, typeof s.area.border_width === 'number' ? s.area.border_width : 0.1);
      scene.frameArea();
    }
    if (s && s.name) {
      scenarioName = s.name;
      $('scenario-name').textContent = s.name;
    }
  } catch (e) {
    toast(`could not load the scenario: ${e.message}`, 'error');
  }
  try {
    controls.setScenarios(await api.scenarios(), scenarioName);
  } catch (e) {
    toast(`could not list scenarios: ${e.message}`, 'error');
  }
}

const conn = new Connection({
  token: () => api.token,
  images: 'left',
  onHello: (h) => {
    hello = h;
    stats.hellos += 1;
    camera.setIntrinsics(h.camera);
    scene.setCamera(h.camera);
    scene.setRobotGeometry(h.footLength, h.footWidth);
    $('version').textContent = h.version ? `v${h.version}` : '';
    $('robot-model').textContent = h.robotModel ? `robot: ${h.robotModel}` : '';
    controls.showToken(false);
    loadScenario();
  },
  onState: (st, raw) => {
    latest = st;
    lastStateAt = performance.now();
    stats.states += 1;
    window.__walkguide.raw = raw;
    if (st.scenario && st.scenario !== scenarioName) { scenarioName = st.scenario; loadScenario(); }
    controls.setSimulation(!!st.truth);
    scene.update(st);
    camera.update(st);
    status.update(st);
    plots.update(st);
    refreshStale();
  },
  onImage: (frame) => {
    stats.images += 1;
    camera.onImage(frame);
  },
  onUnauthorized: () => controls.showToken(true),
  onStatus: (s, detail) => {
    if (s === 'reconnecting' && detail.startsWith('refused or unreachable')) {
      // The server is up (health answers) but refused the upgrade (401 with a wrong ?token=).
      api.health().then(() => controls.showToken(true)).catch(() => {});
    }
    refreshStale();
  },
});

function refreshStale() {
  const age = lastStateAt ? performance.now() - lastStateAt : Infinity;
  const stale = conn.status !== 'live' || age > STALE_AFTER_MS;
  document.body.classList.toggle('stale', stale);
  const banner = $('stale-banner');
  if (stale) {
    const ageText = Number.isFinite(age) ? `last update ${(age / 1000).toFixed(0)} s ago` : 'no data yet';
    banner.textContent = `NOT LIVE — ${conn.status}${conn.lastError ? ` (${conn.lastError})` : ''} — ${ageText}; what you see may be out of date`;
  }
  status.setConnection(conn.status, conn.lastError, Number.isFinite(age) ? age / 1000 : NaN);
}
window.setInterval(refreshStale, 250);

// Test and debugging hooks (read-only views of the page's state).
window.__walkguide = {
  get state() { return latest; },
  get hello() { return hello; },
  raw: null,
  stats,
  get connection() { return conn.status; },
  get frames() { return scene.frames; },
  get imageSeq() { return camera.imageSeq; },
  get imageCount() { return camera.imageCount; },
  cameraFingerprint: () => camera.fingerprint('left'),
  project: (x, y, z = 0) => scene.project(x, y, z),
  memory: () => scene.memoryInfo(),
  drawCalls: () => scene.drawCalls(),
  plots: () => plots.counts(),
  stale: () => document.body.classList.contains('stale'),
};

conn.open();
window.addEventListener('beforeunload', () => conn.close());
