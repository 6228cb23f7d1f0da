// Plots over the run (uPlot): (1) estimated minus true distance of the next obstacle against its
// true distance, as in seed 001 Fig. 6; (2) planning time per step; (3) foot positioning error per
// step relative to the next obstacle's edge, the last step before an obstacle marked (the quantity
// of seed 000 Fig. 8). Points are kept in bounded arrays; charts are created once and fed setData.
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { distanceToBase } from '../protocol.js';

export const PLOT_OPTIONS = {
  maxPoints: 400,          // per chart; older points are dropped
  approachDistance: 0.30,  // m: a landing this close before a step-over/stairs edge is an approach
  redrawMs: 250,           // at most 4 chart redraws a second
};

const CLASS_CSS = { step_over: '#2e9d4f', go_around: '#d64541', stairs: '#3f6fd8' };

function pointsSeries(label, stroke, size = 6) {
  return { label, stroke, fill: stroke, width: 0, paths: () => null, points: { show: true, size, stroke, fill: stroke } };
}

// The next obstacle: smallest true distance among map obstacles matched to a true one and not behind
// the stance foot.
function nextObstacle(st) {
  if (!st.truth || !st.truth.robot || !st.robot) return null;
  const tr = st.truth.robot.stance;
  const er = st.robot.stance;
  let best = null;
  for (const m of st.map.obstacles) {
    if (!m.sourceId) continue;
    const t = st.truth.obstacles.find((o) => o.id === m.sourceId);
    if (!t) continue;
    const ahead = (t.x - tr.x) * Math.cos(tr.yaw) + (t.y - tr.y) * Math.sin(tr.yaw);
    if (ahead < -Math.max(t.length, t.width) / 2) continue;
    const dTrue = distanceToBase(t, tr.x, tr.y);
    if (!best || dTrue < best.dTrue) best = { map: m, truth: t, dTrue, dEst: distanceToBase(m, er.x, er.y) };
  }
  return best;
}

export class PlotsPanel {
  constructor() {
    this.reset();
  }

  reset() {
    this.dist = [];      // {x: true distance, y: error mm, cls}
    this.plan = [];      // {step, ms}
    this.foot = [];      // {step, mm, approach}
    this.lastStep = null;
    this.prevFirst = null;
    this.dirty = true;
  }

  init(container) {
    this.container = container;
    this.hints = {};
    const mk = (title, id, hint) => {
      const box = document.createElement('div');
      box.className = 'plot';
      box.id = id;
      const h = document.createElement('div');
      h.className = 'plot-title';
      h.textContent = title;
      const e = document.createElement('div');
      e.className = 'plot-empty';
      e.textContent = hint;
      this.hints[id] = e;
      box.append(h, e);
      container.appendChild(box);
      return box;
    };
    const size = () => ({ width: Math.max(container.clientWidth / 3 - 16, 200), height: Math.max(container.clientHeight - 62, 90) });
    const axes = (xl, yl, integerX = false) => [
      { label: xl, size: 34, labelSize: 16, font: '11px sans-serif', labelFont: '11px sans-serif', ...(integerX ? { incrs: [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000] } : {}) },
      { label: yl, size: 46, labelSize: 16, font: '11px sans-serif', labelFont: '11px sans-serif' },
    ];
    this.charts = [];
    const s = size();
    this.distChart = new uPlot({
      ...s,
      scales: { x: { time: false } },
      axes: axes('true distance to next obstacle (m)', 'est − true (mm)'),
      legend: { show: true, live: false },
      cursor: { show: false },
      series: [{}, pointsSeries('step over', CLASS_CSS.step_over), pointsSeries('go around', CLASS_CSS.go_around), pointsSeries('stairs', CLASS_CSS.stairs)],
    }, [[], [], [], []], mk('Distance estimation error (seed 001 Fig. 6)', 'plot-distance', 'no data yet: one point per step once the map holds an obstacle matched to a true one'));
    this.planChart = new uPlot({
      ...s,
      scales: { x: { time: false } },
      axes: axes('step', 'ms', true),
      legend: { show: true, live: false },
      cursor: { show: false },
      series: [{}, { label: 'planning time', stroke: '#f29a1f', width: 1.5, points: { show: true, size: 4 } }],
    }, [[], []], mk('Planning time per step', 'plot-planning', 'no data yet: one point per step once the robot walks'));
    this.footChart = new uPlot({
      ...s,
      scales: { x: { time: false } },
      axes: axes('step', 'mm', true),
      legend: { show: true, live: false },
      cursor: { show: false },
      series: [{}, pointsSeries('every step', '#8a96a3', 4), pointsSeries('last step before obstacle', '#7a2fbf', 9)],
    }, [[], [], []], mk('Foot positioning error vs. obstacle edge (seed 000 Fig. 8)', 'plot-foot', 'no data yet: one point per landing in front of a mapped obstacle'));
    this.charts = [this.distChart, this.planChart, this.footChart];
    this.resizeObserver = new ResizeObserver(() => {
      const z = size();
      for (const c of this.charts) c.setSize(z);
    });
    this.resizeObserver.observe(container);
    this.timer = window.setInterval(() => this.redraw(), PLOT_OPTIONS.redrawMs);
  }

