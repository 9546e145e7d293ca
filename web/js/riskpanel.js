// The arena beside the risk plots, shared by the live flight view and the replay: RTV and
// alpha over time (uPlot), the current return distribution (quantiles of every action at the
// RTV taus, chosen action highlighted, CVaR-alpha part shaded) and the CVaR value per action.
// The arena downloads as an SVG drawing; with a `link` the plots keep their view in the address.
import { h } from './dom.js';
import { Arena } from './arena.js';
import { makePlot, markerPlugin, cvarShadePlugin, AXIS, axisSize, themed } from './plots.js';
import { downloadSvg, fileName } from './svg_export.js';
import { num, sig, actionLabel, rampCss } from './format.js';

const N_ACTIONS = 12;

// quantiles come flat (12 x n row-major, the flight contract) or nested per action (decide).
function quantileRows(frame) {
  const qs = frame.quantiles;
  const taus = frame.taus || [];
  if (!Array.isArray(qs) || !taus.length) return null;
  if (Array.isArray(qs[0])) return qs;
  const n = taus.length;
  const rows = [];
  for (let a = 0; a * n < qs.length; a++) rows.push(qs.slice(a * n, (a + 1) * n));
  return rows;
}

// The arena's card: canvas, SVG button, trail colour choice with its scale, the readout.
function arenaCard(title) {
  const canvas = h('canvas', { class: 'arena', 'data-testid': 'arena' });
  const colorSelect = h('select', { 'aria-label': 'trail colour' },
    h('option', { value: 'rtv' }, 'RTV'), h('option', { value: 'alpha' }, 'alpha'));
  const lo = h('span', {}, '0');
  const hi = h('span', {}, '1');
  const readout = h('div', { class: 'readout', 'data-testid': 'readout' }, '–');
  // Over the map's corner (its margin), so the button moves nothing else on the page.
  const svgButton = h('button', { type: 'button', class: 'small plot-svg arena-svg', 'data-testid': 'svg-arena', title: 'Download the arena and the trajectory as an SVG drawing' }, 'SVG');
  const box = h('div', { class: 'arena-box' }, canvas, svgButton,
    h('div', { class: 'arena-legend' }, 'trail coloured by', colorSelect, lo,
      h('span', { style: { display: 'inline-block', width: '120px', height: '10px', background: rampCss(), borderRadius: '3px' } }),
      hi),
    readout);
  return { box, canvas, colorSelect, lo, hi, readout, svgButton };
}

// The card's controls on its arena; returns what redraws the colour scale's ends.
function wireArenaCard({ colorSelect, lo, hi, svgButton }, arena, title) {
  svgButton.addEventListener('click', () => downloadSvg(fileName(title, 'svg'), arena.toSvg(title)));
  const updateLegend = () => {
    const [a, b] = arena.range[arena.colorBy];
    // Three significant digits: RTV values are often around 1e-3.
    lo.textContent = sig(a, 3);
    hi.textContent = sig(b, 3);
  };
  colorSelect.addEventListener('change', () => {
    arena.colorBy = colorSelect.value;
    updateLegend();
    arena.requestDraw();
  });
  return updateLegend;
}

// A click on the time plot seeks to the time under the cursor.
function seekPlugin(onSeek) {
  return {
    hooks: {
      ready: [(u) => {
        u.over.addEventListener('click', () => {
          const idx = u.cursor.idx;
          if (idx !== null && idx !== undefined) onSeek(u.data[0][idx]);
        });
      }],
    },
  };
}

// RTV and alpha share one time axis: RTV on the left scale, alpha on the right one.
function timePlot(side, { timeLabel, syncKey, link, onSeek, markerAt }) {
  return makePlot(side, {
    title: 'RTV (intrinsic uncertainty) and CVaR alpha', height: 170, xLabel: timeLabel, syncKey, testId: 'risk-time', link,
    scales: { rtv: { auto: true }, alpha: { range: [0, 1.05] } },
    axes: [
      { ...AXIS, label: timeLabel, labelSize: 18 },
      { ...AXIS, scale: 'rtv', label: 'RTV', labelSize: 16, size: axisSize, stroke: themed('#a0457e') },
      { ...AXIS, scale: 'alpha', label: 'alpha', labelSize: 16, side: 1, size: axisSize, grid: { show: false }, stroke: themed('#0b4f8a') },
    ],
    series: [
      { label: 'RTV', scale: 'rtv', stroke: '#CC79A7', width: 1.8 },
      { label: 'alpha', scale: 'alpha', stroke: '#0072B2', width: 1.8 },
    ],
    plugins: [markerPlugin(markerAt), ...(onSeek ? [seekPlugin(onSeek)] : [])],
  });
}

