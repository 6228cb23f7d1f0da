// Live 3D view: floor and the walking area's black border, the map's obstacles coloured by class with
// their uncertainty, the sim's truth as a switchable ghost, the feet, the planned footholds numbered
// in order, the camera's field of view and gaze, the goal. Every three.js object is made once (or
// taken from a pool that only grows to the largest count seen) and updated in place per state. What
// repeats per obstacle or foothold is batched, one draw call per kind: a software rasteriser spends
// much of its frame on each call.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

export const CLASS_COLOURS = { step_over: 0x2e9d4f, go_around: 0xd64541, stairs: 0x3f6fd8 };
export const COLOURS = {
  background: 0xdfe5ec,
  floor: 0xc8c8c8,
  border: 0x191919,
  truth: 0x7a2fbf,
  stance: 0x1f4e9c,
  swing: 0x5fa8ff,
  foothold: 0xf29a1f,
  goal: 0xe0218a,
  fov: 0x0f8a8a,
  freeRegion: 0x2bbf6a,
  boundarySeen: 0xff7f0e,
};

const MAX_POLY = 256;
const UP = new THREE.Vector3(0, 0, 1);

function unitBox() {
  const g = new THREE.BoxGeometry(1, 1, 1);
  g.translate(0, 0, 0.5); // base at z = 0, so scale.z is the height
  return g;
}

function unitCylinder() {
  const g = new THREE.CylinderGeometry(0.5, 0.5, 1, 24);
  g.rotateX(Math.PI / 2);
  g.translate(0, 0, 0.5);
  return g;
}

// A polyline with a fixed vertex capacity whose positions are rewritten in place.
function polyLine(colour, { closed = true, width = 1, opacity = 1, dashed = false } = {}) {
  const geom = new THREE.BufferGeometry();
  const pos = new Float32Array((MAX_POLY + 1) * 3);
  geom.setAttribute('position', new THREE.BufferAttribute(pos, 3));
  geom.setDrawRange(0, 0);
  const mat = dashed
    ? new THREE.LineDashedMaterial({ color: colour, dashSize: 0.08, gapSize: 0.05, transparent: opacity < 1, opacity, linewidth: width })
    : new THREE.LineBasicMaterial({ color: colour, transparent: opacity < 1, opacity, linewidth: width });
  const line = new THREE.Line(geom, mat);
  line.frustumCulled = false;
  line.userData.closed = closed;
  line.userData.dashed = dashed;
  return line;
}

function setPolyLine(line, pts, z) {
  const attr = line.geometry.getAttribute('position');
  const n = Math.min(pts.length, MAX_POLY);
  for (let i = 0; i < n; i += 1) attr.setXYZ(i, pts[i][0], pts[i][1], z);
  let count = n;
  if (line.userData.closed && n > 2) {
    attr.setXYZ(n, pts[0][0], pts[0][1], z);
    count = n + 1;
  }
  attr.needsUpdate = true;
  line.geometry.setDrawRange(0, count);
  line.visible = count >= 2;
  if (line.userData.dashed && count >= 2) line.computeLineDistances();
}

// Any number of copies of one geometry and material in one draw call: each update clears the batch
// and adds its instances. The capacity doubles when outgrown (a new InstancedMesh, the old one's
// buffers freed), so per update nothing is allocated. `owners[i]` is what instance i draws, for picking.
class InstanceBatch {
  constructor(scene, geometry, material, { coloured = false, renderOrder = 0 } = {}) {
    this.scene = scene;
    this.geometry = geometry;
    this.material = material;
    this.coloured = coloured; // per-instance colour (instanceColor times the material's white)
    this.renderOrder = renderOrder;
    this.owners = [];
    this.size = 0;
    this.mesh = this.makeMesh(16);
  }

  makeMesh(capacity) {
    const mesh = new THREE.InstancedMesh(this.geometry, this.material, capacity);
    mesh.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    if (this.coloured) mesh.instanceColor = new THREE.InstancedBufferAttribute(new Float32Array(capacity * 3), 3).setUsage(THREE.DynamicDrawUsage);
    mesh.count = 0;
    mesh.visible = false;
    mesh.renderOrder = this.renderOrder;
    this.scene.add(mesh);
    return mesh;
  }

