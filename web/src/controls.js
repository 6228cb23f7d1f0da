// Operator controls: Start, STOP (button and Space), reset with a shipped scenario, what a click in
// the 3D view does (set goal, drop a barrier/box/staircase, remove an obstacle), view toggles, and a
// token field that appears when the server answers 401.

// Obstacles the operator can drop, in scenario format (CONTRACT.md section 1); sizes as in the
// contract's example so they behave like the shipped ones.
export const DROP_TEMPLATES = {
  barrier: { kind: 'box', length: 0.04, width: 0.80, height: 0.08, gray: 60 },
  box: { kind: 'box', length: 0.40, width: 0.50, height: 0.45, gray: 90 },
  stairs: { kind: 'stairs', width: 1.0, gray: 120, steps: [{ depth: 0.30, rise: 0.06 }, { depth: 0.30, rise: 0.06 }, { depth: 0.60, rise: 0.06 }] },
};

const TOOLS = [
  ['goal', 'Set goal'],
  ['barrier', 'Drop barrier'],
  ['box', 'Drop box'],
  ['stairs', 'Drop stairs'],
  ['remove', 'Remove obstacle'],
];

function el(tag, props = {}, children = []) {
  const e = document.createElement(tag);
  Object.assign(e, props);
  for (const c of children) e.append(c);
  return e;
}

export class Controls {
  constructor({ api, onToast, onToken, onToggleTruth, onToggleRight, onToggleFollow, getState }) {
    this.api = api;
    this.toast = onToast;
    this.onToken = onToken;
    this.onToggleTruth = onToggleTruth;
    this.onToggleRight = onToggleRight;
    this.onToggleFollow = onToggleFollow;
    this.getState = getState;
    this.tool = 'goal';
    this.dropCount = 0;
  }