// The return distribution per action, the chosen one drawn in orange (dist.chosen), the
// CVaR-alpha part shaded (dist.alpha); the CVaR value of every action in a table beside it.
function distributionPlot(side, link, dist) {
  const series = [];
  for (let a = 0; a < N_ACTIONS; a++) {
    series.push({
      label: actionLabel(a),
      stroke: (u, si) => (si - 1 === dist.chosen ? '#D55E00' : 'rgba(80, 92, 108, 0.40)'),
      width: 1.2,
      points: { show: false },
    });
  }
  const plot = makePlot(side, {
    title: 'Return distribution per action at the RTV levels τ = i/16, i = 1…8 (its lower half)', height: 170,
    xLabel: 'τ (quantile level, 0 to 0.5 drawn)', testId: 'dist', link,
    legend: false, series, plugins: [cvarShadePlugin(() => dist.alpha)],
    scales: { x: { time: false, range: (u, min, max) => [0, Math.max(0.05, max * 1.04)] } },
  });
  const actionsBody = h('tbody');
  // The CVaR value of every action beside the quantiles, so the choice can be read off.
  plot.el.appendChild(h('div', { class: 'row', style: { alignItems: 'flex-start' } },
    h('table', { class: 'actions-table' },
      h('thead', {}, h('tr', {}, h('th', {}, 'action'), h('th', {}, 'CVaR'), h('th', {}, 'action'), h('th', {}, 'CVaR'))),
      actionsBody),
    h('div', { class: 'small muted', style: { maxWidth: '16rem' } },
      'Orange: the chosen action (highest CVaR). Shaded: τ ≤ α, the part of the distribution CVaR-α averages; with α above 0.5 it also averages levels beyond the plot.')));
  plot.el.classList.add('hidden');
  return { plot, actionsBody };
}

// The CVaR table's rows: actions 0-5 beside 6-11.
function actionRows(q, chosen) {
  const rows = [];
  for (let a = 0; a < 6; a++) {
    const b = a + 6;
    // Only the chosen action's two cells are marked, not the other action sharing its row.
    const mark = (x) => (x === chosen ? 'chosen-cell' : '');
    rows.push(h('tr', {},
      h('td', { class: mark(a) }, actionLabel(a)), h('td', { class: `num ${mark(a)}` }, num(q[a], 3)),
      h('td', { class: mark(b) }, actionLabel(b)), h('td', { class: `num ${mark(b)}` }, num(q[b], 3))));
  }
  return rows;
}

function showDistribution({ plot, actionsBody }, dist, frame) {
  const rows = quantileRows(frame);
  plot.el.classList.toggle('hidden', !rows);
  if (!rows) return;
  dist.chosen = Number.isInteger(frame.action) ? frame.action : -1;
  dist.alpha = Number(frame.alpha);
  for (let a = 0; a < plot.u.series.length - 1; a++) plot.u.series[a + 1].width = a === dist.chosen ? 3.2 : 1.2;
  const data = [frame.taus.slice()];
  for (let a = 0; a < N_ACTIONS; a++) data.push(rows[a] ? rows[a].slice() : frame.taus.map(() => null));
  plot.setData(data);
  actionsBody.replaceChildren(...actionRows(frame.q || [], dist.chosen));
}

// One line under the arena: time, position, action, alpha, RTV, the link and the decision time.
function readoutText(frame, extra) {
  const link = frame.link
    ? ` · link ${frame.link.connected ? 'up' : 'DOWN'} ${num(100 * (frame.link.quality ?? NaN), 0)}%` +
      (frame.link.battery_v > 0 ? ` · battery ${num(frame.link.battery_v, 2)} V` : '')
    : '';
  const decide = Number.isFinite(frame.decide_ms) ? ` · decision ${num(frame.decide_ms, 1)} ms` : '';
  return `t ${num(frame.t, 1)} · x ${num(frame.x, 2)} m · y ${num(frame.y, 2)} m · ` +
    `action ${actionLabel(frame.action)} · α ${num(frame.alpha, 2)} · RTV ${sig(frame.rtv, 3)}${link}${decide}${extra}`;
}

export function createRiskPanel(parent, { syncKey = 'risk', onSeek = null, timeLabel = 't (s)', title = 'Arena', link = null } = {}) {
  // What the plots' draw hooks read: the time marker, the shaded alpha, the chosen action.
  const marks = { t: null };
  const dist = { alpha: NaN, chosen: -1 };
  const card = arenaCard(title);
  const side = h('div', { class: 'side-plots' });
  parent.appendChild(h('div', { class: 'arena-layout' }, card.box, side));
  const arena = new Arena(card.canvas);
  const updateLegend = wireArenaCard(card, arena, title);
  const time = timePlot(side, { timeLabel, syncKey, link, onSeek, markerAt: () => marks.t });
  const distribution = distributionPlot(side, link, dist);

  return {
    arena,
    setWorld(world, goalRadius) {
      if (goalRadius) arena.goalRadius = goalRadius;
      arena.setWorld(world);
    },
    // Whole series (t, rtv, alpha) for the time plots; the trail follows the same points.
    setSeries(t, rtv, alpha, points) {
      time.setData([t, rtv, alpha]);
      let max = 0;
      for (const v of rtv) if (Number.isFinite(v) && v > max) max = v;
      arena.range.rtv = [0, max || 1];
      updateLegend();
      if (points) arena.setTrail(points);
    },
    // The current frame: drone, lasers, distribution, readout, time marker.
    showFrame(frame, extra = '') {
      if (!frame) return;
      arena.setDrone({ x: frame.x, y: frame.y, vx: frame.vx, vy: frame.vy, lasers: frame.lasers });
      showDistribution(distribution, dist, frame);
      marks.t = frame.t;
      time.redraw();
      card.readout.textContent = readoutText(frame, extra);
    },
    setTrailEnd(i) {
      arena.trailEnd = i;
      arena.requestDraw();
    },
    destroy() {
      arena.destroy();
      time.destroy();
      distribution.plot.destroy();
    },
  };
}