  clear() {
    this.size = 0;
    this.owners.length = 0;
  }

  add(matrix, owner, colour) {
    if (this.size === this.mesh.instanceMatrix.count) this.grow();
    this.mesh.setMatrixAt(this.size, matrix);
    if (this.coloured) this.mesh.setColorAt(this.size, colour);
    this.owners[this.size] = owner;
    this.size += 1;
  }

  grow() {
    const old = this.mesh;
    this.mesh = this.makeMesh(old.instanceMatrix.count * 2);
    this.mesh.instanceMatrix.array.set(old.instanceMatrix.array);
    if (this.coloured) this.mesh.instanceColor.array.set(old.instanceColor.array);
    this.scene.remove(old);
    old.dispose();
  }

  commit() {
    const m = this.mesh;
    m.count = this.size;
    m.visible = this.size > 0; // an empty batch issues no draw call
    m.instanceMatrix.needsUpdate = true;
    if (this.coloured) m.instanceColor.needsUpdate = true;
    m.computeBoundingSphere(); // culling, transparency sorting and picking use it
  }
}

// The outlines of any number of boxes in one LineSegments: a unit box's edges, transformed on the CPU,
// written into a position buffer that is reused, its capacity doubled (a new geometry, the old one
// disposed) when outgrown.
class EdgeBatch {
  constructor(scene, edgesGeometry, material) {
    this.scene = scene;
    this.template = edgesGeometry.getAttribute('position');
    this.material = material;
    this.vertices = 0;
    this.point = new THREE.Vector3();
    this.lines = this.makeLines(16 * this.template.count);
  }

  makeLines(capacity) {
    const geom = new THREE.BufferGeometry();
    geom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(capacity * 3), 3).setUsage(THREE.DynamicDrawUsage));
    geom.setDrawRange(0, 0);
    const lines = new THREE.LineSegments(geom, this.material);
    lines.frustumCulled = false; // its bounding sphere is never recomputed
    lines.visible = false;
    this.scene.add(lines);
    return lines;
  }

  clear() {
    this.vertices = 0;
  }

  add(matrix) {
    const t = this.template;
    if (this.vertices + t.count > this.lines.geometry.getAttribute('position').count) this.grow();
    const pos = this.lines.geometry.getAttribute('position');
    for (let i = 0; i < t.count; i += 1) {
      const p = this.point.fromBufferAttribute(t, i).applyMatrix4(matrix);
      pos.setXYZ(this.vertices + i, p.x, p.y, p.z);
    }
    this.vertices += t.count;
  }

  grow() {
    const old = this.lines;
    const oldPos = old.geometry.getAttribute('position');
    this.lines = this.makeLines(oldPos.count * 2);
    this.lines.geometry.getAttribute('position').array.set(oldPos.array);
    this.scene.remove(old);
    old.geometry.dispose();
  }

  commit() {
    const g = this.lines.geometry;
    g.getAttribute('position').needsUpdate = true;
    g.setDrawRange(0, this.vertices);
    this.lines.visible = this.vertices > 0;
  }
}

// Offsets a simple polygon outward by d (miter join), for the black border band around the area.
function offsetPolygon(pts, d) {
  const n = pts.length;
  let area = 0;
  for (let i = 0; i < n; i += 1) {
    const [x1, y1] = pts[i];
    const [x2, y2] = pts[(i + 1) % n];
    area += x1 * y2 - x2 * y1;
  }
  const sign = area >= 0 ? 1 : -1; // CCW: outward normal is to the right of each edge
  const out = [];
  for (let i = 0; i < n; i += 1) {
    const p0 = pts[(i - 1 + n) % n];
    const p1 = pts[i];
    const p2 = pts[(i + 1) % n];
    const e1 = new THREE.Vector2(p1[0] - p0[0], p1[1] - p0[1]).normalize();
    const e2 = new THREE.Vector2(p2[0] - p1[0], p2[1] - p1[1]).normalize();
    const n1 = new THREE.Vector2(e1.y, -e1.x).multiplyScalar(sign);
    const n2 = new THREE.Vector2(e2.y, -e2.x).multiplyScalar(sign);
    const m = n1.clone().add(n2);
    const len = m.length();
    const cos = len > 1e-9 ? m.dot(n1) / len : 1;
    m.multiplyScalar(len > 1e-9 ? d / (len * Math.max(cos, 0.2)) : 0);
    out.push([p1[0] + m.x, p1[1] + m.y]);
  }
  return out;
}

