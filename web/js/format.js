// Number, time and status formatting shared by the views.
import { isTerminalStatus } from './api_schema.js';
import { h } from './dom.js';

export function num(v, digits = 2) {
  if (v === null || v === undefined || !Number.isFinite(Number(v))) return '–';
  return Number(v).toFixed(digits);
}

// n significant digits, for values whose scale varies (RTV is often ~1e-3, sometimes ~1).
export function sig(v, n = 3) {
  if (v === null || v === undefined || !Number.isFinite(Number(v))) return '–';
  return Number(Number(v).toPrecision(n)).toString();
}

export function pct(v, digits = 0) {
  if (v === null || v === undefined || !Number.isFinite(Number(v))) return '–';
  return (100 * Number(v)).toFixed(digits) + '%';
}

export function int(v) {
  if (v === null || v === undefined || !Number.isFinite(Number(v))) return '–';
  return Math.round(Number(v)).toLocaleString('en-US');
}

export function duration(seconds) {
  if (seconds === null || seconds === undefined || !Number.isFinite(seconds) || seconds < 0) return '–';
  const s = Math.round(seconds);
  if (s < 60) return `${s} s`;
  const m = Math.floor(s / 60);
  if (m < 60) return `${m} min ${String(s % 60).padStart(2, '0')} s`;
  return `${Math.floor(m / 60)} h ${String(m % 60).padStart(2, '0')} min`;
}

// The server stores times as "YYYY-MM-DD HH:MM:SS" (UTC) or ISO text; show local time.
export function when(text) {
  if (!text) return '–';
  const d = new Date(/Z|[+-]\d\d:?\d\d$/.test(text) ? text : text.replace(' ', 'T') + 'Z');
  if (Number.isNaN(d.getTime())) return text;
  return d.toLocaleString('en-GB', { dateStyle: 'short', timeStyle: 'medium' });
}

// A run that will change no more: the API's own list (RunStatus x-terminal in openapi.json).
export const TERMINAL = { has: (status) => isTerminalStatus(status) };

export function statusBadge(status) {
  return h('span', { class: `badge ${status}`, 'data-status': status }, status);
}

export function progressBar(fraction, done = false) {
  const f = Math.max(0, Math.min(1, Number(fraction) || 0));
  return h('span', { class: `progress${done ? ' done' : ''}`, title: pct(f) },
    h('span', { style: { width: `${(100 * f).toFixed(1)}%` } }));
}

// The action table of the engine (engine/env/actions.h): index = direction * 3 + speed.
const DIRECTIONS = ['+x', '+y', '−x', '−y'];
const SPEEDS = [0.2302, 0.5516, 1.0];
export function actionLabel(a) {
  if (!Number.isInteger(a) || a < 0) return '–';
  return `${DIRECTIONS[Math.floor(a / 3) % 4]} ${SPEEDS[a % 3].toFixed(2)}`;
}

// Colour-blind-safe series colours (Okabe and Ito), darkened where needed for a white background.
export const COLORS = ['#0072B2', '#D55E00', '#009E73', '#CC79A7', '#E69F00', '#56B4E9', '#7a5195', '#444444'];
export function color(i) { return COLORS[i % COLORS.length]; }

// Risk colour map for trails: blue (low) -> teal -> orange -> red (high); all readable on white.
const RAMP = [[33, 102, 172], [27, 158, 119], [224, 130, 20], [178, 24, 43]];
export function rampColor(t) {
  if (!Number.isFinite(t)) return '#9aa5b1';
  const x = Math.max(0, Math.min(1, t)) * (RAMP.length - 1);
  const i = Math.min(RAMP.length - 2, Math.floor(x));
  const f = x - i;
  const c = RAMP[i].map((v, k) => Math.round(v + f * (RAMP[i + 1][k] - v)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}
export function rampCss() {
  return `linear-gradient(90deg, ${[0, 0.33, 0.66, 1].map(rampColor).join(', ')})`;
}
