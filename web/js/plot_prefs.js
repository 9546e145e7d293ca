// The reader's plot settings, shared by every view and kept across visits (localStorage):
// smoothing as TensorBoard's slider (an exponential moving average, 0 = raw), the x axis of
// training curves (episode, frames or wall time) and a log scale for positive series (the loss).
// prefsToolbar() renders the controls; a change is announced to every listener.
import { h } from './dom.js';

const KEY = 'artiqn.plots';
const X_AXES = ['episode', 'frames', 'wall'];
const DEFAULTS = { smoothing: 0.9, xAxis: 'episode', logY: false };

export const X_LABELS = { episode: 'episode', frames: 'frames', wall: 'wall time (min)' };

function load() {
  try {
    const v = JSON.parse(localStorage.getItem(KEY) || '{}');
    return {
      smoothing: Number.isFinite(v.smoothing) && v.smoothing >= 0 && v.smoothing <= 0.99 ? v.smoothing : DEFAULTS.smoothing,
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

export function setPlotPrefs(change) {
  current = { ...current, ...change };
  try { localStorage.setItem(KEY, JSON.stringify(current)); } catch { /* private mode: not kept */ }
  for (const f of [...listeners]) f(plotPrefs(), change);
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
