// A flight: the arena with the drone, its lasers and its trail coloured by RTV (or alpha), RTV
// and alpha over time, the current return distribution, the link, and the controls: a big
// STOP / LAND button that stays on screen (Esc does the same), emergency stop, set alpha, set
// eta, resume ART. Fed by the run's WebSocket topic from seq 0 (`world`, `frame`,
// `flight_state`), so opening the page mid-flight or after it shows the whole session.
import { h, toast, rafThrottle, figure } from '../dom.js';
import { api, jobOfRun } from '../api.js';
import { subscribe, openedOrTimeout } from '../ws.js';
import { createRiskPanel } from '../riskpanel.js';
import { parseNumber } from '../validate.js';
import { TERMINAL } from '../format.js';
import { limits } from '../api_schema.js';

const MAX_PLOT_POINTS = 6000;  // ten minutes at 10 Hz; older points leave the time plots

export async function mountFlightRun(container, run, header) {
  const id = run.id;
  let job = null;
  let ended = TERMINAL.has(run.status);

  const statePill = h('span', { class: 'state-pill', 'data-testid': 'flight-state' }, run.outcome || (ended ? run.status : 'connecting'));
  const reason = h('span', { class: 'small muted' });
  const frameCount = h('span', { class: 'value', 'data-testid': 'frame-count' }, '0');
  const lagged = h('span', { class: 'value' }, '0');
  const alphaIn = h('input', { type: 'text', value: '0.5', 'aria-label': 'alpha value', 'data-testid': 'alpha-input' });
  const etaIn = h('input', { type: 'text', value: '0.5', 'aria-label': 'eta value', 'data-testid': 'eta-input' });
  const setAlpha = h('button', { type: 'button', 'data-testid': 'set-alpha' }, 'Set alpha');
  const setEta = h('button', { type: 'button', 'data-testid': 'set-eta' }, 'Set eta');
  const resumeArt = h('button', { type: 'button', 'data-testid': 'resume-art' }, 'Resume ART');
  const estop = h('button', { type: 'button', class: 'estop-button', 'data-testid': 'estop', title: 'Motors off at once: the drone drops' }, 'Emergency stop (motors off)');
  const stop = h('button', { type: 'button', class: 'stop-button', 'data-testid': 'stop-land' }, 'STOP / LAND', h('small', {}, 'Esc'));
  const controls = [setAlpha, setEta, resumeArt, estop, stop];

  container.classList.add('has-stop-button');
  // STOP / LAND comes first in the page's tab order (it is fixed on screen, so where it sits in
  // the document does not move it), and it takes the focus at take-off: Enter lands at once.
  container.append(
    stop,
    h('div', { class: 'panel', style: { marginTop: '.8rem' } },
      h('div', { class: 'row' },
        h('div', { class: 'figures' },
          figure('flight state', h('span', { class: 'value' }, statePill, ' ', reason)),
          figure('frames', frameCount), figure('frames dropped (slow link)', lagged)),
        h('span', { class: 'grow' }),
        h('div', { class: 'flight-controls' },
          h('label', {}, 'α ', alphaIn), setAlpha, h('label', {}, 'η ', etaIn), setEta, resumeArt, estop))));
  const panel = createRiskPanel(container, { syncKey: `flight-${id}`, title: `${run.name} flight` });

  const t = [];
  const rtv = [];
  const alpha = [];
  const trail = [];
  let lastFrame = null;
  let frames = 0;
  let dropped = 0;

  const draw = rafThrottle(() => {
    if (t.length > MAX_PLOT_POINTS) {
      const cut = t.length - MAX_PLOT_POINTS;
      t.splice(0, cut); rtv.splice(0, cut); alpha.splice(0, cut);
    }
    panel.setSeries(t, rtv, alpha, trail);
    panel.showFrame(lastFrame);
    frameCount.textContent = String(frames);
    lagged.textContent = String(dropped);
  });

  let focused = false;
  function setState(state, why) {
    if (state === 'flying' && !focused && !stop.disabled) {
      focused = true;
      // Unless the user is typing into a control of the page.
      const typing = document.activeElement && ['INPUT', 'TEXTAREA', 'SELECT'].includes(document.activeElement.tagName);
      if (!typing) stop.focus();
    }
    statePill.textContent = state;
    statePill.className = `state-pill ${state}`;
    reason.textContent = why ? `(${why})` : '';
  }

  function addFrame(f) {
    if (!Number.isFinite(f.x) || !Number.isFinite(f.y)) return;
    frames++;
    t.push(f.t);
    rtv.push(Number.isFinite(f.rtv) ? f.rtv : null);
    alpha.push(Number.isFinite(f.alpha) ? f.alpha : null);
    trail.push({ x: f.x, y: f.y, rtv: f.rtv, alpha: f.alpha });
    lastFrame = f;
    // The step budget is the flight's progress (the server's own rule), live between status reads.
    const budget = (run.config && Number.isInteger(run.config.max_steps)) ? run.config.max_steps : 600;
    if (!ended && header && Number.isFinite(f.step)) header.setProgress(Math.min(1, f.step / budget));
    draw();
  }

  function handle(m) {
    if (m.type === 'world') panel.setWorld(m.data);
    else if (m.type === 'frame') addFrame(m.data);
    else if (m.type === 'flight_state') setState(m.data.state, m.data.reason);
    // The end names the outcome: a stored flight replayed from seq 0 ends on it, not on the last
    // state the session passed through (a collision stops the drone, but it is a collision).
    else if (m.type === 'done' && m.data && m.data.outcome) setState(m.data.outcome, m.data.reason || '');
    else if (m.type === 'lagged') { dropped += (m.data && m.data.dropped) || 0; draw(); }
  }

  const sub = subscribe(`run:${id}`, { since: 0, onMessage: handle });
  await openedOrTimeout(sub);

  // A finished flight whose frames are not in its event history: its stored trajectory.
  if (ended) {
    setTimeout(async () => {
      if (frames > 0) return;
      try {
        const traj = await api.trajectory(id, 1);
        if (traj.world) panel.setWorld(traj.world);
        for (const s of traj.steps || []) addFrame(s);
      } catch { /* nothing stored */ }
    }, 800);
  }

  async function send(op, value, button) {
    if (button) button.disabled = true;
    try {
      if (!job) job = await jobOfRun(id);
      if (!job) throw new Error('this run has no job to command');
      await api.command(job.id, op, value);
      toast(`${op}${value !== undefined ? ' ' + value : ''}: accepted`);
    } catch (err) {
      toast(`${op}: ${err.message}`, { error: true });
    } finally {
      if (button && !ended) button.disabled = false;
    }
  }
  const land = () => send('land', undefined, null);
  stop.addEventListener('click', land);
  estop.addEventListener('click', () => send('estop', undefined, estop));
  resumeArt.addEventListener('click', () => send('resume_art', undefined, resumeArt));
  setAlpha.addEventListener('click', () => {
    const v = parseNumber(alphaIn.value);
    const r = limits().alpha;
    if (!(v >= r.min && v <= r.max)) return toast(`alpha must be a number in [${r.min}, ${r.max}]`, { error: true });
    send('set_alpha', v, setAlpha);
  });
  setEta.addEventListener('click', () => {
    const v = parseNumber(etaIn.value);
    const r = limits().flightEta;
    if (!(v > r.min && v <= r.max)) return toast(`eta must be a number in (${r.min}, ${r.max}]`, { error: true });
    send('set_eta', v, setEta);
  });
  const onKey = (ev) => {
    if (ev.key === 'Escape' && !ended) {
      ev.preventDefault();
      land();
    }
  };
  document.addEventListener('keydown', onKey);

  function showEnded(r) {
    ended = true;
    for (const c of controls) c.disabled = true;
    stop.firstChild.textContent = `Session ended: ${r.outcome || r.status}`;
    stop.querySelector('small').textContent = '';
    if (r.outcome) setState(r.outcome, r.error || '');
  }
  if (ended) showEnded(run);
  jobOfRun(id).then((j) => { job = j; }).catch(() => {});

  // A flight launched with a lease lands when its controlling client goes quiet: this page
  // renews it while it is open (closing the tab is then as safe as pressing LAND, after lease_s).
  const lease = Number(run.config && run.config.lease_s) || 0;
  const keepalive = lease > 0 ? setInterval(async () => {
    if (ended) return;
    try {
      if (!job) job = await jobOfRun(id);
      if (job) await api.command(job.id, 'keepalive');
    } catch { /* the next renewal tries again; the flight lands if they all fail */ }
  }, Math.max(100, lease * 1000 / 3)) : null;

  return {
    onRun(r) {
      run = r;
      if (TERMINAL.has(r.status)) showEnded(r);
    },
    destroy() {
      clearInterval(keepalive);
      document.removeEventListener('keydown', onKey);
      sub.close();
      panel.destroy();
      stop.remove();
    },
  };
}
