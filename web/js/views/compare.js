// #/compare?runs=1,2 : several runs side by side from GET /api/v1/compare: every run's config with
// the differing keys highlighted; training runs get their return curves overlaid; evaluation runs
// get one Table II with every agent of every run (separated bests marked), the runs of the same
// models on different seeds grouped with t intervals, success against n_obs, and a CSV download.
import { h } from '../dom.js';
import { api } from '../api.js';
import { uPlot, makePlot } from '../plots.js';
import { plotPrefsFrom, onPlotPrefs, prefsToolbar, prefsParams, emaSmooth } from '../plot_prefs.js';
import { linkedView } from '../view_state.js';
import { statusBadge, color, when } from '../format.js';
import { renderTable2, table2Csv, downloadText, successCurves } from '../table2.js';
import { renderConfigTable, seedGroups, renderSeedGroup } from '../run_config.js';

function parseIds(text) {
  const ids = String(text || '').split(',').map((s) => s.trim()).filter((s) => /^[1-9]\d{0,17}$/.test(s)).map(Number);
  return [...new Set(ids)].slice(0, 16);
}

async function picker(container, selected) {
  const chosen = new Set(selected);
  const kind = h('select', { 'aria-label': 'kind' }, ['', 'train', 'eval', 'flight'].map((k) => h('option', { value: k }, k || 'all kinds')));
  const list = h('div', { class: 'row', style: { maxHeight: '9.5rem', overflowY: 'auto', alignItems: 'flex-start' } });
  const go = h('button', { type: 'button', class: 'primary', 'data-testid': 'compare-go' }, 'Compare');
  go.addEventListener('click', () => { location.hash = `#/compare?runs=${[...chosen].sort((a, b) => a - b).join(',')}`; });
  async function load() {
    const { runs } = await api.runs({ kind: kind.value, limit: 100 });
    list.replaceChildren(...runs.map((r) => {
      const box = h('input', { type: 'checkbox', checked: chosen.has(r.id), 'data-testid': `pick-${r.id}` });
      box.addEventListener('change', () => { if (box.checked) chosen.add(r.id); else chosen.delete(r.id); });
      return h('label', { class: 'inline-check small', style: { minWidth: '15rem' } }, box, `${r.id} · ${r.kind} · ${r.name}`);
    }));
  }
  kind.addEventListener('change', load);
  container.appendChild(h('details', { class: 'panel', open: selected.length === 0 },
    h('summary', {}, 'Choose runs'), h('div', { class: 'toolbar' }, kind, go), list));
  await load().catch(() => {});
}

function runsOverview(container, runs) {
  container.appendChild(h('div', { class: 'table-wrap', style: { marginTop: '.8rem' } }, h('table', { class: 'grid' },
    h('thead', {}, h('tr', {}, ['id', 'kind', 'name', 'status', 'created'].map((t) => h('th', {}, t)))),
    h('tbody', {}, runs.map((r) => h('tr', {},
      h('td', {}, h('a', { href: `#/runs/${r.id}` }, String(r.id))), h('td', {}, h('span', { class: 'kind' }, r.kind)),
      h('td', {}, r.name), h('td', {}, statusBadge(r.status)), h('td', { class: 'small muted' }, when(r.created_at))))))));
  container.append(h('h2', {}, 'Configs'), h('p', { class: 'muted small' }, 'What each run was made of; the keys whose values differ between the runs are highlighted.'),
    renderConfigTable(runs));
}

// Curves are decimated by the server (at most 500 points each); the smoothing is the same
// control as on a training's page, the raw lines can be switched on in the legend.
function returnColumns(trained, weight) {
  const tables = trained.map((r) => [r.return_curve.map((p) => p[0]), emaSmooth(r.return_curve.map((p) => p[1]), weight)]);
  trained.forEach((r) => tables.push([r.return_curve.map((p) => p[0]), r.return_curve.map((p) => p[1])]));
  return uPlot.join(tables).map((c) => Array.from(c));
}

