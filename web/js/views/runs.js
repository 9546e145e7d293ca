// #/runs?kind=&status=&q=&tag=&model=&seed=&group= : every run with its status, progress, tags
// and key figures; filter by kind, status, tag, model and seed and search names (server-side),
// group by tag, kind, model or seed, select runs to compare, cancel or delete. Status changes arrive live on the `jobs`
// WebSocket topic; progress is re-read (a cached listing) while something runs.
import { h, toast } from '../dom.js';
import { api, ApiError } from '../api.js';
import { subscribe } from '../ws.js';
import { num, pct, int, when, statusBadge, progressBar, TERMINAL } from '../format.js';
import { runStatuses } from '../api_schema.js';

const KINDS = ['', 'train', 'eval', 'flight'];
const GROUPS = [['', 'no grouping'], ['tag', 'group by tag'], ['kind', 'group by kind'], ['model', 'group by model'], ['seed', 'group by seed']];

// The groups a run falls in: one per tag (untagged runs together), else one.
export function groupKeys(run, by) {
  if (by === 'tag') return run.tags && run.tags.length ? run.tags : ['(no tag)'];
  if (by === 'kind') return [run.kind];
  if (by === 'model') return [run.model || (run.kind === 'train' ? '(trains its own)' : '(no model)')];
  if (by === 'seed') return [run.seed === null || run.seed === undefined ? '(no seed)' : `seed ${run.seed}`];
  return [''];
}
const evalFigures = new Map();  // run id -> text; finished evaluations do not change