  init({ header, toolbar }) {
    this.header = header;
    this.toolbar = toolbar;
    const run = async (label, fn) => {
      try {
        await fn();
      } catch (e) {
        this.toast(`${label} failed: ${e.message}`, 'error');
      }
    };

    this.startBtn = el('button', { id: 'btn-start', className: 'btn btn-start', textContent: '▶ Start', title: 'Walk toward the goal (POST /api/v1/start)' });
    this.startBtn.addEventListener('click', () => { this.startBtn.blur(); run('Start', () => this.api.start()); });
    this.stopBtn = el('button', { id: 'btn-stop', className: 'btn btn-stop', textContent: '■ STOP', title: 'Finish the current step and stand still (Space)' });
    this.stopBtn.append(el('span', { className: 'kbd', textContent: 'Space' }));
    this.stopBtn.addEventListener('click', () => { this.stopBtn.blur(); this.stop(); });

    this.scenarioSel = el('select', { id: 'scenario-select', title: 'Shipped scenarios' });
    this.resetBtn = el('button', { id: 'btn-reset', className: 'btn', textContent: '⟲ Reset', title: 'Restart the world with the selected scenario' });
    this.resetBtn.addEventListener('click', () => {
      this.resetBtn.blur();
      run('Reset', async () => {
        await this.api.reset(this.scenarioSel.value || undefined);
        this.toast(`reset: ${this.scenarioSel.value || 'current scenario'}`);
      });
    });

    this.tokenBox = el('span', { className: 'token-box hidden' });
    this.tokenInput = el('input', { id: 'token', type: 'password', placeholder: 'access token', autocomplete: 'off' });
    const tokenBtn = el('button', { className: 'btn', textContent: 'Use token' });
    tokenBtn.addEventListener('click', () => {
      this.api.setToken(this.tokenInput.value);
      this.onToken();
      this.toast('token set; reconnecting');
    });
    this.tokenInput.addEventListener('keydown', (e) => { if (e.key === 'Enter') tokenBtn.click(); });
    this.tokenBox.append(el('label', { textContent: 'Server wants a token: ' }), this.tokenInput, tokenBtn);

    header.append(
      el('span', { className: 'group' }, [this.startBtn]),
      el('span', { className: 'group' }, [el('label', { textContent: 'Scenario ' }), this.scenarioSel, this.resetBtn]),
      this.tokenBox,
      el('span', { className: 'spacer' }),
      this.stopBtn,
    );

    // Toolbar over the 3D view.
    const tools = el('span', { className: 'tools' }, [el('span', { className: 'tools-label', textContent: 'Click on the floor:' })]);
    this.toolBtns = {};
    for (const [key, label] of TOOLS) {
      const b = el('button', { className: 'tool', textContent: label });
      b.dataset.tool = key;
      b.addEventListener('click', () => { b.blur(); this.setTool(key); });
      this.toolBtns[key] = b;
      tools.append(b);
    }
    const truth = el('input', { type: 'checkbox', id: 'toggle-truth', checked: true });
    truth.addEventListener('change', () => this.onToggleTruth(truth.checked));
    const right = el('input', { type: 'checkbox', id: 'toggle-right' });
    right.addEventListener('change', () => this.onToggleRight(right.checked));
    this.followBtn = el('button', { id: 'btn-follow', className: 'tool', textContent: 'Follow robot' });
    this.followBtn.addEventListener('click', () => {
      this.followBtn.blur();
      const on = !this.followBtn.classList.contains('active');
      this.followBtn.classList.toggle('active', on);
      this.onToggleFollow(on);
    });
    toolbar.append(
      tools,
      el('span', { className: 'spacer' }),
      el('label', { className: 'check' }, [truth, ' true obstacles (ghost)']),
      el('label', { className: 'check' }, [right, ' right camera']),
      this.followBtn,
    );
    this.setTool('goal');

    this.onKey = (e) => {
      if (e.code !== 'Space' && e.key !== ' ') return;
      const t = e.target;
      if (t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.tagName === 'SELECT')) return;
      e.preventDefault();
      if (e.type === 'keydown' && !e.repeat) this.stop();
    };
    window.addEventListener('keydown', this.onKey, true);
    window.addEventListener('keyup', this.onKey, true);
  }

  setSimulation(on) {
    for (const k of ['barrier', 'box', 'stairs', 'remove']) this.toolBtns[k].disabled = !on;
    if (!on && this.tool !== 'goal') this.setTool('goal');
  }

  setTool(key) {
    this.tool = key;
    for (const [k, b] of Object.entries(this.toolBtns)) b.classList.toggle('active', k === key);
  }

  async stop() {
    this.stopBtn.classList.add('pressed');
    window.setTimeout(() => this.stopBtn.classList.remove('pressed'), 250);
    try {
      await this.api.stop();
      this.toast('STOP sent: the robot finishes its step and stands still');
    } catch (e) {
      this.toast(`STOP failed: ${e.message}`, 'error');
    }
  }

  showToken(show) {
    this.tokenBox.classList.toggle('hidden', !show);
    if (show) this.tokenInput.focus();
  }

  setScenarios(list, current) {
    const names = [];
    const items = Array.isArray(list) ? list : (list && Array.isArray(list.scenarios) ? list.scenarios : []);
    for (const s of items) {
      if (typeof s === 'string') names.push([s, s]);
      else if (s && s.name) names.push([s.name, s.description ? `${s.name} — ${s.description}` : s.name]);
    }
    this.scenarioSel.replaceChildren(...names.map(([v, t]) => el('option', { value: v, textContent: t.length > 60 ? `${t.slice(0, 57)}…` : t })));
    if (current) this.scenarioSel.value = current;
  }

  // A click in the 3D view, already resolved to a floor point and/or an obstacle.
  async onPick({ floor, obstacle }) {
    const st = this.getState();
    try {
      if (this.tool === 'goal') {
        if (!floor) return;
        await this.api.setGoal(+floor.x.toFixed(3), +floor.y.toFixed(3), st && st.goal ? st.goal.tolerance : 0.15);
        this.toast(`goal set to (${floor.x.toFixed(2)}, ${floor.y.toFixed(2)})`);
      } else if (this.tool === 'remove') {
        const id = obstacle && (obstacle.sourceId || obstacle.id);
        if (!id) { this.toast('no obstacle under the pointer', 'error'); return; }
        await this.api.removeObstacle(id);
        this.toast(`removed obstacle ${id}`);
      } else if (DROP_TEMPLATES[this.tool]) {
        if (!floor) return;
        const yawDeg = st && st.robot ? (st.robot.stance.yaw * 180) / Math.PI : 0;
        this.dropCount += 1;
        const id = `op-${this.tool}-${this.dropCount}-${Date.now() % 100000}`;
        const body = { id, ...DROP_TEMPLATES[this.tool], x: +floor.x.toFixed(3), y: +floor.y.toFixed(3), yaw_deg: +yawDeg.toFixed(1) };
        await this.api.addObstacle(body);
        this.toast(`dropped ${this.tool} ${id} at (${floor.x.toFixed(2)}, ${floor.y.toFixed(2)})`);
      }
    } catch (e) {
      this.toast(`${this.tool}: ${e.message}`, 'error');
    }
  }

  dispose() {
    window.removeEventListener('keydown', this.onKey, true);
    window.removeEventListener('keyup', this.onKey, true);
    this.header.replaceChildren();
    this.toolbar.replaceChildren();
  }
}
