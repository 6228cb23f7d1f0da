// Camera panel: the latest left (and on request right) image with the detected segments drawn over
// it, coloured by label, and the free region's contour projected from the floor into the image. One
// 2D canvas per camera, redrawn in place; decoded bitmaps are closed as soon as they are drawn.

export const LABEL_COLOURS = { boundary: '#ff7f0e', base: '#00c853', object: '#ff1744', other: '#40c4ff' };
const FREE_COLOUR = '#ffee58';

function cameraBasis(r) {
  const yaw = r.stance.yaw + r.pan;
  const p = r.tilt;
  const f = [Math.cos(yaw) * Math.cos(p), Math.sin(yaw) * Math.cos(p), -Math.sin(p)];
  const l = [-Math.sin(yaw), Math.cos(yaw), 0];
  const u = [f[1] * l[2] - f[2] * l[1], f[2] * l[0] - f[0] * l[2], f[0] * l[1] - f[1] * l[0]];
  return { f, l, u };
}

export class CameraPanel {
  constructor() {
    this.images = { left: null, right: null };
    this.state = null;
    this.intr = { width: 640, height: 480, fx: 560, fy: 560, cx: 319.5, cy: 239.5, baseline: 0.24 };
    this.imageSeq = { left: -1, right: -1 };
    this.imageCount = 0;
    this.showRight = false;
    this.pending = { left: null, right: null };
    this.decoding = { left: false, right: false };
  }

  init(container) {
    this.container = container;
    this.views = {};
    for (const cam of ['left', 'right']) {
      const wrap = document.createElement('div');
      wrap.className = `camera-view camera-${cam}`;
      const canvas = document.createElement('canvas');
      canvas.width = this.intr.width;
      canvas.height = this.intr.height;
      canvas.dataset.camera = cam;
      const tag = document.createElement('div');
      tag.className = 'camera-tag';
      tag.textContent = `${cam} camera`;
      wrap.append(canvas, tag);
      container.appendChild(wrap);
      this.views[cam] = { wrap, canvas, g: canvas.getContext('2d'), bitmap: null };
    }
    this.setShowRight(false);
    this.drawPlaceholder('left');
  }

  setIntrinsics(c) {
    this.intr = { ...this.intr, ...c };
    for (const cam of ['left', 'right']) {
      const v = this.views[cam];
      if (v.canvas.width !== c.width || v.canvas.height !== c.height) {
        v.canvas.width = c.width;
        v.canvas.height = c.height;
      }
    }
  }

  setShowRight(on) {
    this.showRight = on;
    this.views.right.wrap.style.display = on ? '' : 'none';
  }

  drawPlaceholder(cam) {
    const { g, canvas } = this.views[cam];
    g.fillStyle = '#20252b';
    g.fillRect(0, 0, canvas.width, canvas.height);
    g.fillStyle = '#9aa5b1';
    g.font = '20px sans-serif';
    g.textAlign = 'center';
    g.fillText('waiting for camera images…', canvas.width / 2, canvas.height / 2);
  }

  // A binary frame: decode off the main path; if frames come faster than they decode, keep only
  // the newest (never a backlog).
  onImage(frame) {
    const cam = frame.camera === 'right' ? 'right' : 'left';
    this.pending[cam] = frame;
    if (!this.decoding[cam]) this.decodeNext(cam);
  }

  async decodeNext(cam) {
    const frame = this.pending[cam];
    if (!frame) return;
    this.pending[cam] = null;
    this.decoding[cam] = true;
    try {
      const bitmap = await createImageBitmap(new Blob([frame.bytes], { type: frame.mime }));
      const v = this.views[cam];
      if (v.bitmap) v.bitmap.close();
      v.bitmap = bitmap;
      this.imageSeq[cam] = frame.seq;
      this.imageCount += 1;
      this.draw(cam);
    } catch (e) {
      console.warn(`camera: could not decode a ${frame.mime} frame: ${e.message}`);
    } finally {
      this.decoding[cam] = false;
      if (this.pending[cam]) this.decodeNext(cam);
    }
  }

  update(st) {
    this.state = st;
    this.draw('left');
    if (this.showRight) this.draw('right');
  }

  project(r, basis, x, y, z, cam) {
    const off = cam === 'right' ? this.intr.baseline : 0;
    // The right camera sits at +baseline along the left camera's x (image right = -left).
    const cx = r.camera.x - basis.l[0] * off;
    const cy = r.camera.y - basis.l[1] * off;
    const cz = r.camera.z - basis.l[2] * off;
    const d = [x - cx, y - cy, z - cz];
    const xc = -(d[0] * basis.l[0] + d[1] * basis.l[1] + d[2] * basis.l[2]);
    const yc = -(d[0] * basis.u[0] + d[1] * basis.u[1] + d[2] * basis.u[2]);
    const zc = d[0] * basis.f[0] + d[1] * basis.f[1] + d[2] * basis.f[2];
    if (zc < 0.05) return null;
    return [this.intr.fx * (xc / zc) + this.intr.cx, this.intr.fy * (yc / zc) + this.intr.cy];
  }

  draw(cam) {
    const v = this.views[cam];
    const { g, canvas } = v;
    if (!v.bitmap) {
      this.drawPlaceholder(cam);
    } else {
      g.drawImage(v.bitmap, 0, 0, canvas.width, canvas.height);
    }
    const st = this.state;
    if (!st) return;
    const sx = canvas.width / this.intr.width;
    const sy = canvas.height / this.intr.height;
    // Free region contour (floor polygon seen from the camera's estimated pose).
    const r = st.robot;
    if (r && r.camera && r.camera.z > 0.05 && st.freeRegion.length > 2) {
      const basis = cameraBasis(r);
      g.save();
      g.strokeStyle = FREE_COLOUR;
      g.lineWidth = 2;
      g.setLineDash([8, 5]);
      g.beginPath();
      let started = false;
      for (const [x, y] of st.freeRegion) {
        const p = this.project(r, basis, x, y, 0, cam);
        if (!p) { started = false; continue; }
        if (!started) { g.moveTo(p[0] * sx, p[1] * sy); started = true; } else g.lineTo(p[0] * sx, p[1] * sy);
      }
      g.closePath();
      g.stroke();
      g.restore();
    }
    // Detected segments belong to the left image.
    if (cam === 'left') {
      g.lineWidth = 2.5;
      for (const [u1, v1, u2, v2, label] of st.lines) {
        g.strokeStyle = LABEL_COLOURS[label] ?? LABEL_COLOURS.other;
        g.beginPath();
        g.moveTo(u1 * sx, v1 * sy);
        g.lineTo(u2 * sx, v2 * sy);
        g.stroke();
      }
    }
  }

  // A cheap fingerprint of what the left canvas shows, for the tests ("the image changes").
  fingerprint(cam = 'left') {
    const { g, canvas } = this.views[cam];
    const d = g.getImageData(0, 0, canvas.width, canvas.height).data;
    let h = 2166136261;
    for (let i = 0; i < d.length; i += 97) h = Math.imul(h ^ d[i], 16777619) >>> 0;
    return h;
  }

  dispose() {
    for (const cam of ['left', 'right']) {
      const v = this.views[cam];
      if (v.bitmap) v.bitmap.close();
      v.wrap.remove();
    }
  }
}