export async function mountRuns(container, { query }) {
  const state = {
    kind: KINDS.includes(query.get('kind')) ? query.get('kind') : '',
    status: runStatuses().includes(query.get('status')) ? query.get('status') : '',
    q: (query.get('q') || '').slice(0, 200),
    tag: (query.get('tag') || '').slice(0, 40),
    model: (query.get('model') || '').slice(0, 200),
    seed: /^\d{1,18}$/.test(query.get('seed') || '') ? query.get('seed') : '',
    group: GROUPS.some(([g]) => g === query.get('group')) ? query.get('group') : '',
    runs: [],
    total: 0,
    selected: new Set(),
    jobs: new Map(),  // run id -> newest job
  };
  let destroyed = false;

  const kindSel = h('select', { 'aria-label': 'kind', 'data-testid': 'filter-kind' },
    KINDS.map((k) => h('option', { value: k, selected: k === state.kind }, k || 'all kinds')));
  const statusSel = h('select', { 'aria-label': 'status', 'data-testid': 'filter-status' },
    ['', ...runStatuses()].map((s) => h('option', { value: s, selected: s === state.status }, s || 'any status')));
  const search = h('input', { type: 'search', placeholder: 'search names', value: state.q, 'data-testid': 'search', 'aria-label': 'search names' });
  const tagSel = h('select', { 'aria-label': 'tag', 'data-testid': 'filter-tag' }, h('option', { value: '' }, 'any tag'));
  const modelSel = h('select', { 'aria-label': 'model', 'data-testid': 'filter-model' }, h('option', { value: '' }, 'any model'));
  const seedSel = h('select', { 'aria-label': 'seed', 'data-testid': 'filter-seed' }, h('option', { value: '' }, 'any seed'));
  const groupSel = h('select', { 'aria-label': 'group by', 'data-testid': 'group-by' },
    GROUPS.map(([g, label]) => h('option', { value: g, selected: g === state.group }, label)));
  const compareBtn = h('button', { type: 'button', disabled: true, 'data-testid': 'compare-selected' }, 'Compare selected');
  const totalEl = h('span', { class: 'muted small' });
  const tbody = h('tbody');
  const empty = h('p', { class: 'muted', hidden: true }, 'No runs match. ', h('a', { href: '#/launch' }, 'Launch one.'));

  container.append(
    h('div', { class: 'run-head' }, h('h1', {}, 'Runs'), h('a', { class: 'button primary', href: '#/launch' }, 'Launch a job')),
    h('div', { class: 'toolbar' }, kindSel, statusSel, tagSel, modelSel, seedSel, search, groupSel, compareBtn, totalEl),
    h('div', { class: 'table-wrap' }, h('table', { class: 'grid', 'data-testid': 'runs-table' },
      h('thead', {}, h('tr', {},
        h('th', {}, ''), h('th', { class: 'num' }, 'id'), h('th', {}, 'kind'), h('th', {}, 'name'),
        h('th', {}, 'status'), h('th', {}, 'progress'), h('th', {}, 'key figures'), h('th', {}, 'created'), h('th', {}, ''))),
      tbody)),
    empty);

  function syncAddress() {
    const p = new URLSearchParams();
    if (state.kind) p.set('kind', state.kind);
    if (state.status) p.set('status', state.status);
    if (state.q) p.set('q', state.q);
    if (state.tag) p.set('tag', state.tag);
    if (state.model) p.set('model', state.model);
    if (state.seed) p.set('seed', state.seed);
    if (state.group) p.set('group', state.group);
    const text = p.toString();
    history.replaceState(null, '', '#/runs' + (text ? '?' + text : ''));
  }

  function figures(run) {
    const s = run.summary || {};
    if (run.kind === 'train') {
      if (s.episode === undefined) return '–';
      return `ep ${int(s.episode)} · ${int(s.frames)} frames · return ${num(s.return, 2)} · success ${pct(s.success_rate)} · stage ${s.stage ?? '–'}`;
    }
    if (run.kind === 'eval') {
      if (evalFigures.has(run.id)) {
        const f = evalFigures.get(run.id);
        if (!f.verdict) return f.text;
        // The pass rules' verdict, as on the run's page.
        const v = f.verdict;
        return [h('span', { class: `badge ${v.pass ? 'succeeded' : 'failed'}`, 'data-testid': `verdict-${run.id}`, title: v.title },
          v.pass ? `PASS ${v.total}/${v.total}` : `FAIL ${v.failed}/${v.total}`), ' ', f.text];
      }
      if (s.agent) return `last: ${s.agent}, n_obs ${s.n_obs}, ${s.outcome}`;
      return '–';
    }
    const bits = [];
    if (run.outcome) bits.push(`outcome ${run.outcome}`);
    if (s.state) bits.push(s.state);
    return bits.join(' · ') || '–';
  }

  // Finished evaluations: the headline of their table, fetched once.
  async function loadEvalFigures(runs) {
    const todo = runs.filter((r) => r.kind === 'eval' && r.status === 'succeeded' && !evalFigures.has(r.id)).slice(0, 20);
    if (!todo.length) return;
    await Promise.all(todo.map(async (r) => {
      try {
        const rep = await api.report(r.id);
        const rows = rep.eval || [];
        const art = rows.filter((x) => x.agent === 'ART-IQN');
        const pick = (art.length ? art : rows).reduce((a, b) => (b.n_obs > (a ? a.n_obs : -1) ? b : a), null);
        const rules = rep.thresholds || [];
        const failed = rules.filter((x) => !x.pass);
        evalFigures.set(r.id, {
          text: pick
            ? `${rows.length} rows · ${pick.agent} @ n_obs ${pick.n_obs}: success ${pct(pick.success_rate)}, collision ${pct(pick.collision_rate)}`
            : 'no table',
          verdict: rules.length ? {
            pass: rep.pass === true, failed: failed.length, total: rules.length,
            title: failed.length ? `failed: ${failed.map((x) => `${x.agent} n_obs ${x.n_obs} ${x.metric}`).join('; ')}` : 'every pass rule holds',
          } : null,
        });
      } catch { evalFigures.set(r.id, { text: '–', verdict: null }); }
    }));
    if (!destroyed) render();
  }

  function deleteButton(run) {
    const btn = h('button', { type: 'button', class: 'danger small', 'data-testid': `delete-${run.id}` }, 'Delete');
    let armed = null;
    btn.addEventListener('click', async () => {
      if (!armed) {
        // Two clicks, no modal dialog: the first arms the button for a few seconds.
        btn.classList.add('armed');
        btn.textContent = 'Confirm delete';
        armed = setTimeout(() => { armed = null; btn.classList.remove('armed'); btn.textContent = 'Delete'; }, 4000);
        return;
      }
      clearTimeout(armed);
      btn.disabled = true;
      try {
        await api.deleteRun(run.id);
        toast(`Run ${run.id} deleted`);
        state.selected.delete(run.id);
        await refresh();
      } catch (err) {
        toast(err instanceof ApiError ? err.message : String(err), { error: true });
        btn.disabled = false;
      }
    });
    return btn;
  }

  function cancelButton(run) {
    const btn = h('button', { type: 'button', class: 'small' }, 'Cancel');
    btn.addEventListener('click', async () => {
      const job = state.jobs.get(run.id);
      if (!job) return toast('no job found for this run', { error: true });
      btn.disabled = true;
      try {
        await api.cancel(job.id);
        toast(`Cancelling job ${job.id}`);
      } catch (err) {
        toast(err.message, { error: true });
        btn.disabled = false;
      }
    });
    return btn;
  }

  // A run's tags; a click filters the list by that tag.
  function tagChips(run) {
    if (!run.tags || !run.tags.length) return null;
    return h('div', { class: 'tags' }, run.tags.map((t) => {
      const chip = h('button', { type: 'button', class: 'tag', title: `show runs tagged ${t}`, 'data-tag': t }, t);
      chip.addEventListener('click', () => setTag(t));
      return chip;
    }));
  }

  function setTag(tag) {
    state.tag = tag;
    if (![...tagSel.options].some((o) => o.value === tag)) tagSel.appendChild(h('option', { value: tag }, tag));
    tagSel.value = tag;
    syncAddress();
    refresh();
  }

  // The models and seeds runs use, as filter choices (from one unfiltered listing).
  async function loadFacets() {
    try {
      const { runs } = await api.runs({ limit: 500 });
      if (destroyed) return;
      const models = new Map();
      const seeds = new Set();
      for (const r of runs) {
        for (const m of r.models || []) models.set(String(m), typeof m === 'number' ? `run ${m}` : m);
        if (r.seed !== null && r.seed !== undefined) seeds.add(String(r.seed));
      }
      if (state.model && !models.has(state.model)) models.set(state.model, state.model);
      if (state.seed) seeds.add(state.seed);
      modelSel.replaceChildren(h('option', { value: '' }, 'any model'),
        ...[...models].sort((a, b) => a[1].localeCompare(b[1])).map(([v, label]) => h('option', { value: v, selected: v === state.model }, label)));
      seedSel.replaceChildren(h('option', { value: '' }, 'any seed'),
        ...[...seeds].sort((a, b) => Number(a) - Number(b)).map((v) => h('option', { value: v, selected: v === state.seed }, `seed ${v}`)));
    } catch { /* the filters still work from the address */ }
  }

  async function loadTags() {
    try {
      const { tags } = await api.tags();
      if (destroyed) return;
      const names = tags.map((t) => t.tag);
      if (state.tag && !names.includes(state.tag)) names.push(state.tag);
      tagSel.replaceChildren(h('option', { value: '' }, 'any tag'),
        ...names.map((t) => {
          const n = tags.find((x) => x.tag === t);
          return h('option', { value: t, selected: t === state.tag }, n ? `${t} (${n.runs})` : t);
        }));
    } catch { /* the filter still works from the address */ }
  }

  function render() {
    totalEl.textContent = `${state.total} run${state.total === 1 ? '' : 's'}`;
    empty.hidden = state.runs.length > 0;
    compareBtn.disabled = state.selected.size < 1;
    compareBtn.textContent = `Compare selected (${state.selected.size})`;
    // A live redraw replaces every row: the focused control gets its focus back in the new row.
    const focusedId = tbody.contains(document.activeElement) ? document.activeElement.dataset.testid || null : null;
    const rowOf = (run) => {
      const box = h('input', { type: 'checkbox', checked: state.selected.has(run.id), 'aria-label': `select run ${run.id}`, 'data-testid': `select-${run.id}` });
      box.addEventListener('change', () => {
        if (box.checked) state.selected.add(run.id); else state.selected.delete(run.id);
        render();
      });
      const live = !TERMINAL.has(run.status);
      return h('tr', { 'data-run': run.id, 'data-kind': run.kind },
        h('td', {}, box),
        h('td', { class: 'num' }, h('a', { href: `#/runs/${run.id}` }, String(run.id))),
        h('td', {}, h('span', { class: 'kind' }, run.kind)),
        h('td', {}, h('a', { href: `#/runs/${run.id}` }, run.name), tagChips(run)),
        h('td', { 'data-col': 'status' }, statusBadge(run.status), run.error ? h('div', { class: 'small muted', title: run.error }, run.error.slice(0, 60)) : null),
        h('td', {}, progressBar(run.progress, run.status === 'succeeded'), ' ', h('span', { class: 'small muted' }, pct(run.progress))),
        h('td', { class: 'small' }, figures(run)),
        h('td', { class: 'small muted' }, when(run.created_at)),
        h('td', {}, h('div', { class: 'row' },
          (run.kind !== 'train' && run.status === 'succeeded') || run.kind === 'flight'
            ? h('a', { href: `#/runs/${run.id}/replay?episode=1`, class: 'small' }, 'replay') : null,
          live ? cancelButton(run) : deleteButton(run))));
    };
    if (!state.group) {
      tbody.replaceChildren(...state.runs.map(rowOf));
    } else {
      // Groups in order of their newest run; a run with several tags is listed under each.
      const groups = new Map();
      for (const run of state.runs) {
        for (const key of groupKeys(run, state.group)) {
          if (!groups.has(key)) groups.set(key, []);
          groups.get(key).push(run);
        }
      }
      const rows = [];
      for (const [key, runs] of groups) {
        rows.push(h('tr', { class: 'group-head', 'data-group': key },
          h('th', { colspan: '9', scope: 'rowgroup' }, key, h('span', { class: 'muted small' }, ` · ${runs.length} run${runs.length === 1 ? '' : 's'}`))));
        rows.push(...runs.map(rowOf));
      }
      tbody.replaceChildren(...rows);
    }
    if (focusedId) {
      const again = tbody.querySelector(`[data-testid="${CSS.escape(focusedId)}"]`);
      if (again) again.focus();
    }
  }

  // One listing request at a time; a refresh asked for meanwhile (a new filter, a job event)
  // runs once more when it ends, so the table always ends up matching the latest filters.
  let inflight = null;
  let again = false;
  async function refresh() {
    if (inflight) {
      again = true;
      return inflight;
    }
    inflight = (async () => {
      try {
        const res = await api.runs({ kind: state.kind, status: state.status, name: state.q, tag: state.tag, model: state.model, seed: state.seed, limit: 100 });
        if (destroyed) return;
        state.runs = res.runs;
        state.total = res.total;
        if (state.runs.some((r) => !TERMINAL.has(r.status))) {
          const { jobs } = await api.jobs(500);
          state.jobs = new Map();
          for (const j of jobs) if (!state.jobs.has(j.run_id)) state.jobs.set(j.run_id, j);
        }
        render();
        loadEvalFigures(state.runs);
      } catch (err) {
        toast(err.message, { error: true });
      } finally {
        inflight = null;
      }
      if (again && !destroyed) {
        again = false;
        await refresh();
      }
    })();
    return inflight;
  }

  let debounce = null;
  const refreshSoon = (ms = 250) => {
    clearTimeout(debounce);
    debounce = setTimeout(refresh, ms);
  };

  kindSel.addEventListener('change', () => { state.kind = kindSel.value; syncAddress(); refresh(); });
  statusSel.addEventListener('change', () => { state.status = statusSel.value; syncAddress(); refresh(); });
  tagSel.addEventListener('change', () => setTag(tagSel.value));
  modelSel.addEventListener('change', () => { state.model = modelSel.value; syncAddress(); refresh(); });
  seedSel.addEventListener('change', () => { state.seed = seedSel.value; syncAddress(); refresh(); });
  groupSel.addEventListener('change', () => { state.group = groupSel.value; syncAddress(); render(); });
  search.addEventListener('input', () => { state.q = search.value.trim().slice(0, 200); syncAddress(); refreshSoon(); });
  compareBtn.addEventListener('click', () => {
    location.hash = `#/compare?runs=${[...state.selected].sort((a, b) => a - b).join(',')}`;
  });

  // Live status: update the row at once, then re-read the listing for its figures.
  const sub = subscribe('jobs', {
    onOpen: () => refreshSoon(50),  // catch up on what happened while the socket was down
    onMessage(m) {
      const runId = m.data && m.data.run_id;
      const status = m.data && m.data.status;
      const run = state.runs.find((r) => r.id === runId);
      if (run && status) {
        run.status = status;
        const cell = tbody.querySelector(`tr[data-run="${runId}"] td[data-col="status"]`);
        if (cell) cell.replaceChildren(statusBadge(status));
      }
      refreshSoon(run ? 400 : 150);
    },
  });
  const poll = setInterval(() => {
    if (state.runs.some((r) => !TERMINAL.has(r.status))) refresh();
  }, 2000);

  loadTags();
  loadFacets();
  await refresh();
  return () => {
    destroyed = true;
    sub.close();
    clearInterval(poll);
    clearTimeout(debounce);
  };
}