  push(arr, v) {
    arr.push(v);
    if (arr.length > PLOT_OPTIONS.maxPoints) arr.shift();
    this.dirty = true;
  }

  update(st) {
    const newStep = this.lastStep === null || st.step !== this.lastStep;
    if (this.lastStep !== null && st.step < this.lastStep) this.reset(); // the world was reset
    const planMs = st.plan ? st.plan.planningMs : NaN;
    if (Number.isFinite(planMs)) {
      const last = this.plan[this.plan.length - 1];
      if (last && last.step === st.step) { last.ms = planMs; this.dirty = true; } else this.push(this.plan, { step: st.step, ms: planMs });
    }
    if (newStep && this.lastStep !== null) {
      const next = nextObstacle(st);
      if (next) this.push(this.dist, { x: next.dTrue, y: (next.dEst - next.dTrue) * 1000, cls: next.map.cls });
      // The foot that just landed: where it was meant to land relative to the estimated edge against
      // where it really landed relative to the true edge.
      if (next && this.prevFirst && st.truth && st.truth.robot) {
        const dPlanned = distanceToBase(next.map, this.prevFirst.x, this.prevFirst.y);
        const err = (next.dTrue - dPlanned) * 1000;
        const approach = (next.truth.cls === 'step_over' || next.truth.cls === 'stairs') && next.dTrue < PLOT_OPTIONS.approachDistance;
        this.push(this.foot, { step: this.lastStep, mm: err, approach });
      }
    }
    if (st.plan && st.plan.footholds.length) this.prevFirst = st.plan.footholds[0];
    this.lastStep = st.step;
  }

  redraw() {
    if (!this.dirty) return;
    this.dirty = false;
    const d = [...this.dist].sort((a, b) => a.x - b.x);
    const xs = d.map((p) => p.x);
    const col = (cls) => d.map((p) => (p.cls === cls ? p.y : null));
    this.distChart.setData([xs, col('step_over'), col('go_around'), col('stairs')]);
    this.planChart.setData([this.plan.map((p) => p.step), this.plan.map((p) => p.ms)]);
    this.hints['plot-distance'].hidden = this.dist.length > 0;
    this.hints['plot-planning'].hidden = this.plan.length > 0;
    this.hints['plot-foot'].hidden = this.foot.length > 0;
    this.footChart.setData([
      this.foot.map((p) => p.step),
      this.foot.map((p) => (p.approach ? null : p.mm)),
      this.foot.map((p) => (p.approach ? p.mm : null)),
    ]);
  }

  counts() {
    return { distance: this.dist.length, planning: this.plan.length, foot: this.foot.length };
  }

  dispose() {
    window.clearInterval(this.timer);
    this.resizeObserver.disconnect();
    for (const c of this.charts) c.destroy();
    this.container.replaceChildren();
  }
}
