// Status panel: mode, step, goal distance, planning time and nodes, why the planner refused,
// connection state and how old the picture on screen is. DOM nodes are made once; update() only
// writes text and classes.

const ROWS = [
  ['mode', 'Mode'],
  ['step', 'Step'],
  ['time', 'Sim time'],
  ['goal', 'Goal distance'],
  ['plan', 'Plan'],
  ['planning', 'Planning time'],
  ['nodes', 'Nodes expanded'],
  ['map', 'Obstacles in map'],
  ['why', 'Why stopped / blocked'],
  ['gaze', 'Gaze'],
  ['conn', 'Connection'],
];

const MODE_TEXT = {
  idle: 'idle — press Start',
  walking: 'walking',
  stopped: 'stopped by operator',
  blocked: 'blocked — no safe step',
  reached: 'goal reached',
  failed: 'failed',
};

function fmt(v, digits, unit) {
  return Number.isFinite(v) ? `${v.toFixed(digits)}${unit}` : '—';
}

export class StatusPanel {
  init(container) {
    this.container = container;
    const dl = document.createElement('dl');
    dl.className = 'status-list';
    this.cells = {};
    for (const [key, label] of ROWS) {
      const dt = document.createElement('dt');
      dt.textContent = label;
      const dd = document.createElement('dd');
      dd.dataset.field = key;
      dd.textContent = '—';
      dl.append(dt, dd);
      this.cells[key] = dd;
    }
    container.appendChild(dl);
    this.cells.mode.id = 'mode';
    this.cells.step.id = 'step';
    this.cells.conn.id = 'connection';
  }

  update(st) {
    const c = this.cells;
    c.mode.textContent = MODE_TEXT[st.mode] ?? st.mode;
    c.mode.dataset.mode = st.mode;
    c.mode.className = `mode mode-${st.mode}`;
    c.step.textContent = String(st.step);
    c.step.dataset.value = String(st.step);
    c.time.textContent = fmt(st.t, 1, ' s');
    const r = st.robot;
    if (st.goal && r) {
      c.goal.textContent = `${Math.hypot(st.goal.x - r.stance.x, st.goal.y - r.stance.y).toFixed(2)} m to (${st.goal.x.toFixed(2)}, ${st.goal.y.toFixed(2)})`;
    } else c.goal.textContent = st.goal ? `(${st.goal.x.toFixed(2)}, ${st.goal.y.toFixed(2)})` : 'no goal set';
    const p = st.plan;
    if (p) {
      const cost = Number.isFinite(p.cost) ? `, cost ${p.cost.toFixed(2)}` : '';
      const outdated = p.outdatedFrom < p.footholds.length
        ? ` (the map changed: ${p.footholds.length - p.outdatedFrom} no longer hold, replanned at the next step)` : '';
      c.plan.textContent = `${p.status || '—'}: ${p.footholds.length} footholds${cost}${outdated}`;
      c.planning.textContent = `${fmt(p.planningMs, 2, ' ms')}${p.withinDeadline ? '' : ' (deadline missed)'}`;
      c.planning.classList.toggle('warn', !p.withinDeadline);
      c.nodes.textContent = Number.isFinite(p.nodesExpanded) ? String(p.nodesExpanded) : '—';
    }
    c.map.textContent = `${st.map.obstacles.length}${st.truth ? ` (truth: ${st.truth.obstacles.length})` : ''}`;
    let why = '';
    if (st.mode === 'blocked' || st.mode === 'failed' || (p && p.refusal)) why = (p && p.refusal) || st.outcome || '';
    if (st.mode === 'stopped' && !why) why = 'operator pressed STOP';
    if (st.mode === 'reached') why = st.outcome || 'reached_goal';
    c.why.textContent = why || '—';
    c.why.classList.toggle('warn', st.mode === 'blocked' || st.mode === 'failed');
    c.gaze.textContent = r ? `pan ${(r.pan * 180 / Math.PI).toFixed(1)}°, tilt ${(r.tilt * 180 / Math.PI).toFixed(1)}°${r.gazeReason ? ` — ${r.gazeReason}` : ''}` : '—';
  }

  setConnection(status, detail, ageS) {
    const c = this.cells.conn;
    const age = Number.isFinite(ageS) && ageS > 1 ? `, last update ${ageS.toFixed(0)} s ago` : '';
    c.textContent = `${status}${detail ? ` — ${detail}` : ''}${age}`;
    c.dataset.status = status;
    c.className = `conn conn-${status}`;
  }

  dispose() {
    this.container.replaceChildren();
  }
}
