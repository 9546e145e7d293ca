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
import { makePlot, stageMarksPlugin } from '../plots.js';
import { plotPrefsFrom, onPlotPrefs, prefsToolbar, prefsParams, X_LABELS } from '../plot_prefs.js';
import { linkedView } from '../view_state.js';
import { num, pct, int, duration, TERMINAL } from '../format.js';
import {
  MAX_POINTS, HELDOUT_KEYS, trainSeries, stagesOn, drawSeries, smoothedReturnNow, addEpisode, addHeldout, addHistory,
} from './train_series.js';

function figuresPanel(container, windowSize) {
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
  return figs;
}

// Live episodes never reset a zoomed or panned plot; "follow latest" slides its window instead.
function plotToolbar(container) {
  const followBox = h('input', { type: 'checkbox', 'data-testid': 'follow-latest' });
  const fullBtn = h('button', { type: 'button', class: 'small', 'data-testid': 'full-range' }, 'Full range');
  container.append(h('div', { class: 'toolbar' },
    h('label', { class: 'small' }, followBox, ' follow latest'), fullBtn, prefsToolbar()),
    h('p', { class: 'muted small' }, 'drag to zoom (a box zooms y too) · Shift-drag to pan · Ctrl-wheel to zoom · double-click for the full range'));
  const grid = h('div', { class: 'plots' });
  container.appendChild(grid);
  return { followBox, fullBtn, grid };
}

// The cards, made again when the x axis or the loss scale changes (their axes change).
function buildPlots(tr) {
  const { plots, prefs, windowSize, link } = tr;
  const { grid, followBox } = tr.ui;
  for (const p of Object.values(plots)) p.destroy();
  const common = {
    xLabel: X_LABELS[prefs.xAxis], xInteger: prefs.xAxis !== 'wall', syncKey: `train-${tr.id}`,
    plugins: [stageMarksPlugin(() => stagesOn(tr.series, tr.prefs.xAxis))], follow: () => followBox.checked, link,
  };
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

function showFigures(tr) {
  const { last, run, totalFrames, ui: { figs } } = tr;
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
  figs.ret.textContent = num(smoothedReturnNow(tr.series, tr.prefs.smoothing), 2);
  const live = !TERMINAL.has(run.status);
  figs.eta.textContent = live && tr.etaAt ? duration(Math.max(0, (tr.etaAt - Date.now()) / 1000)) : live ? '–' : 'done';
}

function onEpisode(tr, e) {
  if (!addEpisode(tr.series, e)) return;
  tr.last = e;
  tr.etaAt = Number.isFinite(e.eta_s) ? Date.now() + 1000 * e.eta_s : null;
  if (tr.totalFrames) tr.header.setProgress(Math.min(1, e.frames / tr.totalFrames));
  showFigures(tr);
  tr.redraw();
}

function onTrainEvent(tr, m) {
  if (m.type === 'episode') onEpisode(tr, m.data);
  else if (addHeldout(tr.series, m.data)) tr.redraw();
}

// Live first (buffered until the history is in), so no episode falls between the two.
async function subscribeLive(tr) {
  const sub = subscribe(`run:${tr.id}`, {
    onMessage(m) {
      if (m.type !== 'episode' && m.type !== 'heldout') return;
      if (tr.ready) onTrainEvent(tr, m);
      else tr.buffer.push(m);
    },
  });
  await openedOrTimeout(sub);
  return sub;
}

async function loadHistory(tr) {
  const [metrics, episodes] = await Promise.all([
    api.metrics(tr.id, ['return', 'loss', 'epsilon', 'alpha', ...HELDOUT_KEYS], MAX_POINTS).catch(() => ({ series: {} })),
    allEpisodes(tr.id, tr.last ? tr.last.episode : null).catch(() => []),
  ]);
  addHistory(tr.series, metrics, episodes);
  if (episodes.length) tr.last = { ...episodes[episodes.length - 1], ...(tr.last || {}) };
  if (tr.last && Number.isFinite(tr.last.eta_s)) tr.etaAt = Date.now() + 1000 * tr.last.eta_s;
  tr.ready = true;
  for (const m of tr.buffer) onTrainEvent(tr, m);
  showFigures(tr);
  tr.redraw();
}

export async function mountTrainRun(container, run, header, query = new URLSearchParams()) {
  const windowSize = run.config && Number.isInteger(run.config.curriculum_window) ? run.config.curriculum_window : 100;
  const tr = {
    id: run.id, run, header, windowSize, totalFrames: (run.config && run.config.frames) || 0,
    prefs: plotPrefsFrom(query), link: linkedView(query), series: trainSeries(windowSize), plots: {},
    last: run.summary && run.summary.episode !== undefined ? run.summary : null, etaAt: null,
    ready: false, buffer: [],
  };
  tr.link.provide(() => prefsParams(tr.prefs));
  tr.ui = { figs: figuresPanel(container, windowSize), ...plotToolbar(container) };
  buildPlots(tr);
  tr.ui.fullBtn.addEventListener('click', () => { for (const p of Object.values(tr.plots)) p.resetView(); });
  tr.redraw = rafThrottle(() => drawSeries(tr.series, tr.plots, tr.prefs));
  const stopPrefs = onPlotPrefs((next, change) => {
    tr.prefs = next;
    if ('xAxis' in change || 'logY' in change) buildPlots(tr);
    tr.redraw();
    tr.link.changed();  // the address follows the settings (prefsParams above)
  });

  const sub = TERMINAL.has(run.status) ? null : await subscribeLive(tr);
  await loadHistory(tr);

  const ticker = setInterval(() => showFigures(tr), 1000);  // the ETA counts down between episodes
  return {
    onRun(r) {
      tr.run = r;
      if (r.summary && r.summary.episode !== undefined && (!tr.last || r.summary.episode >= tr.last.episode)) tr.last = { ...tr.last, ...r.summary };
      showFigures(tr);
    },
    destroy() {
      clearInterval(ticker);
      stopPrefs();
      tr.link.destroy();
      if (sub) sub.close();
      for (const p of Object.values(tr.plots)) p.destroy();
    },
  };
}
