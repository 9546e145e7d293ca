// How the sweep pages write a sweep's parts: grid values, a point's settings, a metric's mean
// with its 95% interval, the status counts, and links to the runs (one run, or several compared).
import { h } from './dom.js';
import { sig, statusBadge } from './format.js';

// A grid value as the grid holds it: true, 0.3, "paper".
export function valueText(v) {
  return typeof v === 'string' ? v : JSON.stringify(v);
}

// {"far_start": true, "seed": 2} -> "far_start=true seed=2" (keys in the order given).
export function valuesText(values, keys = Object.keys(values || {})) {
  return keys.map((k) => `${k}=${valueText(values[k])}`).join(' ');
}

// Four significant digits: enough to tell seeds apart, short enough for a table cell.
export const statNumber = (v) => sig(v, 4);

// A metric of a cell: "0.5 [-0.3957, 1.396]", its mean alone for a single run, "–" for none.
export function statText(stat) {
  if (!stat || stat.mean === null || stat.mean === undefined) return '–';
  if (stat.lo === null || stat.lo === undefined) return statNumber(stat.mean);
  return `${statNumber(stat.mean)} [${statNumber(stat.lo)}, ${statNumber(stat.hi)}]`;
}

// A sweep's status with its runs by status: "running · 2 succeeded, 1 running, 1 queued".
export function sweepStatus(sweep) {
  const counts = Object.entries(sweep.status_counts || {}).sort((a, b) => b[1] - a[1]);
  return h('span', { class: 'sweep-status', 'data-testid': `sweep-status-${sweep.id}`, 'data-status': sweep.status },
    statusBadge(sweep.status), ' ',
    h('span', { class: 'small muted' }, counts.map(([status, n]) => `${n} ${status}`).join(', ')));
}

// #/compare takes at most 16 runs.
export const COMPARE_MAX = 16;
export function compareHref(runIds) {
  return `#/compare?runs=${[...runIds].slice(0, COMPARE_MAX).join(',')}`;
}
