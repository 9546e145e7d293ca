// A training run: return (raw and smoothed), success / collision / timeout rates, loss,
// epsilon and alpha per episode, curriculum stages marked on the x axis, frames/s and ETA.
// History: GET /metrics?max_points= (decimated by the server: each bucket keeps its first, min and
// max point, so a 100k-frame run costs the same to draw as a short one) plus the outcomes of
// GET /episodes for the rates. Live: `episode` events on the run's WebSocket topic, drawn at most
// once per animation frame. The held-out check (greedy policy on a fixed-start suite at n_obs 6
// and 12, every 20k frames) comes as `heldout` events, stored as heldout_* metrics.
// The reader's plot settings (plot_prefs.js) choose the smoothing of the return and the loss, the
// x axis (episode, frames or wall time, mapped from each episode's own record) and a log loss.
// The address keeps them with the plots' x zoom and hidden series (view_state.js), so a copied
// link opens this page as the reader left it.
import { h, rafThrottle, figure } from '../dom.js';
import { api, allEpisodes } from '../api.js';
import { subscribe, openedOrTimeout } from '../ws.js';
import { uPlot, makePlot, stageMarksPlugin } from '../plots.js';
import { plotPrefsFrom, onPlotPrefs, prefsToolbar, prefsParams, emaSmooth, X_LABELS } from '../plot_prefs.js';
import { linkedView } from '../view_state.js';
import { num, pct, int, duration, TERMINAL } from '../format.js';

const MAX_POINTS = 1500;      // per series from the server
const MAX_LIVE_POINTS = 6000; // past this, older points are thinned in the browser

// Rolling outcome rates over the curriculum window (0: cumulative, as the reference counts).
class Rates {
  constructor(window) {
    this.window = window;
    this.queue = [];
    this.counts = { goal: 0, collision: 0, timeout: 0 };
    this.n = 0;
  }
  push(outcome) {
    this.queue.push(outcome);
    if (outcome in this.counts) this.counts[outcome]++;
    this.n++;
    if (this.window > 0 && this.queue.length > this.window) {
      const old = this.queue.shift();
      if (old in this.counts) this.counts[old]--;
      this.n--;
    }
    if (this.window === 0) this.queue.length = 0;
    return [this.counts.goal / this.n, this.counts.collision / this.n, this.counts.timeout / this.n];
  }
}

// Keeps the newest `tail` points whole and every other point before them.
function compact(data, tail = 1000) {
  const n = data[0].length;
  if (n <= MAX_LIVE_POINTS) return data;
  const cut = n - tail;
  return data.map((col) => col.filter((_, i) => i >= cut || i % 2 === 0));
}

// At most MAX_POINTS rows, keeping the last.
function thinTo(cols) {
  const n = cols[0].length;
  if (n <= MAX_POINTS) return cols;
  const k = Math.ceil(n / MAX_POINTS);
  return cols.map((c) => c.filter((_, i) => i % k === 0 || i === n - 1));
}

function series(metrics, key) {
  const s = metrics.series[key];
  return s ? [s.steps, s.values] : [[], []];
}

