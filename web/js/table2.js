// The paper's Table II: agents x n_obs, with return, success, collision and timeout rates and
// navigation time; 95% intervals (Wilson for rates, from the server; mean ± 1.96 SE for the
// return); a column's best is marked only where it is separated: its 95% interval clear of
// every other cell's in that column (a top value inside the others' noise is no winner).
// Navigation diagnostics beside them: the share
// of successes that detoured (left the straight start-goal line by more than 0.5 m) and the
// success rate on maps whose straight line is blocked, with its count and interval. Also its CSV,
// a success-vs-n_obs plot, and runningRow(): a cell's figures from the episodes seen so far, the
// same definitions as the evaluator's (engine/src/rl/evaluator.cc), for a live table.
import { h } from './dom.js';
import { limits } from './api_schema.js';
import { makePlot } from './plots.js';
import { num, pct, color } from './format.js';

const COLUMNS = [
  { key: 'return', label: 'Return', better: 'max', value: (r) => r.return_mean, ci: (r) => returnCi(r) },
  { key: 'success', label: 'Success', better: 'max', value: (r) => r.success_rate, ci: (r) => r.success_ci },
  { key: 'collision', label: 'Collision', better: 'min', value: (r) => r.collision_rate, ci: (r) => r.collision_ci },
  { key: 'timeout', label: 'Timeout', better: 'min', value: (r) => r.timeout_rate, ci: (r) => r.timeout_ci },
  { key: 'nav', label: 'Nav. time (s)', better: 'min', value: (r) => r.nav_time_s, ci: (r) => navCi(r) },
  { key: 'detour', label: 'Detour', better: null, value: (r) => r.detour_share,
    title: 'share of successes whose path left the straight start-goal line by more than 0.5 m' },
  { key: 'blocked', label: 'Success, line blocked', better: 'max', value: (r) => (r.line_blocked ? r.line_blocked.success_rate : null),
    ci: (r) => (r.line_blocked ? r.line_blocked.success_ci : null),
    title: 'success rate on the maps whose straight start-goal corridor is blocked (count of such maps)' },
];

const Z95 = 1.959963984540054;
const DETOUR_MIN_M = 0.5;  // engine::kDetourMin_m

// The Wilson score interval of k successes in n (z = 1.96), as the evaluator's WilsonInterval.
export function wilson(k, n) {
  if (!(n > 0)) return [0, 1];
  const p = k / n;
  const z2n = (Z95 * Z95) / n;
  const centre = (p + z2n / 2) / (1 + z2n);
  const half = (Z95 * Math.sqrt((p * (1 - p)) / n + z2n / (4 * n))) / (1 + z2n);
  return [Math.max(0, centre - half), Math.min(1, centre + half)];
}

function split(list) {
  const n = list.length;
  const count = (o) => list.filter((e) => e.outcome === o).length;
  const [k, c, t] = [count('goal'), count('collision'), count('timeout')];
  return { episodes: n, successes: k, collisions: c, timeouts: t,
    success_rate: n ? k / n : NaN, collision_rate: n ? c / n : NaN, timeout_rate: n ? t / n : NaN,
    success_ci: wilson(k, n), collision_ci: wilson(c, n), timeout_ci: wilson(t, n) };
}

// One Table II cell from its episodes so far (eval_episode events or stored episodes): rates
// with Wilson intervals, the return's mean and population sd, the mean navigation time of the
// successes, detours, and the blocked / free-line split. `of` is the cell's planned episodes.
export function runningRow(agent, nObs, episodes, of) {
  const list = episodes.filter((e) => e.agent === agent && e.n_obs === nObs);
  const n = list.length;
  const all = split(list);
  const returns = list.map((e) => e.return).filter(Number.isFinite);
  const mean = returns.length ? returns.reduce((a, b) => a + b, 0) / returns.length : NaN;
  const sumSq = returns.reduce((a, b) => a + b * b, 0);
  const wins = list.filter((e) => e.outcome === 'goal');
  const nav = wins.map((e) => e.nav_time_s).filter(Number.isFinite);
  const detours = wins.filter((e) => e.max_deviation_m > DETOUR_MIN_M).length;
  return {
    agent, n_obs: nObs, episodes: n, running: { done: n, of },
    return_mean: mean, return_sd: returns.length ? Math.sqrt(Math.max(0, sumSq / returns.length - mean * mean)) : NaN,
    success_rate: all.success_rate, collision_rate: all.collision_rate, timeout_rate: all.timeout_rate,
    success_ci: all.success_ci, collision_ci: all.collision_ci, timeout_ci: all.timeout_ci,
    nav_time_s: nav.length ? nav.reduce((a, b) => a + b, 0) / nav.length : NaN,
    successes: wins.length, detours, detour_share: wins.length ? detours / wins.length : NaN,
    unseen_collisions: list.filter((e) => e.unseen_collision).length,
    line_blocked: split(list.filter((e) => e.line_blocked)), line_free: split(list.filter((e) => !e.line_blocked)),
  };
}

