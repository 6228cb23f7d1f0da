// REST client for /api/v1 (CONTRACT.md section 4). Mutating calls carry the bearer token when one is
// set; a 401 is reported through onUnauthorized so the page can ask the operator for a token.

const TOKEN_KEY = 'walkguide.token';

export class ApiError extends Error {
  constructor(status, code, message) {
    super(message);
    this.status = status;
    this.code = code;
  }
}

export class Api {
  constructor({ base = '', onUnauthorized = () => {} } = {}) {
    this.base = base;
    this.onUnauthorized = onUnauthorized;
    const fromUrl = new URLSearchParams(window.location.search).get('token');
    this.token = fromUrl || window.localStorage.getItem(TOKEN_KEY) || '';
  }

  setToken(token) {
    this.token = token.trim();
    if (this.token) window.localStorage.setItem(TOKEN_KEY, this.token);
    else window.localStorage.removeItem(TOKEN_KEY);
  }

  async request(method, path, body) {
    const headers = {};
    if (body !== undefined) headers['Content-Type'] = 'application/json';
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const res = await fetch(`${this.base}/api/v1/${path}`, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
      cache: 'no-store',
    });
    const text = await res.text();
    let data = null;
    if (text) {
      try {
        data = JSON.parse(text);
      } catch {
        data = null;
      }
    }
    if (!res.ok) {
      const err = data && data.error ? data.error : {};
      if (res.status === 401) this.onUnauthorized();
      throw new ApiError(res.status, err.code ?? String(res.status), err.message ?? `${method} ${path}: HTTP ${res.status}`);
    }
    return data;
  }

  health() { return this.request('GET', 'health'); }
  state() { return this.request('GET', 'state'); }
  scenario() { return this.request('GET', 'scenario'); }
  scenarios() { return this.request('GET', 'scenarios'); }
  start() { return this.request('POST', 'start'); }
  stop() { return this.request('POST', 'stop'); }
  reset(scenario) { return this.request('POST', 'reset', scenario ? { scenario } : undefined); }
  setGoal(x, y, tolerance = 0.15) { return this.request('POST', 'goal', { x, y, tolerance }); }
  addObstacle(obstacle) { return this.request('POST', 'obstacles', obstacle); }
  removeObstacle(id) { return this.request('DELETE', `obstacles/${encodeURIComponent(id)}`); }
}
