// The aggregate table of a sweep page: one row per cell (the grid's values but the seed), or
// per (cell, agent, n_obs) for an evaluation sweep; for each metric its mean over the cell's
// succeeded seeds and its Student-t 95% interval [lo, hi], as GET /sweeps/{id} computes them;
// how many runs count and how many have not (yet) succeeded; links to the runs and to their
// comparison.
import { h } from '../dom.js';
import { valueText, statText, compareHref, COMPARE_MAX } from '../sweep_format.js';

function runLinks(cell) {
  const ok = new Set(cell.succeeded_run_ids);
  return h('span', { class: 'run-links' }, cell.run_ids.map((id) =>
    h('a', { href: `#/runs/${id}`, class: ok.has(id) ? null : 'muted', 'data-testid': `cell-run-${id}` }, String(id))));
}

function compareLink(cell, i) {
  if (cell.run_ids.length < 1) return '–';
  return h('a', { href: compareHref(cell.run_ids), 'data-testid': `cell-compare-${i}`,
    title: cell.run_ids.length > COMPARE_MAX ? `the first ${COMPARE_MAX} runs` : null }, 'compare');
}

function countCell(cell) {
  return h('td', { class: 'num', 'data-col': 'n' }, String(cell.n),
    cell.not_succeeded ? h('span', { class: 'small muted', 'data-col': 'not-succeeded' }, ` +${cell.not_succeeded} not succeeded`) : null);
}

function metricCells(metrics, stats, i, row) {
  return metrics.map((m) => h('td', { class: 'num', 'data-cell': i, 'data-row': row, 'data-metric': m,
    title: stats && stats[m] ? `n=${stats[m].n}` : null }, statText(stats ? stats[m] : null)));
}

function rowsOf(agg, eval_) {
  const rows = [];
  agg.cells.forEach((cell, i) => {
    const axes = agg.axes.map((a) => h('td', { 'data-axis': a }, valueText(cell.values[a])));
    const links = [h('td', {}, runLinks(cell)), h('td', {}, compareLink(cell, i))];
    if (!eval_) {
      rows.push(h('tr', { 'data-cell': i }, axes, countCell(cell), metricCells(agg.metrics, cell.metrics, i, null), links));
      return;
    }
    const sub = cell.rows.length ? cell.rows : [null];
    sub.forEach((r, k) => {
      // The cell's own columns once, spanning its agents' rows.
      const span = (td) => { td.rowSpan = sub.length; return td; };
      rows.push(h('tr', { 'data-cell': i, 'data-agent': r ? r.agent : null, 'data-nobs': r ? r.n_obs : null },
        k === 0 ? [...axes.map(span), span(countCell(cell))] : null,
        h('td', {}, r ? r.agent : '–'), h('td', { class: 'num' }, r ? String(r.n_obs) : '–'),
        metricCells(agg.metrics, r ? r.metrics : null, i, k),
        k === 0 ? links.map(span) : null));
    });
  });
  return rows;
}

// -> {el, update(sweep)}
export function aggregateTable() {
  const wrap = h('div', { class: 'table-wrap' });
  const note = h('p', { class: 'small muted' });
  const el = h('section', { 'data-testid': 'aggregate' }, h('h2', {}, 'Aggregate over seeds'), note, wrap);
  return {
    el,
    update(sweep) {
      const agg = sweep.aggregate;
      const eval_ = sweep.kind === 'eval';
      note.textContent = (agg.seed_axis
        ? `Cells pool the runs that differ only by ${agg.seed_axis}; `
        : 'The grid has no seed axis: every run is a cell of its own; ') +
        'each metric is the mean over the cell\'s succeeded runs with its Student-t 95% interval [lo, hi] (none for a single run).';
      const head = h('tr', {}, agg.axes.map((a) => h('th', {}, a)), h('th', { class: 'num' }, 'n'),
        eval_ ? [h('th', {}, 'agent'), h('th', { class: 'num' }, 'n_obs')] : null,
        agg.metrics.map((m) => h('th', { class: 'num', 'data-metric': m }, m)), h('th', {}, 'runs'), h('th', {}, ''));
      wrap.replaceChildren(h('table', { class: 'grid aggregate-table', 'data-testid': 'aggregate-table' },
        h('thead', {}, head), h('tbody', {}, rowsOf(agg, eval_))));
    },
  };
}
