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

// The page's own parts: the STOP / LAND button, the state and link figures, the controls.
function flightControls(container, run, ended) {
  const ui = {
    statePill: h('span', { class: 'state-pill', 'data-testid': 'flight-state' }, run.outcome || (ended ? run.status : 'connecting')),
    reason: h('span', { class: 'small muted' }),
    frameCount: h('span', { class: 'value', 'data-testid': 'frame-count' }, '0'),
    lagged: h('span', { class: 'value' }, '0'),
    alphaIn: h('input', { type: 'text', value: '0.5', 'aria-label': 'alpha value', 'data-testid': 'alpha-input' }),
    etaIn: h('input', { type: 'text', value: '0.5', 'aria-label': 'eta value', 'data-testid': 'eta-input' }),
    setAlpha: h('button', { type: 'button', 'data-testid': 'set-alpha' }, 'Set alpha'),
    setEta: h('button', { type: 'button', 'data-testid': 'set-eta' }, 'Set eta'),
    resumeArt: h('button', { type: 'button', 'data-testid': 'resume-art' }, 'Resume ART'),
    estop: h('button', { type: 'button', class: 'estop-button', 'data-testid': 'estop', title: 'Motors off at once: the drone drops' }, 'Emergency stop (motors off)'),
    stop: h('button', { type: 'button', class: 'stop-button', 'data-testid': 'stop-land' }, 'STOP / LAND', h('small', {}, 'Esc')),
  };
  ui.controls = [ui.setAlpha, ui.setEta, ui.resumeArt, ui.estop, ui.stop];
  container.classList.add('has-stop-button');
  // STOP / LAND comes first in the page's tab order (it is fixed on screen, so where it sits in
  // the document does not move it), and it takes the focus at take-off: Enter lands at once.
  container.append(
    ui.stop,
    h('div', { class: 'panel', style: { marginTop: '.8rem' } },
      h('div', { class: 'row' },
        h('div', { class: 'figures' },
          figure('flight state', h('span', { class: 'value' }, ui.statePill, ' ', ui.reason)),
          figure('frames', ui.frameCount), figure('frames dropped (slow link)', ui.lagged)),
        h('span', { class: 'grow' }),
        h('div', { class: 'flight-controls' },
          h('label', {}, 'α ', ui.alphaIn), ui.setAlpha, h('label', {}, 'η ', ui.etaIn), ui.setEta, ui.resumeArt, ui.estop))));
  return ui;
}

function drawFlight(flight) {
  const { series: { t, rtv, alpha, trail }, panel, ui } = flight;
  if (t.length > MAX_PLOT_POINTS) {
    const cut = t.length - MAX_PLOT_POINTS;
    t.splice(0, cut); rtv.splice(0, cut); alpha.splice(0, cut);
  }
  panel.setSeries(t, rtv, alpha, trail);
  panel.showFrame(flight.lastFrame);
  ui.frameCount.textContent = String(flight.frames);
  ui.lagged.textContent = String(flight.dropped);
}

function setFlightState(flight, state, why) {
  const { ui } = flight;
  if (state === 'flying' && !flight.focused && !ui.stop.disabled) {
    flight.focused = true;
    // Unless the user is typing into a control of the page.
    const typing = document.activeElement && ['INPUT', 'TEXTAREA', 'SELECT'].includes(document.activeElement.tagName);
    if (!typing) ui.stop.focus();
  }
  ui.statePill.textContent = state;
  ui.statePill.className = `state-pill ${state}`;
  ui.reason.textContent = why ? `(${why})` : '';
}

function addFrame(flight, f) {
  if (!Number.isFinite(f.x) || !Number.isFinite(f.y)) return;
  const { series } = flight;
  flight.frames++;
  series.t.push(f.t);
  series.rtv.push(Number.isFinite(f.rtv) ? f.rtv : null);
  series.alpha.push(Number.isFinite(f.alpha) ? f.alpha : null);
  series.trail.push({ x: f.x, y: f.y, rtv: f.rtv, alpha: f.alpha });
  flight.lastFrame = f;
  // The step budget is the flight's progress (the server's own rule), live between status reads.
  const { run, header } = flight;
  const budget = (run.config && Number.isInteger(run.config.max_steps)) ? run.config.max_steps : 600;
  if (!flight.ended && header && Number.isFinite(f.step)) header.setProgress(Math.min(1, f.step / budget));
  flight.draw();
}

function handleFlightEvent(flight, m) {
  if (m.type === 'world') flight.panel.setWorld(m.data);
  else if (m.type === 'frame') addFrame(flight, m.data);
  else if (m.type === 'flight_state') setFlightState(flight, m.data.state, m.data.reason);
  // The end names the outcome: a stored flight replayed from seq 0 ends on it, not on the last
  // state the session passed through (a collision stops the drone, but it is a collision).
  else if (m.type === 'done' && m.data && m.data.outcome) setFlightState(flight, m.data.outcome, m.data.reason || '');
  else if (m.type === 'lagged') { flight.dropped += (m.data && m.data.dropped) || 0; flight.draw(); }
}