// The training runs' return curves overlaid; returns the cleanup.
function trainingReturn(container, trained, query) {
  // The smoothing, the x zoom and the raw lines switched on go into the address.
  let prefs = plotPrefsFrom(query);
  const link = linkedView(query);
  link.provide(() => prefsParams(prefs, { axes: false, log: false }));
  container.append(h('h2', {}, 'Training return'), h('div', { class: 'toolbar' }, prefsToolbar({ axes: false, log: false })));
  const grid = h('div', { class: 'plots', style: { gridTemplateColumns: 'minmax(0, 1fr)' } });
  container.appendChild(grid);
  const series = [];
  trained.forEach((r, i) => series.push({ label: `${r.id} ${r.name}`, stroke: color(i), width: 2.2 }));
  trained.forEach((r, i) => series.push({ label: `${r.id} raw`, stroke: color(i), width: 1, alpha: 0.35, show: false }));
  const plot = makePlot(grid, { title: 'Return per episode (smoothed)', testId: 'compare-return', height: 280, xLabel: 'episode', xInteger: true, series, data: returnColumns(trained, prefs.smoothing), link });
  const stop = onPlotPrefs((p) => {
    prefs = p;
    plot.setData(returnColumns(trained, p.smoothing), false);
    link.changed();
  });
  return () => { stop(); link.destroy(); plot.destroy(); };
}

// One Table II over every evaluation's agents with a CSV, the seed groups, success vs n_obs;
// returns the cleanup.
function evaluationTables(container, evals, ids) {
  const entries = evals.map((r) => ({ run: r, rows: r.eval }));
  const csv = h('button', { type: 'button', 'data-testid': 'csv' }, 'Download CSV');
  csv.addEventListener('click', () => downloadText(`compare-${ids.join('-')}-table2.csv`, table2Csv(entries), 'text/csv'));
  container.append(h('h2', {}, 'Table II'),
    h('div', { class: 'toolbar' }, csv, h('span', { class: 'muted small' },
      'Mean over episodes; 95% Wilson intervals for the rates, mean ± 1.96 SE for the return. ★ best in its column: its interval clear of every other cell’s (overlapping cells are not told apart).')),
    renderTable2(entries));
  for (const group of seedGroups(evals)) {
    container.append(h('h2', {}, `Across seeds: runs ${group.map((r) => r.id).join(', ')}`),
      h('p', { class: 'muted small' }, 'The same models and settings evaluated on different suite seeds: each figure is the mean over the seeds with a Student-t 95% interval.'),
      renderSeedGroup(group));
  }
  const grid = h('div', { class: 'plots' });
  container.appendChild(grid);
  const curves = successCurves(grid, entries);
  return () => curves.destroy();
}

export async function mountCompare(container, { query }) {
  const ids = parseIds(query.get('runs'));
  container.appendChild(h('h1', {}, 'Compare runs'));
  await picker(container, ids);
  if (!ids.length) {
    container.appendChild(h('p', { class: 'muted' }, 'Pick runs above, or tick them in the runs list.'));
    return null;
  }
  let res;
  try {
    res = await api.compare(ids);
  } catch (err) {
    container.appendChild(h('p', { class: 'form-error' }, err.message));
    return null;
  }
  const runs = res.runs;
  const cleanups = [];
  runsOverview(container, runs);
  const trained = runs.filter((r) => r.return_curve && r.return_curve.length);
  if (trained.length) cleanups.push(trainingReturn(container, trained, query));
  const evals = runs.filter((r) => r.eval && r.eval.length);
  if (evals.length) cleanups.push(evaluationTables(container, evals, ids));
  if (!trained.length && !evals.length) {
    container.appendChild(h('p', { class: 'muted' }, 'These runs have no training curves or evaluation tables yet.'));
  }
  return () => cleanups.forEach((f) => f());
}
