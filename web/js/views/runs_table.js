// The runs list's table: one row per run (select box, name and tags, status, progress, key
// figures, replay / cancel / delete), optionally grouped by tag, kind, model or seed.
import { h, toast } from '../dom.js';
import { api, ApiError } from '../api.js';
import { num, pct, int, when, statusBadge, progressBar, TERMINAL } from '../format.js';

// Finished evaluations do not change: their headline is fetched once and kept across visits
// to the list (run id -> {text, verdict}), a cache rather than a view's state.
const evalFigures = new Map();

// The groups a run falls in: one per tag (untagged runs together), else one.
export function groupKeys(run, by) {
  if (by === 'tag') return run.tags && run.tags.length ? run.tags : ['(no tag)'];
  if (by === 'kind') return [run.kind];
  if (by === 'model') return [run.model || (run.kind === 'train' ? '(trains its own)' : '(no model)')];
  if (by === 'seed') return [run.seed === null || run.seed === undefined ? '(no seed)' : `seed ${run.seed}`];
  return [''];
}

export function runsTable() {
  const tbody = h('tbody');
  const table = h('div', { class: 'table-wrap' }, h('table', { class: 'grid', 'data-testid': 'runs-table' },
    h('thead', {}, h('tr', {},
      h('th', {}, ''), h('th', { class: 'num' }, 'id'), h('th', {}, 'kind'), h('th', {}, 'name'),
      h('th', {}, 'status'), h('th', {}, 'progress'), h('th', {}, 'key figures'), h('th', {}, 'created'), h('th', {}, ''))),
    tbody));
  return { table, tbody };
}

function evalFigureText(run) {
  const f = evalFigures.get(run.id);
  if (!f.verdict) return f.text;
  // The pass rules' verdict, as on the run's page.
  const v = f.verdict;
  return [h('span', { class: `badge ${v.pass ? 'succeeded' : 'failed'}`, 'data-testid': `verdict-${run.id}`, title: v.title },
    v.pass ? `PASS ${v.total}/${v.total}` : `FAIL ${v.failed}/${v.total}`), ' ', f.text];
}

function figures(run) {
  const s = run.summary || {};
  if (run.kind === 'train') {
    if (s.episode === undefined) return '–';
    return `ep ${int(s.episode)} · ${int(s.frames)} frames · return ${num(s.return, 2)} · success ${pct(s.success_rate)} · stage ${s.stage ?? '–'}`;
  }
  if (run.kind === 'eval') {
    if (evalFigures.has(run.id)) return evalFigureText(run);
    if (s.agent) return `last: ${s.agent}, n_obs ${s.n_obs}, ${s.outcome}`;
    return '–';
  }
  const bits = [];
  if (run.outcome) bits.push(`outcome ${run.outcome}`);
  if (s.state) bits.push(s.state);
  return bits.join(' · ') || '–';
}

// An evaluation report's headline: ART-IQN (else any agent) at its largest n_obs, and the verdict.
function reportFigures(rep) {
  const rows = rep.eval || [];
  const art = rows.filter((x) => x.agent === 'ART-IQN');
  const pick = (art.length ? art : rows).reduce((a, b) => (b.n_obs > (a ? a.n_obs : -1) ? b : a), null);
  const rules = rep.thresholds || [];
  const failed = rules.filter((x) => !x.pass);
  return {
    text: pick
      ? `${rows.length} rows · ${pick.agent} @ n_obs ${pick.n_obs}: success ${pct(pick.success_rate)}, collision ${pct(pick.collision_rate)}`
      : 'no table',
    verdict: rules.length ? {
      pass: rep.pass === true, failed: failed.length, total: rules.length,
      title: failed.length ? `failed: ${failed.map((x) => `${x.agent} n_obs ${x.n_obs} ${x.metric}`).join('; ')}` : 'every pass rule holds',
    } : null,
  };
}

// Finished evaluations: the headline of their table, fetched once. True when any was fetched.
export async function loadEvalFigures(runs) {
  const todo = runs.filter((r) => r.kind === 'eval' && r.status === 'succeeded' && !evalFigures.has(r.id)).slice(0, 20);
  if (!todo.length) return false;
  await Promise.all(todo.map(async (r) => {
    try {
      evalFigures.set(r.id, reportFigures(await api.report(r.id)));
    } catch { evalFigures.set(r.id, { text: '–', verdict: null }); }
  }));
  return true;
}

function deleteButton(run, onDeleted) {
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
      await onDeleted(run);
    } catch (err) {
      toast(err instanceof ApiError ? err.message : String(err), { error: true });
      btn.disabled = false;
    }
  });
  return btn;
}

function cancelButton(run, jobs) {
  const btn = h('button', { type: 'button', class: 'small' }, 'Cancel');
  btn.addEventListener('click', async () => {
    const job = jobs.get(run.id);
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
function tagChips(run, onTag) {
  if (!run.tags || !run.tags.length) return null;
  return h('div', { class: 'tags' }, run.tags.map((t) => {
    const chip = h('button', { type: 'button', class: 'tag', title: `show runs tagged ${t}`, 'data-tag': t }, t);
    chip.addEventListener('click', () => onTag(t));
    return chip;
  }));
}

// actions: onSelect(run, checked), onTag(tag), onDeleted(run) (returns a promise).
function runRow(run, state, actions) {
  const box = h('input', { type: 'checkbox', checked: state.selected.has(run.id), 'aria-label': `select run ${run.id}`, 'data-testid': `select-${run.id}` });
  box.addEventListener('change', () => actions.onSelect(run, box.checked));
  const live = !TERMINAL.has(run.status);
  return h('tr', { 'data-run': run.id, 'data-kind': run.kind },
    h('td', {}, box),
    h('td', { class: 'num' }, h('a', { href: `#/runs/${run.id}` }, String(run.id))),
    h('td', {}, h('span', { class: 'kind' }, run.kind)),
    h('td', {}, h('a', { href: `#/runs/${run.id}` }, run.name), tagChips(run, actions.onTag)),
    h('td', { 'data-col': 'status' }, statusBadge(run.status), run.error ? h('div', { class: 'small muted', title: run.error }, run.error.slice(0, 60)) : null),
    h('td', {}, progressBar(run.progress, run.status === 'succeeded'), ' ', h('span', { class: 'small muted' }, pct(run.progress))),
    h('td', { class: 'small' }, figures(run)),
    h('td', { class: 'small muted' }, when(run.created_at)),
    h('td', {}, h('div', { class: 'row' },
      (run.kind !== 'train' && run.status === 'succeeded') || run.kind === 'flight'
        ? h('a', { href: `#/runs/${run.id}/replay?episode=1`, class: 'small' }, 'replay') : null,
      live ? cancelButton(run, state.jobs) : deleteButton(run, actions.onDeleted))));
}

// Groups in order of their newest run; a run with several tags is listed under each.
function groupedRows(state, rowOf) {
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
  return rows;
}

export function renderRows(tbody, state, actions) {
  // A live redraw replaces every row: the focused control gets its focus back in the new row.
  const focusedId = tbody.contains(document.activeElement) ? document.activeElement.dataset.testid || null : null;
  const rowOf = (run) => runRow(run, state, actions);
  tbody.replaceChildren(...(state.group ? groupedRows(state, rowOf) : state.runs.map(rowOf)));
  if (focusedId) {
    const again = tbody.querySelector(`[data-testid="${CSS.escape(focusedId)}"]`);
    if (again) again.focus();
  }
}
