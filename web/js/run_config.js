// What the compared runs were made of: a hyper-parameter table (one row per run, one column per
// config key, nested keys flattened as "net.hidden"), the keys whose values differ between runs
// highlighted; and evaluations of the same models grouped across their seeds, every Table II
// figure as the mean over the seeds with a Student-t 95% interval.
import { h } from './dom.js';
import { num, pct } from './format.js';

// Keys always shown when present, whether they differ or not: what a reader asks first.
const CORE = ['preset', 'algo', 'frames', 'seed', 'iqn', 'iqn.file', 'iqn.run', 'dqn', 'dqn.file', 'dqn.run', 'model', 'n_obs', 'episodes', 'agents', 'eta'];

export function flatten(value, prefix = '', out = {}) {
  if (value && typeof value === 'object' && !Array.isArray(value)) {
    for (const [k, v] of Object.entries(value)) flatten(v, prefix ? `${prefix}.${k}` : k, out);
  } else {
    // A list of plain values reads as one; a list of objects (pass rules) as its JSON.
    const plain = Array.isArray(value) && value.every((v) => v === null || typeof v !== 'object');
    out[prefix] = Array.isArray(value) ? (plain ? value.join(', ') : JSON.stringify(value)) : String(value);
  }
  return out;
}

// {keys, differs}: the columns to show (core keys, then every differing one) and which differ.
export function configColumns(runs) {
  const flat = runs.map((r) => flatten(r.config || {}));
  const all = [...new Set(flat.flatMap((f) => Object.keys(f)))];
  const differs = new Set(all.filter((k) => new Set(flat.map((f) => (k in f ? f[k] : '∅'))).size > 1));
  const keys = [...CORE.filter((k) => all.includes(k)), ...all.filter((k) => differs.has(k) && !CORE.includes(k)).sort()];
  return { keys, differs, flat };
}

export function renderConfigTable(runs) {
  const { keys, differs, flat } = configColumns(runs);
  if (!keys.length) return h('p', { class: 'muted' }, 'These runs have no config.');
  return h('div', { class: 'table-wrap' }, h('table', { class: 'grid config-table', 'data-testid': 'config-table' },
    h('thead', {}, h('tr', {}, h('th', {}, 'run'), keys.map((k) => h('th', { class: differs.has(k) ? 'differs' : '', 'data-key': k }, k)))),
    h('tbody', {}, runs.map((r, i) => h('tr', { 'data-run': r.id }, h('td', {}, `${r.id} ${r.name}`),
      keys.map((k) => h('td', { class: differs.has(k) ? 'differs' : '', 'data-key': k }, k in flat[i] ? flat[i][k] : '–')))))));
}

// Two-sided 97.5% Student t quantiles for 1..10 degrees of freedom; 1.96 beyond.
const T975 = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228];

// Mean and the t interval's half width of `values` (null half width for a single value).
export function tInterval(values) {
  const n = values.length;
  const mean = values.reduce((a, b) => a + b, 0) / n;
  if (n < 2) return { mean, half: null };
  const sd = Math.sqrt(values.reduce((a, v) => a + (v - mean) ** 2, 0) / (n - 1));
  return { mean, half: (n - 1 <= T975.length ? T975[n - 2] : 1.96) * sd / Math.sqrt(n) };
}

// Evaluation runs that differ only in their seed: the same config once the seed is left out.
export function seedGroups(runs) {
  const groups = new Map();
  for (const r of runs) {
    if (r.kind !== 'eval' || !(r.eval && r.eval.length)) continue;
    const { seed, ...rest } = r.config || {};
    const key = JSON.stringify(flatten(rest), Object.keys(flatten(rest)).sort());
    if (!groups.has(key)) groups.set(key, []);
    groups.get(key).push(r);
  }
  return [...groups.values()].filter((g) => new Set(g.map((r) => (r.config || {}).seed)).size > 1);
}

// [key, label, format]: rates as percentages, the return as a number.
const rate = (v) => pct(v, 0);
const value = (v) => num(v, 2);
const METRICS = [
  ['success_rate', 'Success', rate],
  ['collision_rate', 'Collision', rate],
  ['timeout_rate', 'Timeout', rate],
  ['return_mean', 'Return', value],
];

// One table per group: agents x n_obs, each metric as mean ± half width over the group's runs.
export function renderSeedGroup(group) {
  const nObs = [...new Set(group.flatMap((r) => r.eval.map((x) => x.n_obs)))].sort((a, b) => a - b);
  const agents = [...new Set(group.flatMap((r) => r.eval.map((x) => x.agent)))];
  return h('div', { class: 'table-wrap' }, h('table', { class: 'grid table2 seed-group', 'data-testid': 'seed-group', 'data-runs': group.map((r) => r.id).join(',') },
    h('thead', {}, h('tr', {}, h('th', { class: 'agent', rowspan: 2 }, 'Agent'),
      nObs.map((n) => h('th', { class: 'group group-start', colspan: METRICS.length }, `n_obs = ${n}`))),
    h('tr', {}, nObs.flatMap(() => METRICS.map(([, label], i) => h('th', { class: i === 0 ? 'group-start' : '' }, label))))),
    h('tbody', {}, agents.map((agent) => h('tr', { 'data-agent': agent }, h('td', { class: 'agent' }, agent),
      nObs.flatMap((n) => METRICS.map(([key, , fmt], i) => {
        const values = group.map((r) => r.eval.find((x) => x.agent === agent && x.n_obs === n)).filter(Boolean)
          .map((x) => x[key]).filter(Number.isFinite);
        if (!values.length) return h('td', { class: i === 0 ? 'group-start' : '' }, '–');
        const { mean, half } = tInterval(values);
        // A rate's interval is shown within [0, 1]: two seeds give t = 12.7 and wide bounds.
        const ci = half === null ? '' : fmt === rate ? `[${rate(Math.max(0, mean - half))}, ${rate(Math.min(1, mean + half))}] ` : `± ${value(half)} `;
        return h('td', { class: i === 0 ? 'group-start' : '', 'data-col': `${n}:${key}`, 'data-mean': String(mean), 'data-half': half === null ? '' : String(half),
          title: `mean over ${values.length} seeds, Student-t 95% interval` }, fmt(mean), h('span', { class: 'ci' }, `${ci}(${values.length} seeds)`));
      })))))));
}
