// #/sweeps : every sweep, newest first, with its kind, executor, status and runs by status, kept
// live while any runs (live_refresh.js). A sweep is launched through the API or `artiqn sweep`;
// its page (#/sweeps/ID) has the runs, the aggregate table and the heat map.
import { h } from '../dom.js';
import { api } from '../api.js';
import { when } from '../format.js';
import { sweepStatus } from '../sweep_format.js';
import { liveRefresh } from '../live_refresh.js';

function sweepRow(s) {
  return h('tr', { 'data-sweep': s.id, 'data-status': s.status },
    h('td', { class: 'num' }, h('a', { href: `#/sweeps/${s.id}` }, String(s.id))),
    h('td', {}, h('a', { href: `#/sweeps/${s.id}`, 'data-testid': `sweep-link-${s.id}` }, s.name || `sweep ${s.id}`)),
    h('td', {}, h('span', { class: 'kind' }, s.kind)),
    h('td', {}, s.executor),
    h('td', { class: 'num' }, String(s.points_total)),
    h('td', {}, sweepStatus(s)),
    h('td', { class: 'small muted' }, when(s.created_at)));
}

export async function mountSweeps(container) {
  const tbody = h('tbody');
  const empty = h('p', { class: 'muted', hidden: true },
    'No sweeps yet. Launch one with POST /api/v1/sweeps or ', h('code', {}, 'artiqn sweep --file sweep.json'), '.');
  container.append(
    h('div', { class: 'run-head' }, h('h1', {}, 'Sweeps')),
    h('div', { class: 'table-wrap' }, h('table', { class: 'grid', 'data-testid': 'sweeps-table' },
      h('thead', {}, h('tr', {},
        h('th', { class: 'num' }, 'id'), h('th', {}, 'name'), h('th', {}, 'kind'), h('th', {}, 'executor'),
        h('th', { class: 'num' }, 'points'), h('th', {}, 'status'), h('th', {}, 'created'))),
      tbody)),
    empty);
  let sweeps = [];
  const live = liveRefresh(async () => {
    const res = await api.sweeps();
    sweeps = res.sweeps;
    tbody.replaceChildren(...sweeps.map(sweepRow));
    empty.hidden = sweeps.length > 0;
  }, { isLive: () => sweeps.some((s) => s.status === 'running') });
  await live.refresh();
  return () => live.close();
}
