// An evaluation run: the paper's Table II for its rows, success against n_obs per agent, and
// the list of episodes with a replay link each. Live: `eval_episode` events fill the list, the
// progress and the table's running cells (figures of the episodes so far, in grey, never marked
// best), `eval_row` events replace a cell with the evaluator's own; each `trajectory` (sent as its episode ends)
// is drawn in the arena with its RTV and alpha: the latest finished episode, at most once a frame.
import { h, rafThrottle } from '../dom.js';
import { api } from '../api.js';
import { subscribe, openedOrTimeout } from '../ws.js';
import { num, sig, TERMINAL } from '../format.js';
import { renderTable2, table2Csv, downloadText, successCurves, runningRow } from '../table2.js';
import { createRiskPanel } from '../riskpanel.js';

const PAGE = 100;

export async function mountEvalRun(container, run, header) {
  const id = run.id;
  const cfg = run.config || {};
  // IQN at five alphas and ART-IQN, DQN, and the two agents that do not learn (every evaluation).
  const agents = (cfg.iqn !== undefined ? 6 : 0) + (cfg.dqn !== undefined ? 1 : 0) + 2;
  const expected = agents * (cfg.n_obs || []).length * (cfg.episodes || 0);

  // The pass rules (CI thresholds), judged by the report on the 95% bound: a banner and a line
  // per rule, so a red gate says which rule failed and by how much.
  const verdictBox = h('div', { class: 'verdict hidden', 'data-testid': 'verdict', role: 'status' });
  const renderVerdict = (report) => {
    const rules = report.thresholds || [];
    if (!rules.length) { verdictBox.classList.add('hidden'); return; }
    const failed = rules.filter((r) => !r.pass).length;
    const finished = TERMINAL.has(run.status);
    const state = !finished ? 'pending' : report.pass ? 'pass' : 'fail';
    verdictBox.className = `verdict ${state}`;
    verdictBox.dataset.state = state;
    const headline = state === 'pending' ? `${rules.length} pass rule${rules.length > 1 ? 's' : ''}, judged when the run ends`
      : state === 'pass' ? `PASS: all ${rules.length} rule${rules.length > 1 ? 's' : ''} hold`
        : `FAIL: ${failed} of ${rules.length} rule${rules.length > 1 ? 's' : ''} ${failed === 1 ? 'fails' : 'fail'}${run.status !== 'succeeded' ? ` (the run ${run.status})` : ''}`;
    verdictBox.replaceChildren(h('strong', {}, headline), h('ul', {}, rules.map((r) => {
      const bound = r.min !== undefined ? `≥ ${r.min}` : `≤ ${r.max}`;
      const side = r.min !== undefined ? 'lower' : 'upper';
      const seen = r.observed === null || r.observed === undefined ? (r.reason || 'no value')
        : `observed ${sig(r.observed, 3)}, judged on ${sig(r.judged_on, 3)}${r.metric === 'return_mean' ? '' : ` (${side} end of the 95% interval)`}`;
      return h('li', { 'data-rule-pass': String(Boolean(r.pass)) }, h('span', { class: `badge ${r.pass ? 'succeeded' : 'failed'}` }, r.pass ? 'pass' : 'fail'),
        ` ${r.agent} at n_obs ${r.n_obs}: ${r.metric} ${bound}; ${seen}`);
    })));
  };
  const tableBox = h('div', { 'data-testid': 'table2-box' });
  const curvesBox = h('div', { class: 'plots' });
  const csvBtn = h('button', { type: 'button', 'data-testid': 'csv' }, 'Download CSV');
  const counter = h('span', { class: 'muted small', 'data-testid': 'episode-count' });
  const filters = {
    agent: h('select', { 'aria-label': 'agent filter' }, h('option', { value: '' }, 'all agents')),
    nObs: h('select', { 'aria-label': 'n_obs filter' }, h('option', { value: '' }, 'all n_obs')),
    outcome: h('select', { 'aria-label': 'outcome filter' }, ['', 'goal', 'collision', 'timeout'].map((o) => h('option', { value: o }, o || 'all outcomes'))),
  };
  const more = h('button', { type: 'button', class: 'small' }, 'Show more');
  const tbody = h('tbody');
  container.append(
    verdictBox,
    h('h2', {}, 'Table II'), h('div', { class: 'toolbar' }, csvBtn, h('span', { class: 'muted small' },
      `${cfg.episodes} episodes per agent and n_obs, seed ${cfg.seed}; 95% Wilson intervals for rates, mean ± 1.96 SE for return.`)),
    tableBox, curvesBox,
    h('h2', {}, 'Episodes'),
    h('div', { class: 'toolbar' }, filters.agent, filters.nObs, filters.outcome, counter),
    h('div', { class: 'table-wrap' }, h('table', { class: 'grid', 'data-testid': 'episodes-table' },
      h('thead', {}, h('tr', {}, ['#', 'agent', 'n_obs', 'episode', 'return', 'outcome', 'steps', 'nav time (s)', 'mean alpha', 'mean RTV', ''].map((t) => h('th', {}, t)))),
      tbody)),
    more);

  // The latest finished episode, live (only while the run is running: a finished run has the
  // replay links instead).
  let live = null;
  let latest = null;
  const liveInfo = h('p', { class: 'muted small', 'data-testid': 'live-episode' });
  const liveBox = h('div', { class: 'hidden', 'data-testid': 'live-episode-box' },
    h('h2', {}, 'Latest episode'), liveInfo);
  container.insertBefore(liveBox, container.querySelector('h2'));
  const drawLatest = rafThrottle(() => {
    const traj = latest;
    const steps = (traj.steps || []).filter((p) => Number.isFinite(p.x) && Number.isFinite(p.y));
    if (!steps.length) return;
    if (!live) {
      liveBox.classList.remove('hidden');
      live = createRiskPanel(liveBox, { syncKey: `eval-${id}`, timeLabel: 'step' });
    }
    live.setWorld(traj.world || null);
    live.setSeries(steps.map((p) => p.t), steps.map((p) => (Number.isFinite(p.rtv) ? p.rtv : null)),
      steps.map((p) => (Number.isFinite(p.alpha) ? p.alpha : null)),
      steps.map((p) => ({ x: p.x, y: p.y, rtv: p.rtv, alpha: p.alpha })));
    const last = steps[steps.length - 1];
    live.setTrailEnd(steps.length - 1);
    live.showFrame({ ...steps[Math.max(0, steps.length - 2)], t: last.t, x: last.x, y: last.y, lasers: last.lasers });
    liveInfo.textContent = `${traj.agent} · n_obs ${traj.n_obs} · episode ${traj.episode} · ${steps.length - 1} steps`;
  });

  let rows = [];
  const episodes = [];
  let shown = PAGE;
  let curves = null;

  // The evaluator's rows, and a running row for every cell with episodes but no row yet.
  const shownRows = () => {
    const have = new Set(rows.map((r) => `${r.agent}|${r.n_obs}`));
    const cells = new Map();
    for (const e of episodes) {
      const key = `${e.agent}|${e.n_obs}`;
      if (!have.has(key) && !cells.has(key)) cells.set(key, [e.agent, e.n_obs]);
    }
    return [...rows, ...[...cells.values()].map(([agent, n]) => runningRow(agent, n, episodes, cfg.episodes))];
  };
  const renderRows = rafThrottle(() => {
    const all = shownRows();
    tableBox.replaceChildren(renderTable2([{ run, rows: all }]));
    if (curves) curves.destroy();
    curves = all.length ? successCurves(curvesBox, [{ run, rows: all }]) : null;
  });
  const matches = (e) => (!filters.agent.value || e.agent === filters.agent.value) &&
    (!filters.nObs.value || String(e.n_obs) === filters.nObs.value) &&
    (!filters.outcome.value || e.outcome === filters.outcome.value);
  const renderEpisodes = rafThrottle(() => {
    const list = episodes.filter(matches);
    counter.textContent = `${episodes.length}${expected ? ' / ' + expected : ''} episodes` + (list.length !== episodes.length ? `, ${list.length} shown by the filter` : '');
    more.hidden = list.length <= shown;
    tbody.replaceChildren(...list.slice(0, shown).map((e) => h('tr', {},
      h('td', { class: 'num' }, String(e.idx ?? '')), h('td', {}, e.agent), h('td', { class: 'num' }, String(e.n_obs)),
      h('td', { class: 'num' }, String(e.episode)), h('td', { class: 'num' }, num(e.return, 2)), h('td', {}, e.outcome),
      h('td', { class: 'num' }, String(e.steps ?? '')), h('td', { class: 'num' }, num(e.nav_time_s, 1)),
      h('td', { class: 'num' }, num(e.mean_alpha, 2)), h('td', { class: 'num' }, sig(e.mean_rtv, 3)),
      h('td', {}, e.idx && cfg.trace !== false ? h('a', { href: `#/runs/${id}/replay?episode=${e.idx}` }, 'replay') : ''))));
    // Filter choices from what has been seen.
    for (const [sel, key] of [[filters.agent, 'agent'], [filters.nObs, 'n_obs']]) {
      const have = new Set([...sel.options].map((o) => o.value));
      for (const v of [...new Set(episodes.map((e) => String(e[key])))]) {
        if (!have.has(v)) sel.appendChild(h('option', { value: v }, v));
      }
    }
    if (expected && !TERMINAL.has(run.status)) header.setProgress(Math.min(1, episodes.length / expected));
  });
  for (const sel of Object.values(filters)) sel.addEventListener('change', () => { shown = PAGE; renderEpisodes(); });
  more.addEventListener('click', () => { shown += PAGE; renderEpisodes(); });
  csvBtn.addEventListener('click', () => downloadText(`run-${id}-table2.csv`, table2Csv([{ run, rows }]), 'text/csv'));

  const seen = new Set();
  const addEpisode = (e) => {
    const key = `${e.agent}|${e.n_obs}|${e.episode}`;
    if (seen.has(key)) return;
    seen.add(key);
    episodes.push(e);
  };

  const buffer = [];
  let ready = false;
  let sub = null;
  if (!TERMINAL.has(run.status)) {
    // From seq 0: a run opened while queued or running misses none of its episodes.
    sub = subscribe(`run:${id}`, {
      since: 0,
      onMessage(m) {
        if (!ready) { buffer.push(m); return; }
        handle(m);
      },
    });
    await openedOrTimeout(sub);
  }
  function handle(m) {
    if (m.type === 'eval_episode') {
      addEpisode(m.data);
      renderEpisodes();
      renderRows();
    } else if (m.type === 'eval_row') {
      const i = rows.findIndex((r) => r.agent === m.data.agent && r.n_obs === m.data.n_obs);
      if (i >= 0) rows[i] = m.data; else rows.push(m.data);
      renderRows();
    } else if (m.type === 'trajectory') {
      latest = m.data;
      drawLatest();
    } else if (m.type === 'done') {
      reload();
    }
  }

  async function reload() {
    const [report, eps] = await Promise.all([api.report(id).catch(() => ({ eval: [] })), api.episodes(id, 10000, 0).catch(() => ({ episodes: [] }))]);
    rows = report.eval || [];
    renderVerdict(report);
    for (const e of eps.episodes) {
      const key = `${e.agent}|${e.n_obs}|${e.episode}`;
      if (seen.has(key)) {
        const i = episodes.findIndex((x) => `${x.agent}|${x.n_obs}|${x.episode}` === key);
        if (i >= 0) episodes[i] = e;  // the stored row has its idx for the replay link
      } else addEpisode(e);
    }
    episodes.sort((a, b) => (a.idx ?? 1e12) - (b.idx ?? 1e12));
    renderRows();
    renderEpisodes();
  }
  await reload();
  ready = true;
  for (const m of buffer) handle(m);

  return {
    onRun(r) { run = r; if (TERMINAL.has(r.status)) reload(); },
    destroy() {
      if (sub) sub.close();
      if (curves) curves.destroy();
      if (live) live.destroy();
    },
  };
}
