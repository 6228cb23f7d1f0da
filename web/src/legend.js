// Legend over the 3D view and the camera image: what each colour means, so that a newcomer can read
// the picture without knowing the code. Built once from the same colour tables the panels use.
import { CLASS_COLOURS, COLOURS } from './panels/scene3d.js';
import { LABEL_COLOURS } from './panels/camera.js';

const hex = (c) => `#${c.toString(16).padStart(6, '0')}`;

const SCENE_ITEMS = [
  [hex(CLASS_COLOURS.step_over), 'obstacle seen: step over', 'box'],
  [hex(CLASS_COLOURS.go_around), 'obstacle seen: go around', 'box'],
  [hex(CLASS_COLOURS.stairs), 'obstacle seen: stairs', 'box'],
  ['#99999955', 'shell = 2σ uncertainty', 'shell'],
  [hex(COLOURS.truth), 'true obstacle (sim ghost)', 'outline'],
  [hex(COLOURS.stance), 'stance foot', 'box'],
  [hex(COLOURS.swing), 'swing foot', 'box'],
  [hex(COLOURS.foothold), 'planned footholds 1, 2, …', 'box'],
  [hex(COLOURS.goal), 'goal (ring = tolerance)', 'box'],
  [hex(COLOURS.fov), 'camera view on the floor', 'outline'],
  [hex(COLOURS.freeRegion), 'free region seen', 'line'],
  [hex(COLOURS.boundarySeen), 'area boundary seen', 'line'],
  [hex(COLOURS.border), 'border of walking area', 'box'],
];

export class Legend {
  init(container) {
    this.container = container;
    const mk = (title, items) => {
      const box = document.createElement('div');
      box.className = 'legend-box';
      const h = document.createElement('div');
      h.className = 'legend-title';
      h.textContent = title;
      box.appendChild(h);
      for (const [colour, text, style] of items) {
        const row = document.createElement('div');
        row.className = 'legend-row';
        const sw = document.createElement('span');
        sw.className = `swatch swatch-${style}`;
        sw.style.setProperty('--c', colour);
        row.append(sw, document.createTextNode(text));
        box.appendChild(row);
      }
      return box;
    };
    container.appendChild(mk('3D view', SCENE_ITEMS));
    const cam = document.getElementById('camera-legend');
    if (cam) {
      const items = Object.entries(LABEL_COLOURS).map(([k, c]) => [c, `${k} line`, 'line']);
      items.push(['#ffee58', 'free region', 'dash']);
      for (const [c, t, s] of items) {
        const row = document.createElement('span');
        row.className = 'legend-inline';
        const sw = document.createElement('span');
        sw.className = `swatch swatch-${s}`;
        sw.style.setProperty('--c', c);
        row.append(sw, document.createTextNode(t));
        cam.appendChild(row);
      }
    }
  }

  update() {}

  dispose() {
    this.container.replaceChildren();
  }
}
