// An evaluation run: the paper's Table II for its rows, success against n_obs per agent, and
// the list of episodes with a replay link each. Live: `eval_episode` events fill the list, the
// progress and the table's running cells (figures of the episodes so far, in grey, never marked
// best), `eval_row` events replace a cell with the evaluator's own; each `trajectory` (sent as its episode ends)
// is drawn in the arena with its RTV and alpha: the latest finished episode, at most once a frame.
import { h, rafThrottle } from '../dom.js';
import { api } from '../api.js';
import { subscribe, openedOrTimeout } from '../ws.js';
import { TERMINAL } from '../format.js';
import { renderTable2, table2Csv, downloadText, successCurves, runningRow } from '../table2.js';
import { createRiskPanel } from '../riskpanel.js';
import { verdictBox, renderVerdict } from './eval_verdict.js';
import { episodeList, wireEpisodeList, renderEpisodeList } from './eval_episodes.js';

const episodeKey = (e) => `${e.agent}|${e.n_obs}|${e.episode}`;

// IQN at five alphas and ART-IQN, DQN, and the two agents that do not learn (every evaluation).
function expectedEpisodes(cfg) {
  const agents = (cfg.iqn !== undefined ? 6 : 0) + (cfg.dqn !== undefined ? 1 : 0) + 2;
  return agents * (cfg.n_obs || []).length * (cfg.episodes || 0);
}

// The page: verdict, Table II with its curves, the episode list; the live episode above them.
function evalPage(container, cfg) {
  const ui = {
    verdict: verdictBox(),
    tableBox: h('div', { 'data-testid': 'table2-box' }),
    curvesBox: h('div', { class: 'plots' }),
    csvBtn: h('button', { type: 'button', 'data-testid': 'csv' }, 'Download CSV'),
    list: episodeList(),
  };
  container.append(
    ui.verdict,
    h('h2', {}, 'Table II'), h('div', { class: 'toolbar' }, ui.csvBtn, h('span', { class: 'muted small' },
      `${cfg.episodes} episodes per agent and n_obs, seed ${cfg.seed}; 95% Wilson intervals for rates, mean ± 1.96 SE for return.`)),
    ui.tableBox, ui.curvesBox,
    h('h2', {}, 'Episodes'),
    ui.list.toolbar, ui.list.table, ui.list.more);
  // The latest finished episode, live (only while the run is running: a finished run has the
  // replay links instead).
  ui.liveInfo = h('p', { class: 'muted small', 'data-testid': 'live-episode' });
  ui.liveBox = h('div', { class: 'hidden', 'data-testid': 'live-episode-box' },
    h('h2', {}, 'Latest episode'), ui.liveInfo);
  container.insertBefore(ui.liveBox, container.querySelector('h2'));
  return ui;
}

// The newest trajectory in the arena, with its RTV and alpha; the panel is made on the first.
function drawLatest(ev) {
  const traj = ev.latest;
  const { liveBox, liveInfo } = ev.ui;
  const steps = (traj.steps || []).filter((p) => Number.isFinite(p.x) && Number.isFinite(p.y));
  if (!steps.length) return;
  if (!ev.live) {
    liveBox.classList.remove('hidden');
    ev.live = createRiskPanel(liveBox, { syncKey: `eval-${ev.id}`, timeLabel: 'step' });
  }
  const { live } = ev;
  live.setWorld(traj.world || null);
  live.setSeries(steps.map((p) => p.t), steps.map((p) => (Number.isFinite(p.rtv) ? p.rtv : null)),
    steps.map((p) => (Number.isFinite(p.alpha) ? p.alpha : null)),
    steps.map((p) => ({ x: p.x, y: p.y, rtv: p.rtv, alpha: p.alpha })));
  const last = steps[steps.length - 1];
  live.setTrailEnd(steps.length - 1);
  live.showFrame({ ...steps[Math.max(0, steps.length - 2)], t: last.t, x: last.x, y: last.y, lasers: last.lasers });
  liveInfo.textContent = `${traj.agent} · n_obs ${traj.n_obs} · episode ${traj.episode} · ${steps.length - 1} steps`;
}

// The evaluator's rows, and a running row for every cell with episodes but no row yet.
function shownRows({ rows, episodes, cfg }) {
  const have = new Set(rows.map((r) => `${r.agent}|${r.n_obs}`));
  const cells = new Map();
  for (const e of episodes) {
    const key = `${e.agent}|${e.n_obs}`;
    if (!have.has(key) && !cells.has(key)) cells.set(key, [e.agent, e.n_obs]);
  }
  return [...rows, ...[...cells.values()].map(([agent, n]) => runningRow(agent, n, episodes, cfg.episodes))];
}

