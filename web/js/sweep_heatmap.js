// The heat map of a sweep's aggregate: two grid axes chosen by the reader (the second may be
// none), one square per pair of their values, coloured by the chosen metric's mean over seeds
// and labelled with it. An HTML table, so the numbers are text a reader can select and the
// page's theme reaches the frame; the fill comes from a sequential scale readable in both
// themes, the label in black or white, whichever stands out from its fill.
//
// heatGrid() is the pure part: with the two axes every aggregate cell has, a square is one
// cell (its interval in the tooltip); with fewer, a square is the mean of the cells' means over
// the axes not shown, each cell counting once.
import { h } from './dom.js';
import { parseColor, luminance } from './theme.js';
import { valueText, statText, statNumber } from './sweep_format.js';

// Viridis at five stops: light and dark ends are both distinct from either theme's card.
const SCALE = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];

export function scaleColor(t) {
  const x = Math.max(0, Math.min(1, Number.isFinite(t) ? t : 0)) * (SCALE.length - 1);
  const i = Math.min(SCALE.length - 2, Math.floor(x));
  const f = x - i;
  const c = SCALE[i].map((v, k) => Math.round(v + f * (SCALE[i + 1][k] - v)));
  return `rgb(${c[0]}, ${c[1]}, ${c[2]})`;
}

// The label colour for a fill: black on light fills, white on dark ones.
export function labelColor(fill) {
  const c = parseColor(fill);
  return c && luminance(c) > 0.2 ? '#000000' : '#ffffff';
}

// An eval row's key in the selects and the address: "ART-IQN@6".
export const rowKey = (r) => `${r.agent}@${r.n_obs}`;

// The cell's figure for `metric`: train cells have it directly, eval cells per (agent, n_obs).
export function cellStat(cell, metric, row) {
  if (cell.metrics) return cell.metrics[metric] || null;
  const r = (cell.rows || []).find((x) => rowKey(x) === row);
  return r ? r.metrics[metric] || null : null;
}

const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

// The values of an axis in grid order (else in the order the cells have them).
function axisValues(agg, grid, axis) {
  if (grid && Array.isArray(grid[axis])) return grid[axis];
  const out = [];
  for (const c of agg.cells) if (!out.some((v) => same(v, c.values[axis]))) out.push(c.values[axis]);
  return out;
}

// -> {xs, ys, squares: [[{value, n, cells, stat}]] by y then x}; ys is [undefined] without y.
// value: the mean of the matching cells' means (null when none has one); stat: the one cell's
// figure when exactly one cell matches.
export function heatGrid(agg, grid, { x, y, metric, row }) {
  const xs = axisValues(agg, grid, x);
  const ys = y ? axisValues(agg, grid, y) : [undefined];
  const squares = ys.map((yv) => xs.map((xv) => {
    const cells = agg.cells.filter((c) => same(c.values[x], xv) && (!y || same(c.values[y], yv)));
    const means = cells.map((c) => cellStat(c, metric, row)).filter((s) => s && s.mean !== null && s.mean !== undefined).map((s) => s.mean);
    return {
      value: means.length ? means.reduce((a, b) => a + b, 0) / means.length : null,
      n: means.length,
      cells,
      stat: cells.length === 1 ? cellStat(cells[0], metric, row) : null,
    };
  }));
  return { xs, ys, squares };
}

function select(testId, label, options, value) {
  const el = h('select', { 'data-testid': testId, 'aria-label': label },
    options.map(([v, text]) => h('option', { value: v }, text)));
  el.value = value;
  return el;
}

function squareTitle(sq, x, xv, y, yv, metric) {
  const where = `${x}=${valueText(xv)}` + (y ? ` ${y}=${valueText(yv)}` : '');
  if (sq.stat) return `${where}: ${metric} ${statText(sq.stat)} (n=${sq.stat.n})`;
  return `${where}: ${metric} ${sq.value === null ? '–' : statNumber(sq.value)}, the mean of ${sq.n} cell${sq.n === 1 ? '' : 's'}`;
}