export async function mountTrainRun(container, run, header, query = new URLSearchParams()) {
  const id = run.id;
  const totalFrames = (run.config && run.config.frames) || 0;
  const windowSize = run.config && Number.isInteger(run.config.curriculum_window) ? run.config.curriculum_window : 100;
  const stageMarks = [];
  // Each episode's frames and wall time, for the x axes other than the episode.
  const frameOf = new Map();
  const wallOf = new Map();
  const noteEpisode = (ep, frames, elapsed) => {
    if (Number.isFinite(frames)) frameOf.set(ep, frames);
    if (Number.isFinite(elapsed)) wallOf.set(ep, elapsed / 60);
  };
  let prefs = plotPrefsFrom(query);
  const link = linkedView(query);
  link.provide(() => prefsParams(prefs));
  const xOf = (ep) => (prefs.xAxis === 'frames' ? frameOf.get(ep) : prefs.xAxis === 'wall' ? wallOf.get(ep) : ep);
  const stages = () => stageMarks.map((m) => ({ ...m, x: xOf(m.x) })).filter((m) => Number.isFinite(m.x));

  const figs = {
    episodes: h('span', { class: 'value', 'data-testid': 'fig-episodes' }, '–'),
    frames: h('span', { class: 'value', 'data-testid': 'fig-frames' }, '–'),
    capped: h('span', { class: 'muted small', 'data-testid': 'fig-capped' }),
    fps: h('span', { class: 'value', 'data-testid': 'fig-fps' }, '–'),
    eta: h('span', { class: 'value', 'data-testid': 'fig-eta' }, '–'),
    elapsed: h('span', { class: 'value' }, '–'),
    stage: h('span', { class: 'value' }, '–'),
    success: h('span', { class: 'value' }, '–'),
    ret: h('span', { class: 'value' }, '–'),
  };
  container.append(h('div', { class: 'panel', style: { marginTop: '.8rem' } }, h('div', { class: 'figures' },
    figure('episodes', figs.episodes), figure('frames', h('span', {}, figs.frames, ' ', figs.capped)), figure('frames/s', figs.fps),
    figure('ETA', figs.eta), figure('elapsed', figs.elapsed), figure('stage', figs.stage),
    figure(`success (last ${windowSize || 'all'})`, figs.success), figure('return (smoothed)', figs.ret))));

  // Live episodes never reset a zoomed or panned plot; "follow latest" slides its window instead.
  const followBox = h('input', { type: 'checkbox', 'data-testid': 'follow-latest' });
  const fullBtn = h('button', { type: 'button', class: 'small', 'data-testid': 'full-range' }, 'Full range');
  container.append(h('div', { class: 'toolbar' },
    h('label', { class: 'small' }, followBox, ' follow latest'), fullBtn, prefsToolbar()),
    h('p', { class: 'muted small' }, 'drag to zoom (a box zooms y too) · Shift-drag to pan · Ctrl-wheel to zoom · double-click for the full range'));
  const grid = h('div', { class: 'plots' });
  container.appendChild(grid);
  const sync = `train-${id}`;
  const plots = {};
  // The cards, made again when the x axis or the loss scale changes (their axes change).
  function buildPlots() {
    for (const p of Object.values(plots)) p.destroy();
    const common = { xLabel: X_LABELS[prefs.xAxis], xInteger: prefs.xAxis !== 'wall', syncKey: sync, plugins: [stageMarksPlugin(stages)], follow: () => followBox.checked, link };
    Object.assign(plots, {
      ret: makePlot(grid, { ...common, title: 'Return', testId: 'return', series: [
        { label: 'raw', stroke: 'rgba(0, 114, 178, 0.35)', width: 1 },
        { label: 'smoothed', stroke: '#0b4f8a', width: 2.2 }] }),
      rates: makePlot(grid, { ...common, title: `Outcome rates (last ${windowSize || 'all'} episodes)`, testId: 'rates',
        scales: { y: { range: [0, 1] } }, series: [
          { label: 'success', stroke: '#009E73', width: 2 },
          { label: 'collision', stroke: '#C0392B', width: 2 },
          { label: 'timeout', stroke: '#E69F00', width: 2 }] }),
      loss: makePlot(grid, { ...common, title: `Loss (quantile Huber, episode mean${prefs.logY ? ', log scale' : ''})`, testId: 'loss',
        scales: prefs.logY ? { y: { distr: 3 } } : {}, series: [
          { label: 'loss', stroke: 'rgba(122, 81, 149, 0.35)', width: 1 },
          { label: 'smoothed', stroke: '#7a5195', width: 2 }] }),
      explore: makePlot(grid, { ...common, title: 'Exploration and risk', testId: 'explore',
        scales: { y: { range: [0, 1.05] } }, series: [
          { label: 'epsilon', stroke: '#444444', width: 2 },
          { label: 'alpha (per episode)', stroke: '#CC79A7', width: 0, points: { show: true, size: 4, fill: '#CC79A7' } }] }),
      heldout: makePlot(grid, { ...common, title: 'Held-out check (fixed start, greedy)', testId: 'heldout',
        scales: { y: { range: [0, 1] } }, series: [
          { label: 'success n_obs 6', stroke: '#009E73', width: 2, points: { show: true, size: 6 } },
          { label: 'success n_obs 12', stroke: '#0b6e4f', width: 2, dash: [6, 3], points: { show: true, size: 6 } },
          { label: 'collision n_obs 6', stroke: '#C0392B', width: 1.5, points: { show: true, size: 5 } },
          { label: 'collision n_obs 12', stroke: '#7f1d1d', width: 1.5, dash: [6, 3], points: { show: true, size: 5 } }] }),
    });
    grid.dataset.xAxis = prefs.xAxis;
    grid.dataset.logY = String(prefs.logY);
  }
  buildPlots();
  fullBtn.addEventListener('click', () => { for (const p of Object.values(plots)) p.resetView(); });
  const HELDOUT_KEYS = ['heldout_success_n6', 'heldout_success_n12', 'heldout_collision_n6', 'heldout_collision_n12'];
  // Per episode, as stored: data[k][0] holds episodes; the smoothed columns are made at draw time.
  const data = {};
  const returns = [[], []];  // every episode's return (complete, unlike the decimated metrics)
  // The columns a plot shows: x mapped to the chosen axis (rows without a mapping dropped), the
  // smoothed series computed over what is drawn, non-positive losses left out of a log scale.
  function view(k) {
    let cols = data[k];
    if (k === 'ret') {
      const smooth = emaSmooth(returns[1], prefs.smoothing);
      cols = uPlot.join([[cols[0], cols[1]], thinTo([returns[0], smooth])]).map((c) => Array.from(c));
    } else if (k === 'loss') {
      const y = prefs.logY ? cols[1].map((v) => (v > 0 ? v : null)) : cols[1];
      cols = [cols[0], y, emaSmooth(y, prefs.smoothing)];
    }
    if (prefs.xAxis === 'episode') return cols;
    const x = cols[0].map(xOf);
    return cols.map((c, j) => (j === 0 ? x : c).filter((_, i) => Number.isFinite(x[i])));
  }
  const redraw = rafThrottle(() => {
    for (const k of Object.keys(plots)) {
      if (!data[k]) continue;  // history not loaded yet
      data[k] = compact(data[k]);
      plots[k].setData(view(k));
    }
  });
  const stopPrefs = onPlotPrefs((next, change) => {
    prefs = next;
    if ('xAxis' in change || 'logY' in change) buildPlots();
    redraw();
    link.changed();  // the address follows the settings (prefsParams above)
  });

  let last = run.summary && run.summary.episode !== undefined ? run.summary : null;
  let etaAt = null;
  let lastEp = 0;
  let rates = new Rates(windowSize);
  const smoothNow = () => {
    const s = emaSmooth(returns[1].slice(-2000), prefs.smoothing);
    return s.length ? s[s.length - 1] : null;
  };

  function showFigures() {
    if (!last) return;
    figs.episodes.textContent = int(last.episode);
    figs.frames.textContent = `${int(last.frames)}${totalFrames ? ' / ' + int(totalFrames) : ''}`;
    // A run stopped by its episode cap is complete short of its frame budget: say which limit.
    const maxEpisodes = (run.config && run.config.max_episodes) || 0;
    const capped = TERMINAL.has(run.status) && maxEpisodes > 0 && last.episode >= maxEpisodes && last.frames < totalFrames;
    figs.frames.title = capped ? `ended at max_episodes = ${int(maxEpisodes)}, before the frame budget` : '';
    figs.capped.textContent = capped ? `ended at max_episodes (${int(maxEpisodes)})` : '';
    figs.fps.textContent = num(last.frames_per_s, 1);
    figs.elapsed.textContent = duration(last.elapsed_s);
    figs.stage.textContent = String(last.stage ?? '–');
    figs.success.textContent = pct(last.success_rate);
    figs.ret.textContent = num(smoothNow(), 2);
    const live = !TERMINAL.has(run.status);
    figs.eta.textContent = live && etaAt ? duration(Math.max(0, (etaAt - Date.now()) / 1000)) : live ? '–' : 'done';
  }

  function noteStage(ep, stage) {
    const cur = stageMarks.length ? stageMarks[stageMarks.length - 1].stage : 1;
    if (Number.isFinite(stage) && stage > cur) stageMarks.push({ x: ep, stage, label: `stage ${stage}` });
  }

  // One live held-out check: a point per series at the episode after which it ran.
  function appendHeldout(e) {
    if (!Number.isInteger(e.episode) || !data.heldout) return;
    const cols = data.heldout;
    if (cols[0].length && cols[0][cols[0].length - 1] >= e.episode) return;
    noteEpisode(e.episode, e.frames, undefined);
    cols[0].push(e.episode);
    HELDOUT_KEYS.forEach((k, i) => cols[i + 1].push(e[k.slice('heldout_'.length)] ?? null));
    redraw();
  }

  // One live episode event.
  function append(e) {
    if (!Number.isInteger(e.episode) || e.episode <= lastEp) return;
    lastEp = e.episode;
    const [s, c, t] = rates.push(e.outcome);
    returns[0].push(e.episode);
    returns[1].push(Number.isFinite(e.return) ? e.return : null);
    noteEpisode(e.episode, e.frames, e.elapsed_s);
    const push = (k, ...vals) => { data[k][0].push(e.episode); vals.forEach((v, i) => data[k][i + 1].push(v ?? null)); };
    push('ret', e.return);
    push('rates', s, c, t);
    push('loss', e.loss);
    push('explore', e.epsilon, e.alpha);
    noteStage(e.episode, e.stage);
    last = e;
    etaAt = Number.isFinite(e.eta_s) ? Date.now() + 1000 * e.eta_s : null;
    if (totalFrames) header.setProgress(Math.min(1, e.frames / totalFrames));
    showFigures();
    redraw();
  }

  // Live first (buffered), then history, so no episode falls between the two.
  const buffer = [];
  let ready = false;
  let sub = null;
  if (!TERMINAL.has(run.status)) {
    sub = subscribe(`run:${id}`, {
      onMessage(m) {
        if (m.type !== 'episode' && m.type !== 'heldout') return;
        if (ready) (m.type === 'episode' ? append : appendHeldout)(m.data);
        else buffer.push(m);
      },
    });
    await openedOrTimeout(sub);
  }

  const [metrics, episodes] = await Promise.all([
    api.metrics(id, ['return', 'loss', 'epsilon', 'alpha', ...HELDOUT_KEYS], MAX_POINTS).catch(() => ({ series: {} })),
    allEpisodes(id, last ? last.episode : null).catch(() => []),
  ]);

  // Rates, returns, frames, wall times and stage starts from the episodes' own records.
  const rateCols = [[], [], [], []];
  for (const e of episodes) {
    const ep = e.episode ?? e.idx;
    const [s, c, t] = rates.push(e.outcome);
    rateCols[0].push(ep); rateCols[1].push(s); rateCols[2].push(c); rateCols[3].push(t);
    returns[0].push(ep);
    returns[1].push(Number.isFinite(e.return) ? e.return : null);
    noteEpisode(ep, e.frames, e.elapsed_s);
    noteStage(ep, e.stage);
    lastEp = Math.max(lastEp, ep);
  }
  data.ret = series(metrics, 'return');
  data.rates = thinTo(rateCols);
  data.loss = series(metrics, 'loss').map((c) => c.slice());
  data.explore = uPlot.join([series(metrics, 'epsilon'), series(metrics, 'alpha')]);
  data.heldout = uPlot.join(HELDOUT_KEYS.map((k) => series(metrics, k)));
  for (const k of Object.keys(data)) data[k] = data[k].map((c) => Array.from(c));
  if (episodes.length) last = { ...episodes[episodes.length - 1], ...(last || {}) };
  if (last && Number.isFinite(last.eta_s)) etaAt = Date.now() + 1000 * last.eta_s;
  ready = true;
  for (const m of buffer) (m.type === 'episode' ? append : appendHeldout)(m.data);
  showFigures();
  redraw();

  const ticker = setInterval(showFigures, 1000);  // the ETA counts down between episodes
  return {
    onRun(r) {
      run = r;
      if (r.summary && r.summary.episode !== undefined && (!last || r.summary.episode >= last.episode)) last = { ...last, ...r.summary };
      showFigures();
    },
    destroy() {
      clearInterval(ticker);
      stopPrefs();
      link.destroy();
      if (sub) sub.close();
      for (const p of Object.values(plots)) p.destroy();
    },
  };
}