export function returnCi(r) {
  if (!Number.isFinite(r.return_mean) || !Number.isFinite(r.return_sd) || !(r.episodes > 0)) return null;
  const half = 1.96 * r.return_sd / Math.sqrt(r.episodes);
  return [r.return_mean - half, r.return_mean + half];
}

// Mean navigation time of the successes ± 1.96 SE (needs two successes and their sd).
export function navCi(r) {
  if (!Number.isFinite(r.nav_time_s) || !Number.isFinite(r.nav_time_sd) || !(r.successes > 1)) return null;
  const half = 1.96 * r.nav_time_sd / Math.sqrt(r.successes);
  return [r.nav_time_s - half, r.nav_time_s + half];
}

// The separated best of one column: the single top cell whose interval lies wholly above (for
// 'max') or below (for 'min') every other cell's interval. Cells are [{key, value, ci}]; returns
// the winner's key or null (a tie at the top, a missing interval or any overlap).
export function separatedBest(cells, better) {
  const valid = cells.filter((c) => Number.isFinite(c.value));
  if (valid.length < 2) return null;  // one cell is not a comparison
  const sign = better === 'max' ? 1 : -1;
  const top = Math.max(...valid.map((c) => sign * c.value));
  const tops = valid.filter((c) => Math.abs(sign * c.value - top) < 1e-12);
  if (tops.length !== 1) return null;
  const w = tops[0];
  if (!Array.isArray(w.ci)) return null;
  for (const c of valid) {
    if (c === w) continue;
    if (!Array.isArray(c.ci)) return null;
    const clear = better === 'max' ? w.ci[0] > c.ci[1] : w.ci[1] < c.ci[0];
    if (!clear) return null;
  }
  return w.key;
}

const agentOrder = (a) => {
  const agents = limits().agents;
  const i = agents.indexOf(a);
  return i < 0 ? agents.length : i;
};

// [{run, rows}] -> the table's rows: one per (run, agent), cells by n_obs.
function layout(entries) {
  const nObs = [...new Set(entries.flatMap((e) => e.rows.map((r) => r.n_obs)))].sort((a, b) => a - b);
  const lines = [];
  for (const { run, rows } of entries) {
    const agents = [...new Set(rows.map((r) => r.agent))].sort((a, b) => agentOrder(a) - agentOrder(b));
    for (const agent of agents) {
      const cells = new Map(rows.filter((r) => r.agent === agent).map((r) => [r.n_obs, r]));
      lines.push({ run, agent, cells, label: entries.length > 1 ? `run ${run.id} · ${agent}` : agent });
    }
  }
  // The separated best per (n_obs, column), across every line.
  const best = new Map();
  for (const n of nObs) {
    for (const col of COLUMNS) {
      if (!col.better) continue;  // a diagnostic, not a score
      // A running cell is not a result yet: it is never marked best, nor counted against others.
      const cells = lines.map((l, i) => ({ key: i, r: l.cells.get(n) })).filter((c) => c.r && !c.r.running)
        .map((c) => ({ key: c.key, value: col.value(c.r), ci: col.ci(c.r) }));
      const winner = separatedBest(cells, col.better);
      if (winner !== null) best.set(`${n}|${col.key}`, winner);
    }
  }
  return { nObs, lines, best };
}

function cell(col, r) {
  if (!r) return ['–', null];
  if (col.key === 'return') {
    const ci = returnCi(r);
    return [num(r.return_mean, 2), ci ? `[${num(ci[0], 2)}, ${num(ci[1], 2)}]` : null];
  }
  if (col.key === 'nav') return [num(r.nav_time_s, 2), null];
  if (col.key === 'detour') {
    if (!Number.isFinite(r.detour_share)) return ['–', null];
    return [pct(r.detour_share, 0), `${r.detours}/${r.successes}`];
  }
  if (col.key === 'blocked') {
    const b = r.line_blocked;
    if (!b || !(b.episodes > 0)) return ['–', null];
    return [pct(b.success_rate, 0), `${b.successes}/${b.episodes} [${pct(b.success_ci[0], 0)}, ${pct(b.success_ci[1], 0)}]`];
  }
  const ci = r[`${col.key}_ci`];
  return [pct(col.value(r), 0), Array.isArray(ci) ? `[${pct(ci[0], 0)}, ${pct(ci[1], 0)}]` : null];
}

