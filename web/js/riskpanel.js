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

export function createRiskPanel(parent, { syncKey = 'risk', onSeek = null, timeLabel = 't (s)', title = 'Arena', link = null } = {}) {
  let markerT = null;
  let alphaNow = NaN;
  let chosen = -1;

  const canvas = h('canvas', { class: 'arena', 'data-testid': 'arena' });
  const colorSelect = h('select', { 'aria-label': 'trail colour' },
    h('option', { value: 'rtv' }, 'RTV'), h('option', { value: 'alpha' }, 'alpha'));
  const lo = h('span', {}, '0');
  const hi = h('span', {}, '1');
  const readout = h('div', { class: 'readout', 'data-testid': 'readout' }, '–');
  // Over the map's corner (its margin), so the button moves nothing else on the page.
  const svgButton = h('button', { type: 'button', class: 'small plot-svg arena-svg', 'data-testid': 'svg-arena', title: 'Download the arena and the trajectory as an SVG drawing' }, 'SVG');
  const arenaBox = h('div', { class: 'arena-box' }, canvas, svgButton,
    h('div', { class: 'arena-legend' }, 'trail coloured by', colorSelect, lo,
      h('span', { style: { display: 'inline-block', width: '120px', height: '10px', background: rampCss(), borderRadius: '3px' } }),
      hi),
    readout);
  const side = h('div', { class: 'side-plots' });
  parent.appendChild(h('div', { class: 'arena-layout' }, arenaBox, side));

  const arena = new Arena(canvas);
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

  const marker = markerPlugin(() => markerT);
  const seekHook = onSeek ? [{
    hooks: {
      ready: [(u) => {
        u.over.addEventListener('click', () => {
          const idx = u.cursor.idx;
          if (idx !== null && idx !== undefined) onSeek(u.data[0][idx]);
        });
      }],
    },
  }] : [];
  // RTV and alpha share one time axis: RTV on the left scale, alpha on the right one.
  const timePlot = makePlot(side, {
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
    plugins: [marker, ...seekHook],
  });
  const distSeries = [];
  for (let a = 0; a < N_ACTIONS; a++) {
    distSeries.push({
      label: actionLabel(a),
      stroke: (u, si) => (si - 1 === chosen ? '#D55E00' : 'rgba(80, 92, 108, 0.40)'),
      width: 1.2,
      points: { show: false },
    });
  }
  const distPlot = makePlot(side, {
    title: 'Return distribution per action at the RTV levels τ = i/16, i = 1…8 (its lower half)', height: 170,
    xLabel: 'τ (quantile level, 0 to 0.5 drawn)', testId: 'dist', link,
    legend: false, series: distSeries, plugins: [cvarShadePlugin(() => alphaNow)],
    scales: { x: { time: false, range: (u, min, max) => [0, Math.max(0.05, max * 1.04)] } },
  });
  const actionsBody = h('tbody');
  const distBox = distPlot.el;
  // The CVaR value of every action beside the quantiles, so the choice can be read off.
  distBox.appendChild(h('div', { class: 'row', style: { alignItems: 'flex-start' } },
    h('table', { class: 'actions-table' },
      h('thead', {}, h('tr', {}, h('th', {}, 'action'), h('th', {}, 'CVaR'), h('th', {}, 'action'), h('th', {}, 'CVaR'))),
      actionsBody),
    h('div', { class: 'small muted', style: { maxWidth: '16rem' } },
      'Orange: the chosen action (highest CVaR). Shaded: τ ≤ α, the part of the distribution CVaR-α averages; with α above 0.5 it also averages levels beyond the plot.')));
  function showDistribution(frame) {
    const rows = quantileRows(frame);
    distBox.classList.toggle('hidden', !rows);
    if (!rows) return;
    chosen = Number.isInteger(frame.action) ? frame.action : -1;
    alphaNow = Number(frame.alpha);
    for (let a = 0; a < distPlot.u.series.length - 1; a++) distPlot.u.series[a + 1].width = a === chosen ? 3.2 : 1.2;
    const data = [frame.taus.slice()];
    for (let a = 0; a < N_ACTIONS; a++) data.push(rows[a] ? rows[a].slice() : frame.taus.map(() => null));
    distPlot.setData(data);
    const q = frame.q || [];
    const cells = [];
    for (let a = 0; a < 6; a++) {
      const b = a + 6;
      // Only the chosen action's two cells are marked, not the other action sharing its row.
      const mark = (x) => (x === chosen ? 'chosen-cell' : '');
      cells.push(h('tr', {},
        h('td', { class: mark(a) }, actionLabel(a)), h('td', { class: `num ${mark(a)}` }, num(q[a], 3)),
        h('td', { class: mark(b) }, actionLabel(b)), h('td', { class: `num ${mark(b)}` }, num(q[b], 3))));
    }
    actionsBody.replaceChildren(...cells);
  }
  distBox.classList.add('hidden');

  return {
    arena,
    setWorld(world, goalRadius) {
      if (goalRadius) arena.goalRadius = goalRadius;
      arena.setWorld(world);
    },
    // Whole series (t, rtv, alpha) for the time plots; the trail follows the same points.
    setSeries(t, rtv, alpha, points) {
      timePlot.setData([t, rtv, alpha]);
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
      showDistribution(frame);
      markerT = frame.t;
      timePlot.redraw();
      const link = frame.link
        ? ` · link ${frame.link.connected ? 'up' : 'DOWN'} ${num(100 * (frame.link.quality ?? NaN), 0)}%` +
          (frame.link.battery_v > 0 ? ` · battery ${num(frame.link.battery_v, 2)} V` : '')
        : '';
      const decide = Number.isFinite(frame.decide_ms) ? ` · decision ${num(frame.decide_ms, 1)} ms` : '';
      readout.textContent = `t ${num(frame.t, 1)} · x ${num(frame.x, 2)} m · y ${num(frame.y, 2)} m · ` +
        `action ${actionLabel(frame.action)} · α ${num(frame.alpha, 2)} · RTV ${sig(frame.rtv, 3)}${link}${decide}${extra}`;
    },
    setTrailEnd(i) {
      arena.trailEnd = i;
      arena.requestDraw();
    },
    destroy() {
      arena.destroy();
      timePlot.destroy();
      distPlot.destroy();
    },
  };
}
