// The reader's plot settings, shared by every view and kept across visits (localStorage):
// smoothing as TensorBoard's slider (an exponential moving average, 0 = raw), the x axis of
// training curves (episode, frames or wall time) and a log scale for positive series (the loss).
// prefsToolbar() renders the controls; a change is announced to every listener. A shared link
// carries them too (smooth=, xaxis=, logy= in the address): they win on the page it opens.
import { h } from './dom.js';

const KEY = 'artiqn.plots';
const X_AXES = ['episode', 'frames', 'wall'];
const DEFAULTS = { smoothing: 0.9, xAxis: 'episode', logY: false };

export const X_LABELS = { episode: 'episode', frames: 'frames', wall: 'wall time (min)' };

const validSmoothing = (v) => Number.isFinite(v) && v >= 0 && v <= 0.99;

function load() {
  try {
    const v = JSON.parse(localStorage.getItem(KEY) || '{}');
    return {
      smoothing: validSmoothing(v.smoothing) ? v.smoothing : DEFAULTS.smoothing,
      xAxis: X_AXES.includes(v.xAxis) ? v.xAxis : DEFAULTS.xAxis,
      logY: v.logY === true,
    };
  } catch {
    return { ...DEFAULTS };
  }
}

const listeners = new Set();
let current = load();

export function plotPrefs() { return { ...current }; }

// Only the change is stored: the settings a link brought stay the link's, not the reader's.
export function setPlotPrefs(change) {
  current = { ...current, ...change };
  try { localStorage.setItem(KEY, JSON.stringify({ ...load(), ...change })); } catch { /* private mode: not kept */ }
  for (const f of [...listeners]) f(plotPrefs(), change);
}

// The settings for a view mounting at an address: the stored ones, with the address' own
// (smooth=0.6, xaxis=frames, logy=1) over them. Call before making the view's plots.
export function plotPrefsFrom(query) {
  const mine = load();
  const smooth = query && query.has('smooth') ? Number(query.get('smooth')) : NaN;
  const xAxis = query && query.get('xaxis');
  const logY = query && query.get('logy');
  current = {
    smoothing: validSmoothing(smooth) ? smooth : mine.smoothing,
    xAxis: X_AXES.includes(xAxis) ? xAxis : mine.xAxis,
    logY: logY === '1' ? true : logY === '0' ? false : mine.logY,
  };
  return plotPrefs();
}

// The settings as address parameters (only the ones the view shows controls for).
export function prefsParams(p, { axes = true, log = true } = {}) {
  return { smooth: p.smoothing.toFixed(2), ...(axes ? { xaxis: p.xAxis } : {}), ...(log ? { logy: p.logY ? '1' : '0' } : {}) };
}

// Returns the function that stops listening.
export function onPlotPrefs(f) {
  listeners.add(f);
  return () => listeners.delete(f);
}

// TensorBoard's smoothing: last = w last + (1 - w) v, divided by 1 - w^n so the first points are
// not pulled towards 0. Nulls and non-finite values are skipped (their slot stays null).
export function emaSmooth(values, weight) {
  const out = new Array(values.length).fill(null);
  let last = 0;
  let n = 0;
  for (let i = 0; i < values.length; i++) {
    const v = values[i];
    if (v === null || !Number.isFinite(v)) continue;
    last = weight * last + (1 - weight) * v;
    n++;
    out[i] = weight > 0 ? last / (1 - weight ** n) : v;
  }
  return out;
}

// The controls. `axes` false leaves out the x-axis choice (views whose curves have episodes only);
// `log` false leaves out the log scale.
export function prefsToolbar({ axes = true, log = true } = {}) {
  const p = plotPrefs();
  const slider = h('input', { type: 'range', min: '0', max: '0.99', step: '0.01', value: String(p.smoothing), 'data-testid': 'smoothing', 'aria-label': 'smoothing' });
  const shown = h('span', { class: 'small', 'data-testid': 'smoothing-value' }, p.smoothing.toFixed(2));
  slider.addEventListener('input', () => {
    const w = Math.min(0.99, Math.max(0, Number(slider.value)));
    shown.textContent = w.toFixed(2);
    setPlotPrefs({ smoothing: w });
  });
  const parts = [h('label', { class: 'small' }, 'smoothing ', slider, ' ', shown)];
  if (axes) {
    const select = h('select', { 'data-testid': 'x-axis', 'aria-label': 'x axis' },
      X_AXES.map((a) => h('option', { value: a, selected: a === p.xAxis }, `x: ${X_LABELS[a]}`)));
    select.addEventListener('change', () => setPlotPrefs({ xAxis: select.value }));
    parts.push(select);
  }
  if (log) {
    const box = h('input', { type: 'checkbox', checked: p.logY, 'data-testid': 'log-y' });
    box.addEventListener('change', () => setPlotPrefs({ logY: box.checked }));
    parts.push(h('label', { class: 'small' }, box, ' log scale (loss)'));
  }
  return h('span', { class: 'row', style: { gap: '.8rem', alignItems: 'center' } }, ...parts);
}
