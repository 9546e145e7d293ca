// An evaluation's episode list: filters by agent, n_obs and outcome (the choices grow with the
// episodes seen), a page of rows at a time, a replay link per stored episode.
import { h } from '../dom.js';
import { num, sig } from '../format.js';

const PAGE = 100;
const COLUMNS = ['#', 'agent', 'n_obs', 'episode', 'return', 'outcome', 'steps', 'nav time (s)', 'mean alpha', 'mean RTV', ''];

// The list's elements and its state (`shown`: how many rows the reader has asked for).
export function episodeList() {
  const list = {
    shown: PAGE,
    counter: h('span', { class: 'muted small', 'data-testid': 'episode-count' }),
    filters: {
      agent: h('select', { 'aria-label': 'agent filter' }, h('option', { value: '' }, 'all agents')),
      nObs: h('select', { 'aria-label': 'n_obs filter' }, h('option', { value: '' }, 'all n_obs')),
      outcome: h('select', { 'aria-label': 'outcome filter' }, ['', 'goal', 'collision', 'timeout'].map((o) => h('option', { value: o }, o || 'all outcomes'))),
    },
    more: h('button', { type: 'button', class: 'small' }, 'Show more'),
    tbody: h('tbody'),
  };
  const { filters, counter } = list;
  list.toolbar = h('div', { class: 'toolbar' }, filters.agent, filters.nObs, filters.outcome, counter);
  list.table = h('div', { class: 'table-wrap' }, h('table', { class: 'grid', 'data-testid': 'episodes-table' },
    h('thead', {}, h('tr', {}, COLUMNS.map((t) => h('th', {}, t)))),
    list.tbody));
  return list;
}

// A new filter starts again at one page; "Show more" adds one.
export function wireEpisodeList(list, render) {
  for (const sel of Object.values(list.filters)) sel.addEventListener('change', () => { list.shown = PAGE; render(); });
  list.more.addEventListener('click', () => { list.shown += PAGE; render(); });
}

function matches(filters, e) {
  return (!filters.agent.value || e.agent === filters.agent.value) &&
    (!filters.nObs.value || String(e.n_obs) === filters.nObs.value) &&
    (!filters.outcome.value || e.outcome === filters.outcome.value);
}

function episodeRow(e, id, cfg) {
  return h('tr', {},
    h('td', { class: 'num' }, String(e.idx ?? '')), h('td', {}, e.agent), h('td', { class: 'num' }, String(e.n_obs)),
    h('td', { class: 'num' }, String(e.episode)), h('td', { class: 'num' }, num(e.return, 2)), h('td', {}, e.outcome),
    h('td', { class: 'num' }, String(e.steps ?? '')), h('td', { class: 'num' }, num(e.nav_time_s, 1)),
    h('td', { class: 'num' }, num(e.mean_alpha, 2)), h('td', { class: 'num' }, sig(e.mean_rtv, 3)),
    h('td', {}, e.idx && cfg.trace !== false ? h('a', { href: `#/runs/${id}/replay?episode=${e.idx}` }, 'replay') : ''));
}

// Filter choices from what has been seen.
function growFilterChoices(filters, episodes) {
  for (const [sel, key] of [[filters.agent, 'agent'], [filters.nObs, 'n_obs']]) {
    const have = new Set([...sel.options].map((o) => o.value));
    for (const v of [...new Set(episodes.map((e) => String(e[key])))]) {
      if (!have.has(v)) sel.appendChild(h('option', { value: v }, v));
    }
  }
}

export function renderEpisodeList(list, episodes, { id, cfg, expected }) {
  const { filters, counter, more, tbody } = list;
  const picked = episodes.filter((e) => matches(filters, e));
  counter.textContent = `${episodes.length}${expected ? ' / ' + expected : ''} episodes` + (picked.length !== episodes.length ? `, ${picked.length} shown by the filter` : '');
  more.hidden = picked.length <= list.shown;
  tbody.replaceChildren(...picked.slice(0, list.shown).map((e) => episodeRow(e, id, cfg)));
  growFilterChoices(filters, episodes);
}
