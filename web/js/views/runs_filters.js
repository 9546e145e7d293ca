// The runs list's filter bar: kind, status, tag, model and seed, the name search and the
// grouping, read from the address and written back to it as they change.
import { h } from '../dom.js';
import { api } from '../api.js';
import { runStatuses } from '../api_schema.js';

const KINDS = ['', 'train', 'eval', 'flight'];
const GROUPS = [['', 'no grouping'], ['tag', 'group by tag'], ['kind', 'group by kind'], ['model', 'group by model'], ['seed', 'group by seed']];
const ADDRESS_KEYS = ['kind', 'status', 'q', 'tag', 'model', 'seed', 'group'];

// The filters a link brings; anything it cannot mean is dropped.
export function filtersFromQuery(query) {
  return {
    kind: KINDS.includes(query.get('kind')) ? query.get('kind') : '',
    status: runStatuses().includes(query.get('status')) ? query.get('status') : '',
    q: (query.get('q') || '').slice(0, 200),
    tag: (query.get('tag') || '').slice(0, 40),
    model: (query.get('model') || '').slice(0, 200),
    seed: /^\d{1,18}$/.test(query.get('seed') || '') ? query.get('seed') : '',
    group: GROUPS.some(([g]) => g === query.get('group')) ? query.get('group') : '',
  };
}

// The address follows the filters (no history entry), so a copied link opens the same list.
export function syncAddress(state) {
  const p = new URLSearchParams();
  for (const key of ADDRESS_KEYS) if (state[key]) p.set(key, state[key]);
  const text = p.toString();
  history.replaceState(null, '', '#/runs' + (text ? '?' + text : ''));
}

export function filterBar(state) {
  return {
    kind: h('select', { 'aria-label': 'kind', 'data-testid': 'filter-kind' },
      KINDS.map((k) => h('option', { value: k, selected: k === state.kind }, k || 'all kinds'))),
    status: h('select', { 'aria-label': 'status', 'data-testid': 'filter-status' },
      ['', ...runStatuses()].map((s) => h('option', { value: s, selected: s === state.status }, s || 'any status'))),
    search: h('input', { type: 'search', placeholder: 'search names', value: state.q, 'data-testid': 'search', 'aria-label': 'search names' }),
    tag: h('select', { 'aria-label': 'tag', 'data-testid': 'filter-tag' }, h('option', { value: '' }, 'any tag')),
    model: h('select', { 'aria-label': 'model', 'data-testid': 'filter-model' }, h('option', { value: '' }, 'any model')),
    seed: h('select', { 'aria-label': 'seed', 'data-testid': 'filter-seed' }, h('option', { value: '' }, 'any seed')),
    group: h('select', { 'aria-label': 'group by', 'data-testid': 'group-by' },
      GROUPS.map(([g, label]) => h('option', { value: g, selected: g === state.group }, label))),
  };
}

// Picks a tag (a select's choice or a row's chip), adding it to the choices if new.
export function chooseTag(bar, state, tag) {
  state.tag = tag;
  if (![...bar.tag.options].some((o) => o.value === tag)) bar.tag.appendChild(h('option', { value: tag }, tag));
  bar.tag.value = tag;
  syncAddress(state);
}

// Every change goes into the state and the address; then the list is re-read (refresh), or
// only regrouped (render), or re-read after a pause in typing (refreshSoon).
export function wireFilterBar(bar, state, { refresh, refreshSoon, render, setTag }) {
  const onChange = (key, sel) => sel.addEventListener('change', () => { state[key] = sel.value; syncAddress(state); refresh(); });
  onChange('kind', bar.kind);
  onChange('status', bar.status);
  bar.tag.addEventListener('change', () => setTag(bar.tag.value));
  onChange('model', bar.model);
  onChange('seed', bar.seed);
  bar.group.addEventListener('change', () => { state.group = bar.group.value; syncAddress(state); render(); });
  bar.search.addEventListener('input', () => { state.q = bar.search.value.trim().slice(0, 200); syncAddress(state); refreshSoon(); });
}

// The models and seeds runs use, as filter choices (from one unfiltered listing).
export async function loadFacets(bar, state, isDestroyed) {
  try {
    const { runs } = await api.runs({ limit: 500 });
    if (isDestroyed()) return;
    const models = new Map();
    const seeds = new Set();
    for (const r of runs) {
      for (const m of r.models || []) models.set(String(m), typeof m === 'number' ? `run ${m}` : m);
      if (r.seed !== null && r.seed !== undefined) seeds.add(String(r.seed));
    }
    if (state.model && !models.has(state.model)) models.set(state.model, state.model);
    if (state.seed) seeds.add(state.seed);
    bar.model.replaceChildren(h('option', { value: '' }, 'any model'),
      ...[...models].sort((a, b) => a[1].localeCompare(b[1])).map(([v, label]) => h('option', { value: v, selected: v === state.model }, label)));
    bar.seed.replaceChildren(h('option', { value: '' }, 'any seed'),
      ...[...seeds].sort((a, b) => Number(a) - Number(b)).map((v) => h('option', { value: v, selected: v === state.seed }, `seed ${v}`)));
  } catch { /* the filters still work from the address */ }
}

export async function loadTags(bar, state, isDestroyed) {
  try {
    const { tags } = await api.tags();
    if (isDestroyed()) return;
    const names = tags.map((t) => t.tag);
    if (state.tag && !names.includes(state.tag)) names.push(state.tag);
    bar.tag.replaceChildren(h('option', { value: '' }, 'any tag'),
      ...names.map((t) => {
        const n = tags.find((x) => x.tag === t);
        return h('option', { value: t, selected: t === state.tag }, n ? `${t} (${n.runs})` : t);
      }));
  } catch { /* the filter still works from the address */ }
}