function numberTexture(n) {
  const c = document.createElement('canvas');
  c.width = 64;
  c.height = 64;
  const g = c.getContext('2d');
  g.fillStyle = '#ffffff';
  g.beginPath();
  g.arc(32, 32, 28, 0, 2 * Math.PI);
  g.fill();
  g.lineWidth = 5;
  g.strokeStyle = '#b36200';
  g.stroke();
  g.fillStyle = '#3a2000';
  g.font = 'bold 34px sans-serif';
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText(String(n), 32, 34);
  const t = new THREE.CanvasTexture(c);
  t.colorSpace = THREE.SRGBColorSpace;
  return t;
}

// Multisampling costs a software rasteriser (SwiftShader, llvmpipe) most of its frame rate: use it
// on real GPUs only. ?antialias=0|1 overrides.
function wantAntialias() {
  const q = new URLSearchParams(window.location.search).get('antialias');
  if (q === '0' || q === '1') return q === '1';
  try {
    const probe = document.createElement('canvas').getContext('webgl2') || document.createElement('canvas').getContext('webgl');
    if (!probe) return false;
    const ext = probe.getExtension('WEBGL_debug_renderer_info');
    const name = ext ? String(probe.getParameter(ext.UNMASKED_RENDERER_WEBGL)) : '';
    probe.getExtension('WEBGL_lose_context')?.loseContext();
    return !/swiftshader|llvmpipe|software/i.test(name);
  } catch {
    return false;
  }
}

export class Scene3D {
  constructor() {
    this.labels = [];
    this.follow = false;
    this.showTruth = true;
    this.onPick = null;
    this.lastState = null;
    this.footLength = 0.22;
    this.footWidth = 0.12;
    this.camera = { fx: 560, fy: 560, width: 640, height: 480 };
    this.frames = 0;
  }

