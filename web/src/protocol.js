// The one place that knows the wire format (CONTRACT.md section 4, docs/api.md). Every panel reads
// the normalised view built here, so a renamed field is fixed in one spot. Angles arrive as *_deg
// and are converted to radians here; lengths are metres, world frame S_0 (z up, x forward).

const DEG = Math.PI / 180;

export const MODES = ['idle', 'walking', 'stopped', 'blocked', 'reached', 'failed'];
export const LABELS = ['boundary', 'base', 'object', 'other'];
export const CLASSES = ['step_over', 'go_around', 'stairs'];

function num(v, fallback = 0) {
  return typeof v === 'number' && Number.isFinite(v) ? v : fallback;
}

function angle(obj, name, fallback = 0) {
  if (!obj) return fallback;
  if (typeof obj[`${name}_deg`] === 'number') return obj[`${name}_deg`] * DEG;
  return fallback;
}

// A planar pose {x, y, yaw}: accepts {pose: {x, y, yaw_deg}} or the fields inline.
export function pose2(obj) {
  if (!obj) return { x: 0, y: 0, yaw: 0 };
  const p = obj.pose && typeof obj.pose === 'object' ? obj.pose : obj;
  return { x: num(p.x), y: num(p.y), yaw: angle(p, 'yaw') };
}

function point3(p) {
  if (Array.isArray(p)) return { x: num(p[0]), y: num(p[1]), z: num(p[2]) };
  if (p && typeof p === 'object') return { x: num(p.x), y: num(p.y), z: num(p.z) };
  return null;
}

function polygon(p) {
  if (!Array.isArray(p)) return [];
  const out = [];
  for (const q of p) {
    if (Array.isArray(q) && q.length >= 2) out.push([num(q[0]), num(q[1])]);
    else if (q && typeof q === 'object') out.push([num(q.x), num(q.y)]);
  }
  return out;
}

// One obstacle of the map or of the truth.
export function obstacle(o, fromTruth = false) {
  const size = o.size && typeof o.size === 'object' ? o.size : o;
  const unc = o.uncertainty && typeof o.uncertainty === 'object' ? o.uncertainty : {};
  const p = pose2(o);
  let cls = o.class ?? o.cls;
  const kind = o.kind ?? null;
  if (!cls) cls = kind === 'stairs' ? 'stairs' : 'go_around';
  const steps = Array.isArray(o.steps) ? o.steps.map((s) => ({ depth: num(s.depth), rise: num(s.rise) })) : [];
  let length = num(size.length);
  let width = num(size.width);
  let height = num(size.height);
  if (kind === 'cylinder' && typeof o.radius === 'number') {
    length = width = 2 * o.radius;
  }
  if (steps.length && !length) length = steps.reduce((a, s) => a + s.depth, 0);
  if (steps.length && !height) height = steps.reduce((a, s) => a + s.rise, 0);
  return {
    id: String(o.id ?? ''),
    sourceId: o.source_id != null && o.source_id !== '' ? String(o.source_id) : (fromTruth ? String(o.id ?? '') : ''),
    cls,
    kind,
    x: p.x,
    y: p.y,
    yaw: p.yaw,
    z: num(o.z ?? (o.pose && o.pose.z)),
    length,
    width,
    height,
    steps,
    sigmaPos: num(unc.sigma_pos ?? unc.pos ?? unc.position),
    sigmaSize: num(unc.sigma_size ?? unc.size),
    sigmaYaw: unc.sigma_yaw_deg != null ? num(unc.sigma_yaw_deg) * DEG : angle(unc, 'yaw'),
    fullyVisible: o.fully_visible !== false,
  };
}

function foot(f) {
  if (!f) return null;
  const p = pose2(f);
  const pt = point3(f.pose && typeof f.pose === 'object' ? f.pose : f);
  return { x: p.x, y: p.y, z: pt ? pt.z : 0, yaw: p.yaw };
}

