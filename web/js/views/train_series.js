// A training run's series as the page keeps them: per episode, as stored (data[k][0] holds
// episodes; the smoothed columns are made at draw time), every episode's return, frames and
// wall time for the other x axes, curriculum stage starts and the rolling outcome rates.
// Filled from the history (decimated metrics + every episode's record) and then live events.
import { uPlot } from '../plots.js';
import { emaSmooth } from '../plot_prefs.js';

export const MAX_POINTS = 1500;      // per series from the server
const MAX_LIVE_POINTS = 6000; // past this, older points are thinned in the browser
export const HELDOUT_KEYS = ['heldout_success_n6', 'heldout_success_n12', 'heldout_collision_n6', 'heldout_collision_n12'];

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

export function trainSeries(windowSize) {
  return {
    data: {},
    returns: [[], []],  // every episode's return (complete, unlike the decimated metrics)
    frameOf: new Map(),
    wallOf: new Map(),
    stageMarks: [],
    rates: new Rates(windowSize),
    lastEp: 0,
  };
}

// Each episode's frames and wall time, for the x axes other than the episode.
function noteEpisode(ts, ep, frames, elapsed) {
  if (Number.isFinite(frames)) ts.frameOf.set(ep, frames);
  if (Number.isFinite(elapsed)) ts.wallOf.set(ep, elapsed / 60);
}

function noteStage(ts, ep, stage) {
  const marks = ts.stageMarks;
  const cur = marks.length ? marks[marks.length - 1].stage : 1;
  if (Number.isFinite(stage) && stage > cur) marks.push({ x: ep, stage, label: `stage ${stage}` });
}

const xOf = (ts, xAxis, ep) => (xAxis === 'frames' ? ts.frameOf.get(ep) : xAxis === 'wall' ? ts.wallOf.get(ep) : ep);

// The stage starts on the chosen x axis (those without a mapping left out).
export function stagesOn(ts, xAxis) {
  return ts.stageMarks.map((m) => ({ ...m, x: xOf(ts, xAxis, m.x) })).filter((m) => Number.isFinite(m.x));
}

// The columns a plot shows: x mapped to the chosen axis (rows without a mapping dropped), the
// smoothed series computed over what is drawn, non-positive losses left out of a log scale.
function plotColumns(ts, k, prefs) {
  const { data, returns } = ts;
  let cols = data[k];
  if (k === 'ret') {
    const smooth = emaSmooth(returns[1], prefs.smoothing);
    cols = uPlot.join([[cols[0], cols[1]], thinTo([returns[0], smooth])]).map((c) => Array.from(c));
  } else if (k === 'loss') {
    const y = prefs.logY ? cols[1].map((v) => (v > 0 ? v : null)) : cols[1];
    cols = [cols[0], y, emaSmooth(y, prefs.smoothing)];
  }
  if (prefs.xAxis === 'episode') return cols;
  const x = cols[0].map((ep) => xOf(ts, prefs.xAxis, ep));
  return cols.map((c, j) => (j === 0 ? x : c).filter((_, i) => Number.isFinite(x[i])));
}

// Every plot's data, thinned past MAX_LIVE_POINTS first; plots without history yet wait.
export function drawSeries(ts, plots, prefs) {
  for (const k of Object.keys(plots)) {
    if (!ts.data[k]) continue;  // history not loaded yet
    ts.data[k] = compact(ts.data[k]);
    plots[k].setData(plotColumns(ts, k, prefs));
  }
}

// The smoothed return at the newest episode (over the last 2000, as the figure shows it).
export function smoothedReturnNow(ts, smoothing) {
  const s = emaSmooth(ts.returns[1].slice(-2000), smoothing);
  return s.length ? s[s.length - 1] : null;
}

// One live episode event; false when it is not new.
export function addEpisode(ts, e) {
  if (!Number.isInteger(e.episode) || e.episode <= ts.lastEp) return false;
  const { data, returns } = ts;
  ts.lastEp = e.episode;
  const [s, c, t] = ts.rates.push(e.outcome);
  returns[0].push(e.episode);
  returns[1].push(Number.isFinite(e.return) ? e.return : null);
  noteEpisode(ts, e.episode, e.frames, e.elapsed_s);
  const push = (k, ...vals) => { data[k][0].push(e.episode); vals.forEach((v, i) => data[k][i + 1].push(v ?? null)); };
  push('ret', e.return);
  push('rates', s, c, t);
  push('loss', e.loss);
  push('explore', e.epsilon, e.alpha);
  noteStage(ts, e.episode, e.stage);
  return true;
}

// One live held-out check: a point per series at the episode after which it ran; false when
// it is not new.
export function addHeldout(ts, e) {
  if (!Number.isInteger(e.episode) || !ts.data.heldout) return false;
  const cols = ts.data.heldout;
  if (cols[0].length && cols[0][cols[0].length - 1] >= e.episode) return false;
  noteEpisode(ts, e.episode, e.frames, undefined);
  cols[0].push(e.episode);
  HELDOUT_KEYS.forEach((k, i) => cols[i + 1].push(e[k.slice('heldout_'.length)] ?? null));
  return true;
}

// The history: rates, returns, frames, wall times and stage starts from the episodes' own
// records; the other series from the decimated metrics.
export function addHistory(ts, metrics, episodes) {
  const { data, returns } = ts;
  const rateCols = [[], [], [], []];
  for (const e of episodes) {
    const ep = e.episode ?? e.idx;
    const [s, c, t] = ts.rates.push(e.outcome);
    rateCols[0].push(ep); rateCols[1].push(s); rateCols[2].push(c); rateCols[3].push(t);
    returns[0].push(ep);
    returns[1].push(Number.isFinite(e.return) ? e.return : null);
    noteEpisode(ts, ep, e.frames, e.elapsed_s);
    noteStage(ts, ep, e.stage);
    ts.lastEp = Math.max(ts.lastEp, ep);
  }
  data.ret = series(metrics, 'return');
  data.rates = thinTo(rateCols);
  data.loss = series(metrics, 'loss').map((c) => c.slice());
  data.explore = uPlot.join([series(metrics, 'epsilon'), series(metrics, 'alpha')]);
  data.heldout = uPlot.join(HELDOUT_KEYS.map((k) => series(metrics, k)));
  for (const k of Object.keys(data)) data[k] = data[k].map((c) => Array.from(c));
}
