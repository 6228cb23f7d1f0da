// WebSocket client of /ws: `hello`, then `state` messages and binary image frames. Reconnects by
// itself with exponential backoff (0.5 s doubling up to 5 s) after the daemon goes away, and tells
// the page about every change so it can mark what is on screen as stale.
import { normaliseHello, normaliseState, parseImageFrame } from './protocol.js';

export const BACKOFF = { firstMs: 500, maxMs: 5000, factor: 2 };

export class Connection {
  constructor({ token = () => '', images = 'left', onHello, onState, onImage, onStatus, onUnauthorized }) {
    this.onUnauthorized = onUnauthorized;
    this.token = token;
    this.images = images;
    this.onHello = onHello;
    this.onState = onState;
    this.onImage = onImage;
    this.onStatus = onStatus;
    this.ws = null;
    this.delayMs = BACKOFF.firstMs;
    this.timer = 0;
    this.closed = false;
    this.status = 'connecting';
    this.attempts = 0;
    this.lastError = '';
  }

  url() {
    const proto = window.location.protocol === 'https:' ? 'wss:' : 'ws:';
    const t = this.token();
    return `${proto}//${window.location.host}/ws${t ? `?token=${encodeURIComponent(t)}` : ''}`;
  }

  setStatus(status, detail = '') {
    this.status = status;
    this.lastError = detail;
    this.onStatus?.(status, detail);
  }

  open() {
    this.closed = false;
    window.clearTimeout(this.timer);
    this.attempts += 1;
    this.setStatus('connecting');
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (e) {
      this.scheduleReconnect(String(e));
      return;
    }
    ws.binaryType = 'arraybuffer';
    this.ws = ws;
    let gotHello = false;
    let refused = false;
    ws.onopen = () => {
      this.subscribe(this.images);
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data === 'string') {
        let msg;
        try {
          msg = JSON.parse(ev.data);
        } catch {
          console.warn('ws: text frame is not JSON');
          return;
        }
        if (msg.type === 'hello') {
          gotHello = true;
          this.delayMs = BACKOFF.firstMs;
          this.setStatus('live');
          this.onHello?.(normaliseHello(msg), msg);
        } else if (msg.type === 'state') {
          if (!gotHello && this.status !== 'live') this.setStatus('live');
          this.onState?.(normaliseState(msg), msg);
        } else if (msg.type === 'error') {
          const code = msg.error && msg.error.code;
          if (code === 'unauthorized') {
            refused = true;
            this.onUnauthorized?.();
          } else console.warn(`ws: server error ${code}: ${msg.error && msg.error.message}`);
        }
      } else {
        try {
          this.onImage?.(parseImageFrame(ev.data));
        } catch (e) {
          console.warn(`ws: bad image frame: ${e.message}`);
        }
      }
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws) return;
      this.ws = null;
      if (this.closed) {
        this.setStatus('closed');
        return;
      }
      // Closed before hello: the daemon is down, or it refused the upgrade (a missing or wrong token).
      if (!gotHello && ev.code === 1008) refused = true;
      const detail = refused ? 'refused: the server wants a token' : (gotHello ? `connection lost (${ev.code})` : `refused or unreachable (${ev.code})`);
      this.scheduleReconnect(detail);
    };
    ws.onerror = () => {
      // onclose follows and does the work; nothing to log here (Chrome already prints the failure).
    };
  }

  scheduleReconnect(detail) {
    const wait = this.delayMs;
    this.delayMs = Math.min(this.delayMs * BACKOFF.factor, BACKOFF.maxMs);
    this.setStatus('reconnecting', `${detail}; retry in ${(wait / 1000).toFixed(1)} s`);
    this.timer = window.setTimeout(() => this.open(), wait);
  }

  // Reconnect now (for a new token): drop the socket, reset the backoff.
  restart() {
    this.delayMs = BACKOFF.firstMs;
    const ws = this.ws;
    this.ws = null;
    if (ws) ws.close();
    this.open();
  }

  subscribe(images) {
    this.images = images;
    if (this.ws && this.ws.readyState === WebSocket.OPEN) {
      this.ws.send(JSON.stringify({ type: 'subscribe', images }));
    }
  }

  close() {
    this.closed = true;
    window.clearTimeout(this.timer);
    if (this.ws) this.ws.close();
  }
}
