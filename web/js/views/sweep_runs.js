// The runs of a sweep page: one row per grid point with its settings, its run (a link), status
// and progress, and the latest figures of its summary; redrawn at every refresh of the page.
import { h } from '../dom.js';
import { statusBadge, progressBar, pct, num, int } from '../format.js';
import { valuesText } from '../sweep_format.js';

function figures(kind, s) {
  if (!s || s.type === undefined) return '–';
  if (kind === 'train' && s.episode !== undefined) {
    return `ep ${int(s.episode)} · return ${num(s.return, 2)} · success ${pct(s.success_rate)} · ${num(s.frames_per_s, 0)} frames/s`;
  }
  if (s.agent) return `last: ${s.agent}, n_obs ${s.n_obs}, ${s.outcome}`;
  return '–';
}

function pointRow(sweep, p) {
  const run = p.run_id
    ? h('a', { href: `#/runs/${p.run_id}`, 'data-testid': `point-run-${p.run_id}` }, `${p.run_id}`, p.name ? h('span', { class: 'small muted' }, ` ${p.name}`) : null)
    : h('span', { class: 'muted' }, 'deleted');
  return h('tr', { 'data-point': p.idx, 'data-run': p.run_id, 'data-status': p.status },
    h('td', { class: 'num' }, String(p.idx)),
    h('td', {}, valuesText(p.values)),
    h('td', {}, run),
    h('td', { 'data-col': 'status' }, statusBadge(p.status)),
    h('td', {}, progressBar(p.progress, p.status === 'succeeded'), ' ', h('span', { class: 'small muted' }, pct(p.progress))),
    h('td', { class: 'small' }, figures(sweep.kind, p.summary)));
}

// -> {el, update(sweep)}
export function sweepRunsTable() {
  const tbody = h('tbody');
  const title = h('h2', {}, 'Runs');
  const el = h('section', {}, title, h('div', { class: 'table-wrap' }, h('table', { class: 'grid', 'data-testid': 'sweep-runs' },
    h('thead', {}, h('tr', {}, h('th', { class: 'num' }, '#'), h('th', {}, 'settings'), h('th', {}, 'run'),
      h('th', {}, 'status'), h('th', {}, 'progress'), h('th', {}, 'latest figures'))),
    tbody)));
  return {
    el,
    update(sweep) {
      const done = (sweep.status_counts || {}).succeeded || 0;
      title.textContent = `Runs (${done} of ${sweep.points.length} succeeded)`;
      tbody.replaceChildren(...sweep.points.map((p) => pointRow(sweep, p)));
    },
  };
}