function robot(r) {
  if (!r || typeof r !== 'object') return null;
  // guidanced sends stance: "left"|"right", stance_foot: {x, y, z, yaw_deg}, swing_foot: {...}.
  const stanceObj = r.stance_foot && typeof r.stance_foot === 'object' ? r.stance_foot
    : (r.stance && typeof r.stance === 'object' ? r.stance : (r.stance_pose ?? r));
  const st = pose2(stanceObj);
  const stanceZ = num(r.stance_z ?? stanceObj.z ?? (stanceObj.pose && stanceObj.pose.z));
  const stanceFoot = typeof r.stance === 'string' ? r.stance : (stanceObj.foot ?? 'left');
  let swing = null;
  const sw = r.swing_foot ?? r.swing;
  if (sw && typeof sw === 'object') {
    const s = point3(sw.position ?? sw);
    swing = { x: s.x, y: s.y, z: s.z, yaw: angle(sw, 'yaw', st.yaw) };
  }
  if (swing && typeof r.swing_yaw_deg === 'number') swing.yaw = r.swing_yaw_deg * DEG;
  const head = r.head && typeof r.head === 'object' ? r.head : r;
  const cam = point3(r.camera && typeof r.camera === 'object' ? (r.camera.position ?? r.camera) : null);
  return {
    stanceFoot,
    stance: { x: st.x, y: st.y, z: stanceZ, yaw: st.yaw },
    swing,
    pan: angle(head, 'pan'),
    tilt: angle(head, 'tilt'),
    camera: cam,
    gazeReason: r.gaze_reason ?? head.gaze_reason ?? '',
  };
}

function plan(p) {
  if (!p || typeof p !== 'object') return null;
  const footholds = Array.isArray(p.footholds)
    ? p.footholds.map((f) => ({ ...foot(f), foot: f.foot ?? '', primitive: f.primitive ?? '' }))
    : [];
  return {
    status: p.status ?? '',
    footholds,
    cost: num(p.cost, NaN),
    nodesExpanded: num(p.nodes_expanded, NaN),
    planningMs: num(p.planning_ms ?? p.planning_time_ms ?? (typeof p.planning_time_s === 'number' ? p.planning_time_s * 1000 : undefined), NaN),
    withinDeadline: p.within_deadline !== false,
    refusal: p.refusal ?? p.refusal_reason ?? '',
    // Footholds from this index on no longer check against the map (it changed after planning).
    outdatedFrom: Number.isInteger(p.outdated_from) ? p.outdated_from : footholds.length,
  };
}

function lines(l) {
  if (!Array.isArray(l)) return [];
  const out = [];
  for (const s of l) {
    if (Array.isArray(s) && s.length >= 4) out.push([num(s[0]), num(s[1]), num(s[2]), num(s[3]), String(s[4] ?? 'other')]);
  }
  return out;
}

// Normalised `state`. Unknown extra fields are ignored; missing ones get neutral values.
export function normaliseState(s) {
  const map = s.map && typeof s.map === 'object' && !Array.isArray(s.map) ? s.map : { obstacles: Array.isArray(s.map) ? s.map : [] };
  const truth = s.truth && typeof s.truth === 'object' ? s.truth : null;
  const goal = s.goal && typeof s.goal === 'object' ? { x: num(s.goal.x), y: num(s.goal.y), tolerance: num(s.goal.tolerance, 0.15) } : null;
  return {
    seq: num(s.seq),
    t: num(s.t),
    step: num(s.step),
    mode: String(s.mode ?? 'idle'),
    outcome: s.outcome ?? '',
    scenario: s.scenario ?? '',
    robot: robot(s.robot),
    goal,
    map: {
      obstacles: Array.isArray(map.obstacles) ? map.obstacles.map((o) => obstacle(o)) : [],
      boundary: polygon(map.boundary ?? map.boundary_seen ?? s.boundary_seen),
    },
    plan: plan(s.plan),
    lines: lines(s.lines),
    freeRegion: polygon(s.free_region),
    truth: truth
      ? {
          obstacles: Array.isArray(truth.obstacles) ? truth.obstacles.map((o) => obstacle(o, true)) : [],
          robot: robot(truth.robot),
        }
      : null,
    // Optional extras a server may add (walk-result/1 style); used by the plots when present.
    estimates: Array.isArray(s.estimates) ? s.estimates : null,
    approach: Array.isArray(s.approach) ? s.approach : null,
  };
}