export function renderTable2(entries) {
  const { nObs, lines, best } = layout(entries);
  if (!lines.length) return h('p', { class: 'muted' }, 'No evaluation rows yet.');
  const head1 = h('tr', {}, h('th', { class: 'agent', rowspan: 2 }, 'Agent'),
    nObs.map((n) => h('th', { class: 'group group-start', colspan: COLUMNS.length }, `n_obs = ${n}`)));
  const head2 = h('tr', {}, nObs.flatMap((n) => COLUMNS.map((c, i) => h('th', { class: i === 0 ? 'group-start' : '', title: c.title || null }, c.label))));
  const body = lines.map((l, li) => h('tr', { 'data-agent': l.agent, 'data-run': l.run.id },
    h('td', { class: 'agent' }, l.label),
    nObs.flatMap((n) => COLUMNS.map((c, i) => {
      const r = l.cells.get(n);
      const [text, ci] = cell(c, r);
      const isBest = r && !r.running && best.get(`${n}|${c.key}`) === li;
      const running = r && r.running ? `running: ${r.running.done}${r.running.of ? ` of ${r.running.of}` : ''} episodes` : null;
      return h('td', { class: [i === 0 ? 'group-start' : '', isBest ? 'best' : '', running ? 'running' : ''].join(' ').trim(), 'data-col': `${n}:${c.key}`,
        'data-running': running ? String(r.running.done) : null, title: isBest ? 'best in this column, its 95% interval clear of every other' : running },
        text, ci ? h('span', { class: 'ci' }, ci) : null);
    }))));
  return h('div', { class: 'table-wrap' }, h('table', { class: 'grid table2', 'data-testid': 'table2' }, h('thead', {}, head1, head2), h('tbody', {}, body)));
}

function csvCell(v) {
  if (v === null || v === undefined) return '';
  const s = String(v);
  return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

export function table2Csv(entries) {
  const header = ['run_id', 'run_name', 'agent', 'n_obs', 'episodes', 'return_mean', 'return_sd', 'return_ci_lo', 'return_ci_hi',
    'success_rate', 'success_ci_lo', 'success_ci_hi', 'collision_rate', 'collision_ci_lo', 'collision_ci_hi',
    'timeout_rate', 'timeout_ci_lo', 'timeout_ci_hi', 'nav_time_s', 'successes', 'detours', 'detour_share', 'unseen_collisions',
    'line_blocked_episodes', 'line_blocked_successes', 'line_blocked_success_rate', 'line_blocked_collision_rate',
    'line_free_episodes', 'line_free_successes', 'line_free_success_rate', 'line_free_collision_rate'];
  const out = [header.join(',')];
  for (const { run, rows } of entries) {
    for (const r of [...rows].sort((a, b) => agentOrder(a.agent) - agentOrder(b.agent) || a.n_obs - b.n_obs)) {
      const ci = returnCi(r) || [null, null];
      const pair = (k) => (Array.isArray(r[k]) ? r[k] : [null, null]);
      const split = (b) => (b ? [b.episodes, b.successes, b.success_rate, b.collision_rate] : [null, null, null, null]);
      out.push([run.id, run.name, r.agent, r.n_obs, r.episodes, r.return_mean, r.return_sd, ci[0], ci[1],
        r.success_rate, ...pair('success_ci'), r.collision_rate, ...pair('collision_ci'),
        r.timeout_rate, ...pair('timeout_ci'), r.nav_time_s, r.successes, r.detours, r.detour_share, r.unseen_collisions,
        ...split(r.line_blocked), ...split(r.line_free)].map(csvCell).join(','));
    }
  }
  return out.join('\n') + '\n';
}

export function downloadText(filename, text, type = 'text/plain') {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = h('a', { href: url, download: filename, style: { display: 'none' } });
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

// Success rate against n_obs, one line per (run, agent): the curves of Table II.
export function successCurves(parent, entries) {
  const nObs = [...new Set(entries.flatMap((e) => e.rows.map((r) => r.n_obs)))].sort((a, b) => a - b);
  const series = [];
  const data = [nObs];
  let i = 0;
  for (const { run, rows } of entries) {
    const agents = [...new Set(rows.map((r) => r.agent))].sort((a, b) => agentOrder(a) - agentOrder(b));
    for (const agent of agents) {
      const art = agent === 'ART-IQN';
      series.push({ label: entries.length > 1 ? `${run.id} ${agent}` : agent, stroke: color(i++), width: art ? 3 : 1.5,
        dash: art ? undefined : [6, 3], points: { show: true, size: 6 } });
      data.push(nObs.map((n) => {
        const r = rows.find((x) => x.agent === agent && x.n_obs === n);
        return r ? r.success_rate : null;
      }));
    }
  }
  return makePlot(parent, { title: 'Success rate against n_obs', testId: 'success-vs-nobs', height: 240, xLabel: 'n_obs', xInteger: true,
    scales: { y: { range: [0, 1.02] } }, series, data });
}
