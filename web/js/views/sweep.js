// #/sweeps/ID?x=&y=&metric=&row= : one sweep: its head (status with its runs by status, a link
// comparing all its runs, cancel while it runs), every run's live progress (sweep_runs.js), the
// aggregate table over seeds (sweep_table.js) and a heat map over two grid axes chosen by the
// reader (sweep_heatmap.js), whose choice is kept in the address. The sweep is read again every
// 2 s while it runs and after every job event (live_refresh.js).
import { h, toast } from '../dom.js';
import { api } from '../api.js';
import { when } from '../format.js';
import { replaceQuery } from '../router.js';
import { liveRefresh } from '../live_refresh.js';
import { sweepStatus, valueText, compareHref, COMPARE_MAX } from '../sweep_format.js';
import { sweepRunsTable } from './sweep_runs.js';
import { aggregateTable } from './sweep_table.js';
import { heatmapCard } from '../sweep_heatmap.js';

function gridText(grid) {
  return Object.entries(grid || {}).map(([k, vs]) => `${k} ∈ {${vs.map(valueText).join(', ')}}`).join(' × ');
}

function cancelButton(id) {
  const btn = h('button', { type: 'button', 'data-testid': 'sweep-cancel' }, 'Cancel sweep');
  btn.addEventListener('click', async () => {
    btn.disabled = true;
    try {
      const res = await api.cancelSweep(id);
      toast(`Cancelling ${res.cancelled_jobs} job${res.cancelled_jobs === 1 ? '' : 's'}`);
    } catch (err) {
      toast(err.message, { error: true });
      btn.disabled = false;
    }
  });
  return btn;
}

function head(sweep) {
  const ids = sweep.points.map((p) => p.run_id).filter((id) => id);
  return [
    h('div', { class: 'run-head' },
      h('div', {}, h('h1', {}, sweep.name || `Sweep ${sweep.id}`),
        h('div', { class: 'row' }, h('span', { class: 'kind' }, `${sweep.kind} sweep`), sweepStatus(sweep),
          h('span', { class: 'small muted' }, `${sweep.executor} · created ${when(sweep.created_at)}`))),
      h('div', { class: 'actions' },
        ids.length ? h('a', { class: 'button', href: compareHref(ids), 'data-testid': 'sweep-compare',
          title: ids.length > COMPARE_MAX ? `the first ${COMPARE_MAX} of its ${ids.length} runs` : null }, 'Compare its runs') : null,
        sweep.status === 'running' ? cancelButton(sweep.id) : null,
        h('a', { class: 'button', href: `/api/v1/sweeps/${sweep.id}`, target: '_blank', rel: 'noopener' }, 'Sweep JSON'))),
    h('p', { class: 'small muted sweep-grid' }, `Grid: ${gridText(sweep.grid)}`),
  ];
}

export async function mountSweep(container, { id, query }) {
  const path = `/sweeps/${id}`;
  const headEl = h('div');
  const runs = sweepRunsTable();
  const table = aggregateTable();
  const heat = heatmapCard({ x: query.get('x'), y: query.get('y'), metric: query.get('metric'), row: query.get('row') }, (c) => {
    const params = new URLSearchParams();
    for (const k of ['x', 'y', 'metric', 'row']) if (c[k] !== undefined && c[k] !== null) params.set(k, c[k]);
    replaceQuery(path, params);
  });
  const page = h('div', { 'data-testid': 'sweep-page' }, headEl, table.el, heat.el, runs.el);
  container.append(page);
  let sweep = null;
  let shown = '';
  const live = liveRefresh(async () => {
    const next = await api.sweep(id);
    const text = JSON.stringify(next);
    if (text === shown) return;  // nothing new: keep the page (and any open select) as it is
    shown = text;
    sweep = next;
    page.dataset.status = sweep.status;
    headEl.replaceChildren(...head(sweep));
    runs.update(sweep);
    table.update(sweep);
    heat.update(sweep);
  }, { isLive: () => Boolean(sweep) && sweep.status === 'running' });
  await live.refresh();  // a failure shows as a toast
  if (!sweep) {
    live.close();
    container.replaceChildren(h('p', {}, `Cannot show sweep ${id}. `), h('a', { href: '#/sweeps' }, 'All sweeps'));
  }
  return () => live.close();
}