  init(container) {
    this.container = container;
    const canvas = document.createElement('canvas');
    canvas.className = 'scene3d-canvas';
    container.appendChild(canvas);
    this.canvas = canvas;
    const antialias = wantAntialias();
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias, powerPreference: 'high-performance' });
    this.renderer.setPixelRatio(1);
    this.renderer.setClearColor(COLOURS.background, 1);
    this.scene = new THREE.Scene();
    this.view = new THREE.PerspectiveCamera(50, 1, 0.05, 200);
    this.view.up.copy(UP);
    this.view.position.set(-3.2, -3.6, 3.4);
    this.controls = new OrbitControls(this.view, canvas);
    this.controls.target.set(2.0, 0, 0);
    this.controls.enableDamping = false;
    this.controls.update();

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x606060, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(-3, -5, 8);
    this.scene.add(sun);

    // Shared geometries and materials: batches and sprites reference these, so counts stay flat.
    this.geo = { box: unitBox(), cyl: unitCylinder(), edges: new THREE.EdgesGeometry(unitBox()) };
    this.mat = {
      // White, tinted per instance by the class colour.
      body: new THREE.MeshLambertMaterial({ color: 0xffffff }),
      clsEdge: new THREE.LineBasicMaterial({ color: 0x111111 }),
      shell: new THREE.MeshBasicMaterial({ color: 0xffffff, transparent: true, opacity: 0.18, depthWrite: false }),
      truth: new THREE.MeshBasicMaterial({ color: COLOURS.truth, transparent: true, opacity: 0.3, depthWrite: false }),
      truthEdge: new THREE.LineBasicMaterial({ color: COLOURS.truth }),
      stance: new THREE.MeshLambertMaterial({ color: COLOURS.stance }),
      swing: new THREE.MeshLambertMaterial({ color: COLOURS.swing, transparent: true, opacity: 0.8 }),
      truthFoot: new THREE.LineBasicMaterial({ color: COLOURS.truth }),
      foothold: new THREE.MeshLambertMaterial({ color: COLOURS.foothold, transparent: true, opacity: 0.85 }),
      goal: new THREE.MeshLambertMaterial({ color: COLOURS.goal }),
      floor: new THREE.MeshLambertMaterial({ color: COLOURS.floor }),
      border: new THREE.MeshBasicMaterial({ color: COLOURS.border }),
    };
    this.classColours = Object.fromEntries(Object.entries(CLASS_COLOURS).map(([k, c]) => [k, new THREE.Color(c)]));
    this.numberTextures = [];

    // Floor and border: rebuilt only when the scenario's area changes.
    this.floor = new THREE.Mesh(new THREE.BufferGeometry(), this.mat.floor);
    this.border = new THREE.Mesh(new THREE.BufferGeometry(), this.mat.border);
    this.border.position.z = 0.001;
    this.scene.add(this.floor, this.border);
    this.grid = new THREE.GridHelper(40, 40, 0xa9b3be, 0xc4ccd4);
    this.grid.rotation.x = Math.PI / 2;
    this.grid.position.z = -0.002;
    this.scene.add(this.grid);
    this.setArea([[-0.5, -2], [7.5, -2], [7.5, 2], [-0.5, 2]], 0.1);

    this.boundarySeen = polyLine(COLOURS.boundarySeen, { dashed: true });
    this.freeRegion = polyLine(COLOURS.freeRegion, { opacity: 0.95 });
    this.plannedPath = polyLine(COLOURS.foothold, { closed: false });
    this.scene.add(this.boundarySeen, this.freeRegion, this.plannedPath);

    // Feet.
    this.stance = new THREE.Mesh(this.geo.box, this.mat.stance);
    this.swing = new THREE.Mesh(this.geo.box, this.mat.swing);
    this.truthStance = new THREE.LineSegments(this.geo.edges, this.mat.truthFoot);
    this.stance.visible = this.swing.visible = this.truthStance.visible = false;
    this.scene.add(this.stance, this.swing, this.truthStance);

    // Goal: a post with a ring of the tolerance radius.
    this.goal = new THREE.Group();
    const post = new THREE.Mesh(new THREE.CylinderGeometry(0.03, 0.03, 0.6, 12).rotateX(Math.PI / 2).translate(0, 0, 0.3), this.mat.goal);
    const flag = new THREE.Mesh(new THREE.ConeGeometry(0.09, 0.18, 16).rotateX(-Math.PI / 2).translate(0, 0, 0.69), this.mat.goal);
    this.goalRing = new THREE.Mesh(new THREE.RingGeometry(0.9, 1.0, 40), new THREE.MeshBasicMaterial({ color: COLOURS.goal, side: THREE.DoubleSide }));
    this.goalRing.position.z = 0.004;
    this.goal.add(post, flag, this.goalRing);
    this.goal.visible = false;
    this.scene.add(this.goal);

    // Camera field of view: 4 rays from the camera to the floor, the footprint, and the gaze ray.
    const fovGeom = new THREE.BufferGeometry();
    fovGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(24 * 3), 3));
    this.fov = new THREE.LineSegments(fovGeom, new THREE.LineBasicMaterial({ color: COLOURS.fov }));
    this.fov.frustumCulled = false;
    const fillGeom = new THREE.BufferGeometry();
    fillGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(6 * 3), 3));
    this.fovFill = new THREE.Mesh(fillGeom, new THREE.MeshBasicMaterial({ color: COLOURS.fov, transparent: true, opacity: 0.12, side: THREE.DoubleSide, depthWrite: false }));
    this.fovFill.frustumCulled = false;
    const gazeGeom = new THREE.BufferGeometry();
    gazeGeom.setAttribute('position', new THREE.BufferAttribute(new Float32Array(2 * 3), 3));
    this.gaze = new THREE.Line(gazeGeom, new THREE.LineDashedMaterial({ color: 0x0a5c5c, dashSize: 0.1, gapSize: 0.06 }));
    this.gaze.frustumCulled = false;
    this.camBody = new THREE.Mesh(this.geo.box, new THREE.MeshLambertMaterial({ color: 0x0a5c5c }));
    this.camBody.scale.set(0.08, 0.3, 0.06);
    this.scene.add(this.fov, this.fovFill, this.gaze, this.camBody);
    this.fov.visible = this.fovFill.visible = this.gaze.visible = this.camBody.visible = false;

    // Map obstacles (a box, or a staircase of blocks) with their black edges and translucent
    // uncertainty shells; the truth ghost's boxes, cylinders and outlines; the footholds' soles.
    // Translucent batches are sorted as wholes, not per obstacle, so their order is fixed: seen from
    // above the floor, the volumes standing on it are in front of what lies on it (soles, the field
    // of view), and a map shell, grown by its uncertainty, around the true obstacle.
    this.batches = {
      bodies: new InstanceBatch(this.scene, this.geo.box, this.mat.body, { coloured: true }),
      edges: new EdgeBatch(this.scene, this.geo.edges, this.mat.clsEdge),
      shells: new InstanceBatch(this.scene, this.geo.box, this.mat.shell, { coloured: true, renderOrder: 2 }),
      truthBoxes: new InstanceBatch(this.scene, this.geo.box, this.mat.truth, { renderOrder: 1 }),
      truthCylinders: new InstanceBatch(this.scene, this.geo.cyl, this.mat.truth, { renderOrder: 1 }),
      truthEdges: new EdgeBatch(this.scene, this.geo.edges, this.mat.truthEdge),
      soles: new InstanceBatch(this.scene, this.geo.box, this.mat.foothold),
    };

    this.raycaster = new THREE.Raycaster();
    this.floorPlane = new THREE.Plane(UP, 0);
    this.tmp = { v: new THREE.Vector3(), v2: new THREE.Vector2(), q: new THREE.Quaternion(), m: new THREE.Matrix4(), p: new THREE.Vector3(), s: new THREE.Vector3() };

    this.onPointerDown = (e) => { this.down = { x: e.clientX, y: e.clientY, t: performance.now() }; };
    this.onPointerUp = (e) => {
      const d = this.down;
      this.down = null;
      if (!d || e.button !== 0) return;
      if (Math.hypot(e.clientX - d.x, e.clientY - d.y) > 5 || performance.now() - d.t > 600) return; // a drag
      this.pick(e.clientX, e.clientY);
    };
    canvas.addEventListener('pointerdown', this.onPointerDown);
    canvas.addEventListener('pointerup', this.onPointerUp);

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
    this.running = true;
    const loop = () => {
      if (!this.running) return;
      this.raf = requestAnimationFrame(loop);
      this.frame();
    };
    this.raf = requestAnimationFrame(loop);
  }

  setRobotGeometry(footLength, footWidth) {
    this.footLength = footLength;
    this.footWidth = footWidth;
  }

  setCamera(cam) {
    this.camera = cam;
  }

  setArea(polygon, borderWidth) {
    if (!polygon || polygon.length < 3) return;
    const key = JSON.stringify([polygon, borderWidth]);
    if (key === this.areaKey) return;
    this.areaKey = key;
    const inner = new THREE.Shape(polygon.map(([x, y]) => new THREE.Vector2(x, y)));
    const outerPts = offsetPolygon(polygon, borderWidth);
    const outer = new THREE.Shape(outerPts.map(([x, y]) => new THREE.Vector2(x, y)));
    outer.holes.push(new THREE.Path(polygon.map(([x, y]) => new THREE.Vector2(x, y))));
    this.floor.geometry.dispose();
    this.border.geometry.dispose();
    this.floor.geometry = new THREE.ShapeGeometry(inner);
    this.border.geometry = new THREE.ShapeGeometry(outer);
    let cx = 0;
    let cy = 0;
    for (const [x, y] of polygon) { cx += x; cy += y; }
    this.areaCentre = [cx / polygon.length, cy / polygon.length];
  }

  // Number label of the i-th planned foothold (each number its own texture, so one sprite each).
  footholdLabel(i) {
    while (this.labels.length <= i) {
      this.numberTextures.push(numberTexture(this.labels.length + 1));
      const label = new THREE.Sprite(new THREE.SpriteMaterial({ map: this.numberTextures[this.labels.length], depthTest: false }));
      label.scale.set(0.16, 0.16, 1);
      label.renderOrder = 10;
      this.scene.add(label);
      this.labels.push(label);
    }
    return this.labels[i];
  }

  // Matrix of a box of size (sx, sy, sz) whose base centre is at `along` metres along the yaw of pose
  // o, from (o.x, o.y, o.z).
  boxMatrix(o, along, sx, sy, sz) {
    const { m, p, q, s } = this.tmp;
    p.set(o.x + along * Math.cos(o.yaw), o.y + along * Math.sin(o.yaw), o.z);
    q.setFromAxisAngle(UP, o.yaw);
    return m.compose(p, q, s.set(sx, sy, sz));
  }

  // Stair blocks: step i is a solid block from the start of tread i to the end of the staircase
  // (CONTRACT.md section 1), in the staircase's own frame with its footprint centred at the origin.
  static stairBlocks(o, out) {
    const total = o.steps.reduce((a, s) => a + s.depth, 0) || o.length;
    let start = -total / 2;
    let h = 0;
    const n = o.steps.length;
    for (let i = 0; i < n; i += 1) {
      h += o.steps[i].rise;
      const len = total / 2 - start;
      out[i] = { cx: start + len / 2, len, h };
      start += o.steps[i].depth;
    }
    return n;
  }

  update(st) {
    this.lastState = st;
    const b = this.batches;
    for (const batch of Object.values(b)) batch.clear();
    const blocks = [];
    // Map obstacles: a staircase draws its blocks with their edges instead of the box; the shell is
    // the box grown by 2 sigma of position on every side and 2 sigma of size on top.
    for (const o of st.map.obstacles) {
      const cls = CLASS_COLOURS[o.cls] ? o.cls : 'go_around';
      const isStairs = cls === 'stairs' && o.steps.length > 0;
      const n = isStairs ? Scene3D.stairBlocks(o, blocks) : 0;
      for (let k = 0; k < n; k += 1) {
        const m = this.boxMatrix(o, blocks[k].cx, blocks[k].len, o.width, blocks[k].h);
        b.bodies.add(m, o, this.classColours.stairs);
        b.edges.add(m);
      }
      if (!isStairs) {
        const m = this.boxMatrix(o, 0, Math.max(o.length, 0.005), Math.max(o.width, 0.005), Math.max(o.height, 0.005));
        b.bodies.add(m, o, this.classColours[cls]);
        b.edges.add(m);
      }
      const grow = 2 * Math.max(o.sigmaPos, 0.002);
      b.shells.add(this.boxMatrix(o, 0, o.length + 2 * grow, o.width + 2 * grow, o.height + grow + 2 * Math.max(o.sigmaSize, 0)), o, this.classColours[cls]);
    }

    // Truth ghost: a staircase is its bounding box outlined block by block; a cylinder keeps the
    // outline of its bounding box.
    const truthObs = st.truth && this.showTruth ? st.truth.obstacles : [];
    for (const o of truthObs) {
      const isStairs = o.cls === 'stairs' && o.steps.length > 0;
      const m = this.boxMatrix(o, 0, Math.max(o.length, 0.005), Math.max(o.width, 0.005), Math.max(o.height, 0.005));
      const solids = o.kind === 'cylinder' ? b.truthCylinders : b.truthBoxes;
      solids.add(m, o);
      if (!isStairs) b.truthEdges.add(m);
      const n = isStairs ? Scene3D.stairBlocks(o, blocks) : 0;
      for (let k = 0; k < n; k += 1) b.truthEdges.add(this.boxMatrix(o, blocks[k].cx, blocks[k].len, o.width, blocks[k].h));
    }

    // Feet.
    const r = st.robot;
    this.stance.visible = !!r;
    this.swing.visible = !!(r && r.swing);
    if (r) {
      this.stance.position.set(r.stance.x, r.stance.y, r.stance.z);
      this.stance.rotation.set(0, 0, r.stance.yaw);
      this.stance.scale.set(this.footLength, this.footWidth, 0.025);
      if (r.swing) {
        this.swing.position.set(r.swing.x, r.swing.y, r.swing.z);
        this.swing.rotation.set(0, 0, r.swing.yaw);
        this.swing.scale.set(this.footLength, this.footWidth, 0.025);
      }
    }
    const tr = st.truth && st.truth.robot;
    this.truthStance.visible = !!(tr && this.showTruth);
    if (tr) {
      this.truthStance.position.set(tr.stance.x, tr.stance.y, tr.stance.z);
      this.truthStance.rotation.set(0, 0, tr.stance.yaw);
      this.truthStance.scale.set(this.footLength, this.footWidth, 0.03);
    }

    // Planned footholds, numbered in the order they will be stepped; those the map has since refused are
    // not drawn (the next step's plan replaces them).
    const fh = st.plan ? st.plan.footholds.slice(0, st.plan.outdatedFrom) : [];
    const path = [];
    if (r) path.push([r.stance.x, r.stance.y]);
    for (let i = 0; i < fh.length; i += 1) {
      const f = fh[i];
      b.soles.add(this.boxMatrix(f, 0, this.footLength, this.footWidth, 0.012), f);
      this.footholdLabel(i).position.set(f.x, f.y, f.z + 0.16);
      path.push([f.x, f.y]);
    }
    for (let i = 0; i < this.labels.length; i += 1) this.labels[i].visible = i < fh.length;
    setPolyLine(this.plannedPath, path, 0.02);
    for (const batch of Object.values(b)) batch.commit(); // all instances added: upload them

    setPolyLine(this.boundarySeen, st.map.boundary, 0.008);
    setPolyLine(this.freeRegion, st.freeRegion, 0.006);

    // Goal.
    this.goal.visible = !!st.goal;
    if (st.goal) {
      this.goal.position.set(st.goal.x, st.goal.y, 0);
      const tol = Math.max(st.goal.tolerance, 0.02);
      this.goalRing.scale.set(tol, tol, 1);
    }

    this.updateFov(r);
  }

  // Field of view from the camera centre, yaw = stance yaw + pan, pitched down by tilt; corner rays
  // are cut where they meet the floor (or at 8 m above the horizon).
  updateFov(r) {
    const show = !!(r && r.camera && r.camera.z > 0.05); // (0, 0, 0): the guidance has no camera pose yet
    this.fov.visible = this.fovFill.visible = this.gaze.visible = this.camBody.visible = show;
    if (!show) return;
    const c = new THREE.Vector3(r.camera.x, r.camera.y, r.camera.z);
    const yaw = r.stance.yaw + r.pan;
    const pitch = r.tilt; // positive looks down
    // Camera basis in world: forward f, left l, up u.
    const f = new THREE.Vector3(Math.cos(yaw) * Math.cos(pitch), Math.sin(yaw) * Math.cos(pitch), -Math.sin(pitch));
    const l = new THREE.Vector3(-Math.sin(yaw), Math.cos(yaw), 0);
    const u = new THREE.Vector3().crossVectors(f, l);
    const { fx, fy, width, height } = this.camera;
    const tx = width / 2 / fx;
    const ty = height / 2 / fy;
    const corners = [[1, 1], [-1, 1], [-1, -1], [1, -1]].map(([sx, sy]) => {
      const d = f.clone().addScaledVector(l, sx * tx).addScaledVector(u, sy * ty).normalize();
      let len = 8;
      if (d.z < -1e-3) len = Math.min(len, -c.z / d.z);
      return c.clone().addScaledVector(d, len);
    });
    this.camBody.position.copy(c).addScaledVector(u, -0.03);
    this.camBody.rotation.set(0, 0, yaw);
    const pos = this.fov.geometry.getAttribute('position');
    let k = 0;
    for (let i = 0; i < 4; i += 1) {
      pos.setXYZ(k++, c.x, c.y, c.z);
      pos.setXYZ(k++, corners[i].x, corners[i].y, corners[i].z);
      const n = corners[(i + 1) % 4];
      pos.setXYZ(k++, corners[i].x, corners[i].y, corners[i].z + 0.003);
      pos.setXYZ(k++, n.x, n.y, n.z + 0.003);
    }
    pos.needsUpdate = true;
    this.fov.geometry.setDrawRange(0, k);
    const fill = this.fovFill.geometry.getAttribute('position');
    const tri = [0, 1, 2, 0, 2, 3];
    for (let i = 0; i < 6; i += 1) fill.setXYZ(i, corners[tri[i]].x, corners[tri[i]].y, corners[tri[i]].z + 0.002);
    fill.needsUpdate = true;
    this.fovFill.geometry.computeBoundingSphere();
    let glen = 6;
    if (f.z < -1e-3) glen = Math.min(glen, -c.z / f.z);
    const g = this.gaze.geometry.getAttribute('position');
    g.setXYZ(0, c.x, c.y, c.z);
    g.setXYZ(1, c.x + f.x * glen, c.y + f.y * glen, c.z + f.z * glen);
    g.needsUpdate = true;
    this.gaze.computeLineDistances();
  }

  setShowTruth(on) {
    this.showTruth = on;
    if (this.lastState) this.update(this.lastState);
  }

  setFollow(on) {
    this.follow = on;
  }

  frame() {
    const r = this.lastState && this.lastState.robot;
    if (this.follow && r) {
      const t = this.controls.target;
      const dx = r.stance.x + 1.2 * Math.cos(r.stance.yaw) - t.x;
      const dy = r.stance.y + 1.2 * Math.sin(r.stance.yaw) - t.y;
      t.x += dx;
      t.y += dy;
      this.view.position.x += dx;
      this.view.position.y += dy;
      this.controls.update();
    }
    this.renderer.render(this.scene, this.view);
    this.frames += 1;
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 1);
    const h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.canvas.style.width = `${w}px`;
    this.canvas.style.height = `${h}px`;
    this.view.aspect = w / h;
    this.view.updateProjectionMatrix();
  }

  // Page (CSS pixel) coordinates of a world point; used by the pointer code and the browser tests.
  project(x, y, z = 0) {
    const v = this.tmp.v.set(x, y, z).project(this.view);
    const rect = this.canvas.getBoundingClientRect();
    return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height, visible: v.z < 1 && v.z > -1 };
  }

  floorPoint(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    this.tmp.v2.set(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(this.tmp.v2, this.view);
    const hit = new THREE.Vector3();
    return this.raycaster.ray.intersectPlane(this.floorPlane, hit) ? hit : null;
  }

  // The nearest obstacle drawn (truth ghost or map) under a page point, or null.
  obstacleAt(clientX, clientY) {
    const rect = this.canvas.getBoundingClientRect();
    this.tmp.v2.set(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(this.tmp.v2, this.view);
    const b = this.batches;
    const batches = [b.truthBoxes, b.truthCylinders, b.bodies, b.shells].filter((batch) => batch.size > 0);
    const hits = this.raycaster.intersectObjects(batches.map((batch) => batch.mesh), false);
    if (!hits.length) return null;
    return batches.find((batch) => batch.mesh === hits[0].object).owners[hits[0].instanceId];
  }

  pick(clientX, clientY) {
    if (!this.onPick) return;
    this.onPick({ floor: this.floorPoint(clientX, clientY), obstacle: this.obstacleAt(clientX, clientY), clientX, clientY });
  }

  // Frames the walking area (called when a scenario arrives).
  frameArea() {
    if (!this.areaCentre) return;
    const [cx, cy] = this.areaCentre;
    this.controls.target.set(cx, cy, 0);
    this.view.position.set(cx - 4.5, cy - 5.0, 5.0);
    this.controls.update();
  }

  memoryInfo() {
    const m = this.renderer.info.memory;
    return { geometries: m.geometries, textures: m.textures, programs: this.renderer.info.programs ? this.renderer.info.programs.length : 0 };
  }

  // WebGL draw calls of the last frame drawn (three.js resets the count at every render).
  drawCalls() {
    return this.renderer.info.render.calls;
  }

  dispose() {
    this.running = false;
    cancelAnimationFrame(this.raf);
    this.resizeObserver.disconnect();
    this.canvas.removeEventListener('pointerdown', this.onPointerDown);
    this.canvas.removeEventListener('pointerup', this.onPointerUp);
    this.controls.dispose();
    this.scene.traverse((o) => {
      if (o.isInstancedMesh) o.dispose();
      if (o.geometry) o.geometry.dispose();
      if (o.material) o.material.dispose();
    });
    for (const t of this.numberTextures) t.dispose();
    this.renderer.dispose();
    this.canvas.remove();
  }
}
