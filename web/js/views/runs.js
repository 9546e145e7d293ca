// #/runs?kind=&status=&q=&tag=&model=&seed=&group= : every run with its status, progress, tags
// and key figures; filter by kind, status, tag, model and seed and search names (server-side),
// group by tag, kind, model or seed, select runs to compare, cancel or delete. Status changes arrive live on the `jobs`
// WebSocket topic; progress is re-read (a cached listing) while something runs.
// The filter bar is runs_filters.js, the table runs_table.js.
import { h, toast } from '../dom.js';
import { api } from '../api.js';
import { subscribe } from '../ws.js';
import { statusBadge, TERMINAL } from '../format.js';
import { filtersFromQuery, filterBar, wireFilterBar, chooseTag, loadFacets, loadTags } from './runs_filters.js';
import { runsTable, renderRows, loadEvalFigures } from './runs_table.js';

export { groupKeys } from './runs_table.js';

function runsPage(container, bar) {
  const ui = {
    bar,
    compareBtn: h('button', { type: 'button', disabled: true, 'data-testid': 'compare-selected' }, 'Compare selected'),
    totalEl: h('span', { class: 'muted small' }),
    empty: h('p', { class: 'muted', hidden: true }, 'No runs match. ', h('a', { href: '#/launch' }, 'Launch one.')),
    ...runsTable(),
  };
  container.append(
    h('div', { class: 'run-head' }, h('h1', {}, 'Runs'), h('a', { class: 'button primary', href: '#/launch' }, 'Launch a job')),
    h('div', { class: 'toolbar' }, bar.kind, bar.status, bar.tag, bar.model, bar.seed, bar.search, bar.group, ui.compareBtn, ui.totalEl),
    ui.table,
    ui.empty);
  return ui;
}

function render(view) {
  const { state, ui } = view;
  ui.totalEl.textContent = `${state.total} run${state.total === 1 ? '' : 's'}`;
  ui.empty.hidden = state.runs.length > 0;
  ui.compareBtn.disabled = state.selected.size < 1;
  ui.compareBtn.textContent = `Compare selected (${state.selected.size})`;
  renderRows(ui.tbody, state, view.rowActions);
}

// The listing for the current filters, and the newest job of each run while any is live.
async function readListing(view) {
  const { state } = view;
  const res = await api.runs({ kind: state.kind, status: state.status, name: state.q, tag: state.tag, model: state.model, seed: state.seed, limit: 100 });
  if (view.destroyed) return;
  state.runs = res.runs;
  state.total = res.total;
  if (state.runs.some((r) => !TERMINAL.has(r.status))) {
    const { jobs } = await api.jobs(500);
    state.jobs = new Map();
    for (const j of jobs) if (!state.jobs.has(j.run_id)) state.jobs.set(j.run_id, j);
  }
  render(view);
  loadEvalFigures(state.runs).then((fetched) => { if (fetched && !view.destroyed) render(view); });
}

// One listing request at a time; a refresh asked for meanwhile (a new filter, a job event)
// runs once more when it ends, so the table always ends up matching the latest filters.
function refresh(view) {
  if (view.inflight) {
    view.again = true;
    return view.inflight;
  }
  view.inflight = (async () => {
    try {
      await readListing(view);
    } catch (err) {
      toast(err.message, { error: true });
    } finally {
      view.inflight = null;
    }
    if (view.again && !view.destroyed) {
      view.again = false;
      await refresh(view);
    }
  })();
  return view.inflight;
}

function refreshSoon(view, ms = 250) {
  clearTimeout(view.debounce);
  view.debounce = setTimeout(() => refresh(view), ms);
}

function setTag(view, tag) {
  chooseTag(view.ui.bar, view.state, tag);
  refresh(view);
}

// Live status: update the row at once, then re-read the listing for its figures.
function followJobs(view) {
  return subscribe('jobs', {
    onOpen: () => refreshSoon(view, 50),  // catch up on what happened while the socket was down
    onMessage(m) {
      const runId = m.data && m.data.run_id;
      const status = m.data && m.data.status;
      const run = view.state.runs.find((r) => r.id === runId);
      if (run && status) {
        run.status = status;
        const cell = view.ui.tbody.querySelector(`tr[data-run="${runId}"] td[data-col="status"]`);
        if (cell) cell.replaceChildren(statusBadge(status));
      }
      refreshSoon(view, run ? 400 : 150);
    },
  });
}

export async function mountRuns(container, { query }) {
  const state = {
    ...filtersFromQuery(query),
    runs: [],
    total: 0,
    selected: new Set(),
    jobs: new Map(),  // run id -> newest job
  };
  const view = { state, ui: runsPage(container, filterBar(state)), destroyed: false, inflight: null, again: false, debounce: null };
  const isDestroyed = () => view.destroyed;
  view.rowActions = {
    onSelect(run, checked) {
      if (checked) state.selected.add(run.id); else state.selected.delete(run.id);
      render(view);
    },
    onTag: (tag) => setTag(view, tag),
    onDeleted(run) {
      state.selected.delete(run.id);
      return refresh(view);
    },
  };
  wireFilterBar(view.ui.bar, state, {
    refresh: () => refresh(view), refreshSoon: () => refreshSoon(view), render: () => render(view), setTag: (tag) => setTag(view, tag),
  });
  view.ui.compareBtn.addEventListener('click', () => {
    location.hash = `#/compare?runs=${[...state.selected].sort((a, b) => a - b).join(',')}`;
  });
  const sub = followJobs(view);
  const poll = setInterval(() => {
    if (state.runs.some((r) => !TERMINAL.has(r.status))) refresh(view);
  }, 2000);

  loadTags(view.ui.bar, state, isDestroyed);
  loadFacets(view.ui.bar, state, isDestroyed);
  await refresh(view);
  return () => {
    view.destroyed = true;
    sub.close();
    clearInterval(poll);
    clearTimeout(view.debounce);
  };
}