function renderRows(ev) {
  const all = shownRows(ev);
  ev.ui.tableBox.replaceChildren(renderTable2([{ run: ev.run, rows: all }]));
  if (ev.curves) ev.curves.destroy();
  ev.curves = all.length ? successCurves(ev.ui.curvesBox, [{ run: ev.run, rows: all }]) : null;
}

function renderEpisodes(ev) {
  renderEpisodeList(ev.ui.list, ev.episodes, { id: ev.id, cfg: ev.cfg, expected: ev.expected });
  if (ev.expected && !TERMINAL.has(ev.run.status)) ev.header.setProgress(Math.min(1, ev.episodes.length / ev.expected));
}

function addEpisode(ev, e) {
  const key = episodeKey(e);
  if (ev.seen.has(key)) return;
  ev.seen.add(key);
  ev.episodes.push(e);
}

function handleEvalEvent(ev, m) {
  if (m.type === 'eval_episode') {
    addEpisode(ev, m.data);
    ev.draw.episodes();
    ev.draw.rows();
  } else if (m.type === 'eval_row') {
    const i = ev.rows.findIndex((r) => r.agent === m.data.agent && r.n_obs === m.data.n_obs);
    if (i >= 0) ev.rows[i] = m.data; else ev.rows.push(m.data);
    ev.draw.rows();
  } else if (m.type === 'trajectory') {
    ev.latest = m.data;
    ev.draw.latest();
  } else if (m.type === 'done') {
    reload(ev);
  }
}

// The stored report and episodes; a stored episode replaces the live one (it has its idx for
// the replay link).
async function reload(ev) {
  const [report, eps] = await Promise.all([api.report(ev.id).catch(() => ({ eval: [] })), api.episodes(ev.id, 10000, 0).catch(() => ({ episodes: [] }))]);
  ev.rows = report.eval || [];
  renderVerdict(ev.ui.verdict, report, ev.run);
  for (const e of eps.episodes) {
    const key = episodeKey(e);
    if (ev.seen.has(key)) {
      const i = ev.episodes.findIndex((x) => episodeKey(x) === key);
      if (i >= 0) ev.episodes[i] = e;
    } else addEpisode(ev, e);
  }
  ev.episodes.sort((a, b) => (a.idx ?? 1e12) - (b.idx ?? 1e12));
  ev.draw.rows();
  ev.draw.episodes();
}

// From seq 0: a run opened while queued or running misses none of its episodes. Events wait
// in ev.buffer until the stored history is in.
function subscribeLive(ev) {
  return subscribe(`run:${ev.id}`, {
    since: 0,
    onMessage(m) {
      if (!ev.ready) { ev.buffer.push(m); return; }
      handleEvalEvent(ev, m);
    },
  });
}

export async function mountEvalRun(container, run, header) {
  const cfg = run.config || {};
  const ev = {
    id: run.id, run, cfg, header, expected: expectedEpisodes(cfg),
    ui: evalPage(container, cfg),
    rows: [], episodes: [], seen: new Set(), curves: null, live: null, latest: null,
    ready: false, buffer: [],
  };
  ev.draw = {
    latest: rafThrottle(() => drawLatest(ev)),
    rows: rafThrottle(() => renderRows(ev)),
    episodes: rafThrottle(() => renderEpisodes(ev)),
  };
  wireEpisodeList(ev.ui.list, ev.draw.episodes);
  ev.ui.csvBtn.addEventListener('click', () => downloadText(`run-${ev.id}-table2.csv`, table2Csv([{ run: ev.run, rows: ev.rows }]), 'text/csv'));

  let sub = null;
  if (!TERMINAL.has(run.status)) {
    sub = subscribeLive(ev);
    await openedOrTimeout(sub);
  }
  await reload(ev);
  ev.ready = true;
  for (const m of ev.buffer) handleEvalEvent(ev, m);

  return {
    onRun(r) { ev.run = r; if (TERMINAL.has(r.status)) reload(ev); },
    destroy() {
      if (sub) sub.close();
      if (ev.curves) ev.curves.destroy();
      if (ev.live) ev.live.destroy();
    },
  };
}