function table(agg, grid, choice) {
  const { xs, ys, squares } = heatGrid(agg, grid, choice);
  const values = squares.flat().map((s) => s.value).filter((v) => v !== null);
  const lo = Math.min(...values), hi = Math.max(...values);
  const head = h('tr', {}, h('th', { class: 'corner' }, choice.y ? `${choice.y} \\ ${choice.x}` : choice.x),
    xs.map((xv) => h('th', { scope: 'col' }, valueText(xv))));
  const rows = ys.map((yv, j) => h('tr', {},
    h('th', { scope: 'row' }, choice.y ? valueText(yv) : choice.metric),
    xs.map((xv, i) => {
      const sq = squares[j][i];
      const fill = sq.value === null ? null : scaleColor(hi > lo ? (sq.value - lo) / (hi - lo) : 0.5);
      return h('td', {
        class: `heat-square${fill ? '' : ' empty'}`,
        'data-x': valueText(xv), 'data-y': choice.y ? valueText(yv) : '',
        'data-value': sq.value === null ? '' : String(sq.value),
        title: squareTitle(sq, choice.x, xv, choice.y, yv, choice.metric),
        style: fill ? { background: fill, color: labelColor(fill) } : null,
      }, sq.value === null ? '–' : statNumber(sq.value));
    })));
  const legend = values.length
    ? h('div', { class: 'heat-legend small muted' }, statNumber(lo),
      h('span', { class: 'heat-ramp', style: { background: `linear-gradient(90deg, ${[0, 0.25, 0.5, 0.75, 1].map(scaleColor).join(', ')})` } }),
      statNumber(hi))
    : null;
  const map = h('div', { class: 'table-wrap heat-wrap' }, h('table', { class: 'heatmap', 'data-testid': 'heatmap' }, h('thead', {}, head), h('tbody', {}, rows)));
  return legend ? [map, legend] : [map];
}

// The card: its selects and the map. choice {x, y, metric, row} is read from and written to
// `onChoice(choice)` (the view keeps it in the address). -> {el, update(sweep)}
export function heatmapCard(initial, onChoice) {
  const choice = { ...initial };
  const controls = h('div', { class: 'toolbar' });
  const body = h('div');
  const note = h('p', { class: 'small muted' });
  const el = h('section', { class: 'panel heat-card', 'data-testid': 'heat-card' },
    h('h2', {}, 'Heat map'), controls, body, note);
  let last = null;

  function draw() {
    const { aggregate: agg, grid } = last;
    body.replaceChildren(...table(agg, grid, choice));
    const covers = agg.axes.every((a) => a === choice.x || a === choice.y);
    note.textContent = (covers ? 'Each square is one cell of the table: its mean over seeds (the interval in its tooltip).'
      : 'Each square is the mean of the means of the cells with those values, over the axes not shown.') +
      ' Colours run from the lowest value shown to the highest.';
  }

  function wire(agg) {
    const axes = agg.axes;
    if (!axes.includes(choice.x)) choice.x = axes[0];
    if (choice.y && (!axes.includes(choice.y) || choice.y === choice.x)) choice.y = '';
    if (choice.y === undefined || choice.y === null) choice.y = axes.find((a) => a !== choice.x) || '';
    if (!agg.metrics.includes(choice.metric)) choice.metric = agg.metrics[0];  // metrics is never empty here
    const rowKeys = [];
    for (const c of agg.cells) for (const r of c.rows || []) if (!rowKeys.includes(rowKey(r))) rowKeys.push(rowKey(r));
    // ART-IQN at its first n_obs by default: the agent the lab is about.
    if (rowKeys.length && !rowKeys.includes(choice.row)) choice.row = rowKeys.find((k) => k.startsWith('ART-IQN@')) || rowKeys[0];
    const xSel = select('heat-x', 'x axis', axes.map((a) => [a, a]), choice.x);
    const ySel = select('heat-y', 'y axis', [['', '(none)'], ...axes.filter((a) => a !== choice.x).map((a) => [a, a])], choice.y);
    const mSel = select('heat-metric', 'metric', agg.metrics.map((m) => [m, m]), choice.metric);
    const rSel = rowKeys.length ? select('heat-row', 'agent and n_obs', rowKeys.map((k) => [k, k.replace('@', ' @ n_obs ')]), choice.row) : null;
    const changed = () => {
      choice.x = xSel.value;
      choice.y = ySel.value === choice.x ? '' : ySel.value;
      choice.metric = mSel.value;
      if (rSel) choice.row = rSel.value;
      onChoice({ ...choice });
      wire(agg);  // the y options leave out the new x
      draw();
    };
    for (const s of [xSel, ySel, mSel, rSel]) if (s) s.addEventListener('change', changed);
    const labelled = [['x', xSel], ['y', ySel], ['metric', mSel], ['row', rSel]].filter(([, s]) => s);
    controls.replaceChildren(...labelled.map(([text, s]) => h('label', { class: 'small' }, `${text} `, s)));
    controls.dataset.axes = axes.join(',');
  }

  return {
    el,
    update(sweep) {
      const agg = sweep.aggregate;
      // Nothing to map: a grid of seeds only, or an evaluation sweep before its first table.
      el.hidden = !agg || agg.axes.length === 0 || agg.cells.length === 0 || agg.metrics.length === 0;
      if (el.hidden) return;
      const fresh = !last || last.aggregate.axes.join() !== agg.axes.join() || last.aggregate.metrics.join() !== agg.metrics.join();
      last = sweep;
      // The selects stay as the reader left them while new figures come in.
      if (fresh) wire(agg);
      draw();
    },
  };
}