// A finished flight whose frames are not in its event history: its stored trajectory.
function loadStoredFrames(flight) {
  setTimeout(async () => {
    if (flight.frames > 0) return;
    try {
      const traj = await api.trajectory(flight.id, 1);
      if (traj.world) flight.panel.setWorld(traj.world);
      for (const s of traj.steps || []) addFrame(flight, s);
    } catch { /* nothing stored */ }
  }, 800);
}

async function sendCommand(flight, op, value, button) {
  if (button) button.disabled = true;
  try {
    if (!flight.job) flight.job = await jobOfRun(flight.id);
    if (!flight.job) throw new Error('this run has no job to command');
    await api.command(flight.job.id, op, value);
    toast(`${op}${value !== undefined ? ' ' + value : ''}: accepted`);
  } catch (err) {
    toast(`${op}: ${err.message}`, { error: true });
  } finally {
    if (button && !flight.ended) button.disabled = false;
  }
}

// The buttons and Esc; returns the key listener, for the teardown.
function wireCommands(flight) {
  const { ui } = flight;
  const land = () => sendCommand(flight, 'land', undefined, null);
  ui.stop.addEventListener('click', land);
  ui.estop.addEventListener('click', () => sendCommand(flight, 'estop', undefined, ui.estop));
  ui.resumeArt.addEventListener('click', () => sendCommand(flight, 'resume_art', undefined, ui.resumeArt));
  ui.setAlpha.addEventListener('click', () => {
    const v = parseNumber(ui.alphaIn.value);
    const r = limits().alpha;
    if (!(v >= r.min && v <= r.max)) return toast(`alpha must be a number in [${r.min}, ${r.max}]`, { error: true });
    sendCommand(flight, 'set_alpha', v, ui.setAlpha);
  });
  ui.setEta.addEventListener('click', () => {
    const v = parseNumber(ui.etaIn.value);
    const r = limits().flightEta;
    if (!(v > r.min && v <= r.max)) return toast(`eta must be a number in (${r.min}, ${r.max}]`, { error: true });
    sendCommand(flight, 'set_eta', v, ui.setEta);
  });
  const onKey = (ev) => {
    if (ev.key === 'Escape' && !flight.ended) {
      ev.preventDefault();
      land();
    }
  };
  document.addEventListener('keydown', onKey);
  return onKey;
}

function showEnded(flight, r) {
  const { ui } = flight;
  flight.ended = true;
  for (const c of ui.controls) c.disabled = true;
  ui.stop.firstChild.textContent = `Session ended: ${r.outcome || r.status}`;
  ui.stop.querySelector('small').textContent = '';
  if (r.outcome) setFlightState(flight, r.outcome, r.error || '');
}

// A flight launched with a lease lands when its controlling client goes quiet: this page
// renews it while it is open (closing the tab is then as safe as pressing LAND, after lease_s).
function startKeepalive(flight) {
  const lease = Number(flight.run.config && flight.run.config.lease_s) || 0;
  if (!(lease > 0)) return null;
  return setInterval(async () => {
    if (flight.ended) return;
    try {
      if (!flight.job) flight.job = await jobOfRun(flight.id);
      if (flight.job) await api.command(flight.job.id, 'keepalive');
    } catch { /* the next renewal tries again; the flight lands if they all fail */ }
  }, Math.max(100, lease * 1000 / 3));
}

export async function mountFlightRun(container, run, header) {
  const id = run.id;
  const ended = TERMINAL.has(run.status);
  const ui = flightControls(container, run, ended);
  const flight = {
    id, run, header, ended, ui, job: null, focused: false,
    panel: createRiskPanel(container, { syncKey: `flight-${id}`, title: `${run.name} flight` }),
    series: { t: [], rtv: [], alpha: [], trail: [] },
    lastFrame: null, frames: 0, dropped: 0,
  };
  flight.draw = rafThrottle(() => drawFlight(flight));

  const sub = subscribe(`run:${id}`, { since: 0, onMessage: (m) => handleFlightEvent(flight, m) });
  await openedOrTimeout(sub);
  if (flight.ended) loadStoredFrames(flight);
  const onKey = wireCommands(flight);
  if (flight.ended) showEnded(flight, run);
  jobOfRun(id).then((j) => { flight.job = j; }).catch(() => {});
  const keepalive = startKeepalive(flight);

  return {
    onRun(r) {
      flight.run = r;
      if (TERMINAL.has(r.status)) showEnded(flight, r);
    },
    destroy() {
      clearInterval(keepalive);
      document.removeEventListener('keydown', onKey);
      sub.close();
      flight.panel.destroy();
      ui.stop.remove();
    },
  };
}