// The `hello` message: camera intrinsics and the robot model.
export function normaliseHello(h) {
  const c = h.camera && typeof h.camera === 'object' ? (h.camera.left ?? h.camera) : {};
  const width = num(c.width, 640);
  const height = num(c.height, 480);
  let fx = num(c.fx, NaN);
  let fy = num(c.fy, NaN);
  if (!Number.isFinite(fx) && typeof c.hfov_deg === 'number') fx = width / 2 / Math.tan((c.hfov_deg * DEG) / 2);
  if (!Number.isFinite(fy) && typeof c.vfov_deg === 'number') fy = height / 2 / Math.tan((c.vfov_deg * DEG) / 2);
  if (!Number.isFinite(fx)) fx = width / 2 / Math.tan((55 * DEG) / 2);
  if (!Number.isFinite(fy)) fy = fx;
  const r = h.robot && typeof h.robot === 'object' ? h.robot : { model: h.robot };
  const footSize = r.foot && typeof r.foot === 'object' ? r.foot : {};
  const area = Array.isArray(h.area) ? { polygon: h.area } : (h.area && typeof h.area === 'object' ? h.area : null);
  return {
    version: h.version ?? '',
    scenario: typeof h.scenario === 'object' && h.scenario ? (h.scenario.name ?? '') : (h.scenario ?? ''),
    camera: {
      width,
      height,
      fx,
      fy,
      cx: num(c.cx, (width - 1) / 2),
      cy: num(c.cy, (height - 1) / 2),
      baseline: num(c.baseline ?? (h.camera && h.camera.baseline), 0.24),
    },
    robotModel: String(r.model ?? r.name ?? ''),
    footLength: num(footSize.length ?? r.foot_length, 0.22),
    footWidth: num(footSize.width ?? r.foot_width, 0.12),
    area: area ? { polygon: polygon(area.polygon), borderWidth: num(area.border_width, 0.1) } : null,
    simulation: h.simulation !== false,
  };
}

// Binary image frame: 4-byte big-endian JSON length, JSON header, encoded image bytes.
export function parseImageFrame(buf) {
  if (!(buf instanceof ArrayBuffer) || buf.byteLength < 4) throw new Error('image frame shorter than its length prefix');
  const n = new DataView(buf).getUint32(0, false);
  if (4 + n > buf.byteLength) throw new Error(`image frame header length ${n} exceeds frame size ${buf.byteLength}`);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const encoding = String(header.encoding ?? 'jpeg').toLowerCase();
  const mime = encoding === 'png' ? 'image/png' : 'image/jpeg';
  return {
    seq: num(header.seq),
    camera: String(header.camera ?? 'left'),
    width: num(header.width),
    height: num(header.height),
    mime,
    bytes: new Uint8Array(buf, 4 + n),
  };
}

// Shortest floor-plane distance from point (px, py) to an obstacle's base rectangle (0 inside).
export function distanceToBase(o, px, py) {
  const c = Math.cos(o.yaw);
  const s = Math.sin(o.yaw);
  const dx = px - o.x;
  const dy = py - o.y;
  const lx = c * dx + s * dy;
  const ly = -s * dx + c * dy;
  const ex = Math.max(Math.abs(lx) - o.length / 2, 0);
  const ey = Math.max(Math.abs(ly) - o.width / 2, 0);
  return Math.hypot(ex, ey);
}
