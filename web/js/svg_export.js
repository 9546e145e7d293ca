// Vector drawings of what a plot shows, for papers and slides: an SVG document built from the
// uPlot instance's own data, scales, axes and series, so the file matches the screen (the x and
// y window the reader left, a log scale, hidden series left out). Coordinates are CSS pixels of
// the drawn plot; inside the plot area they are exactly uPlot's valToPos(). The arena has its
// own serializer (arena.js) on the helpers below.
import { cssColor } from './theme.js';

// Text and attribute values as XML: a run name can hold any character.
export function esc(value) {
  return String(value).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&apos;' }[c]));
}

// Two decimals of a pixel are finer than any screen or printer needs.
export const px2 = (v) => String(Math.round(v * 100) / 100);

// One element's markup. Attributes that are null, undefined or false are left out; numbers are
// rounded to px2; `children` are markup already (use text() for words).
export function el(tag, attrs = {}, ...children) {
  const a = Object.entries(attrs)
    .filter(([, v]) => v !== null && v !== undefined && v !== false)
    .map(([k, v]) => ` ${k}="${esc(typeof v === 'number' ? px2(v) : v)}"`).join('');
  const inner = children.flat().filter(Boolean).join('');
  return inner ? `<${tag}${a}>${inner}</${tag}>` : `<${tag}${a}/>`;
}

export function text(words, attrs = {}) {
  return el('text', attrs, esc(words));
}

// A whole document: the XML declaration, the root with its namespace, a <title>.
export function svgDocument(width, height, title, body, attrs = {}) {
  return '<?xml version="1.0" encoding="UTF-8"?>\n' + el('svg', {
    xmlns: 'http://www.w3.org/2000/svg', width, height, viewBox: `0 0 ${px2(width)} ${px2(height)}`,
    'font-family': 'system-ui, -apple-system, Segoe UI, Roboto, sans-serif', ...attrs,
  }, el('title', {}, esc(title)), body) + '\n';
}

// A file name from a title: "Loss (quantile Huber)" -> "Loss-quantile-Huber.svg".
export function fileName(title, ext) {
  return `${String(title).replace(/[^\w.-]+/g, '-').replace(/^-+|-+$/g, '') || 'plot'}.${ext}`;
}

export function downloadSvg(name, svg) {
  const url = URL.createObjectURL(new Blob([svg], { type: 'image/svg+xml' }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  a.style.display = 'none';
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);  // the download has started by then
}

// A value that uPlot may have turned into a function of (u, index) (strokes, sizes, show).
const resolve = (v, u, i) => (typeof v === 'function' ? v(u, i) : v);

// The plot area in CSS pixels (uPlot's bbox is in canvas pixels).
function plotBox(u) {
  const dpr = devicePixelRatio || 1;
  return { left: u.bbox.left / dpr, top: u.bbox.top / dpr, width: u.bbox.width / dpr, height: u.bbox.height / dpr };
}

// One axis: grid lines, ticks, tick labels (the ones uPlot chose and drew: its splits and
// formatted values of the last draw) and the axis label, in the coordinates of the whole canvas.
function axisSvg(u, axis, i, box) {
  if (axis.show === false || axis._show === false) return '';
  const scale = u.scales[axis.scale];
  if (!scale || scale.min === null || scale.max === null) return '';
  const side = axis.side;
  const horizontal = side % 2 === 0;
  const colour = resolve(axis.stroke, u, i) || cssColor('--plot-axis');
  const splits = axis._splits || [];
  const at = scale.distr === 2 ? splits.map((k) => u.data[0][k]) : splits;
  const values = axis._values || [];
  const dim = horizontal ? box.width : box.height;
  const tickSize = axis.ticks && axis.ticks.show !== false ? (axis.ticks.size ?? 10) : 0;
  const gap = axis.gap ?? 5;
  // Where the axis meets the plot: uPlot's own position when it has one.
  const base = Number.isFinite(axis._pos) ? axis._pos
    : side === 0 ? box.top : side === 1 ? box.left + box.width : side === 2 ? box.top + box.height : box.left;
  const out = side === 0 || side === 3 ? -1 : 1;  // away from the plot
  const grid = [];
  const ticks = [];
  const labels = [];
  at.forEach((v, k) => {
    if (v === null || v === undefined) return;
    const p = u.valToPos(v, axis.scale);
    if (!Number.isFinite(p) || p < -0.5 || p > dim + 0.5) return;
    const along = horizontal ? box.left + p : box.top + p;
    if (axis.grid && axis.grid.show !== false) {
      grid.push(horizontal ? `M${px2(along)},${px2(box.top)}V${px2(box.top + box.height)}` : `M${px2(box.left)},${px2(along)}H${px2(box.left + box.width)}`);
    }
    if (tickSize) ticks.push(horizontal ? `M${px2(along)},${px2(base)}v${px2(out * tickSize)}` : `M${px2(base)},${px2(along)}h${px2(out * tickSize)}`);
    const label = values[k];
    if (label === null || label === undefined || label === '') return;
    const off = base + out * (tickSize + gap);
    labels.push(horizontal
      ? text(label, { x: along, y: side === 2 ? off + 10 : off, 'text-anchor': 'middle' })
      : text(label, { x: off, y: along + 4, 'text-anchor': side === 3 ? 'end' : 'start' }));
  });
  const parts = [];
  if (grid.length) {
    parts.push(el('path', { class: 'grid', d: grid.join(''), fill: 'none', stroke: resolve(axis.grid.stroke, u, i) || cssColor('--plot-grid'), 'stroke-width': axis.grid.width || 1 }));
  }
  if (ticks.length) parts.push(el('path', { class: 'ticks', d: ticks.join(''), fill: 'none', stroke: resolve(axis.ticks.stroke, u, i) || colour, 'stroke-width': axis.ticks.width || 1 }));
  parts.push(el('g', { class: 'tick-labels', fill: colour, 'font-size': 11 }, labels));
  const name = typeof axis.label === 'function' ? axis.label(u, i) : axis.label;
  if (name) {
    const lpos = Number.isFinite(axis._lpos) ? axis._lpos : base + out * ((axis._size || 40) - 4);
    const mid = horizontal ? box.left + box.width / 2 : box.top + box.height / 2;
    const attrs = { class: 'axis-label', fill: colour, 'font-size': 12, 'font-weight': 600, 'text-anchor': 'middle' };
    // uPlot writes a vertical axis' label along the axis, its foot towards the plot.
    parts.push(horizontal
      ? text(name, { ...attrs, x: mid, y: side === 2 ? lpos + 12 : lpos })
      : text(name, { ...attrs, transform: `translate(${px2(lpos)},${px2(mid)}) rotate(${side === 3 ? -90 : 90})` }));
  }
  return el('g', { class: 'axis', 'data-axis': String(i), 'data-scale': axis.scale }, parts);
}

// One series' line as a path in plot-area coordinates: its points inside the x window, broken
// where a value is missing (uPlot leaves those gaps too) or not positive on a log scale.
// Only absolute M and L commands with "x,y" pairs, so the point count is the pair count.
function seriesLine(u, i) {
  const s = u.series[i];
  const xs = u.data[0];
  const ys = u.data[i] || [];
  const sx = u.scales.x;
  const sy = u.scales[s.scale];
  const log = sy && sy.distr === 3;
  const pts = [];
  let d = '';
  let pen = false;
  for (let k = 0; k < xs.length; k++) {
    const x = xs[k];
    const y = ys[k];
    const valid = Number.isFinite(x) && Number.isFinite(y) && !(log && y <= 0);
    if (!valid || x < sx.min || x > sx.max) { pen = false; continue; }
    const px = u.valToPos(x, 'x');
    const py = u.valToPos(y, s.scale);
    d += `${pen ? 'L' : 'M'}${px2(px)},${px2(py)}`;
    pen = true;
    pts.push([px, py]);
  }
  return { d, pts };
}

// Dots as zero-length round-capped segments: one path per series, however many points.
const dotsPath = (pts) => pts.map(([x, y]) => `M${px2(x)},${px2(y)}h0`).join('');

// The plot as an SVG document: title, axes, the shown series, what the plugins draw (extras:
// functions of (u) returning plot-area markup) and a legend of the shown series' names in their
// colours. Colours are the current theme's.
export function plotSvg(u, title, extras = []) {
  const box = plotBox(u);
  const head = 30;
  const fg = cssColor('--fg') || '#1b2430';
  const bg = cssColor('--panel') || '#ffffff';
  const width = u.width;
  const shown = u.series.map((s, i) => ({ s, i })).filter(({ s, i }) => i > 0 && s.show);

  const lines = shown.map(({ s, i }) => {
    const colour = resolve(s.stroke, u, i) || fg;
    const { d, pts } = seriesLine(u, i);
    const common = { 'data-series': String(s.label), 'data-index': String(i), 'data-points': String(pts.length), fill: 'none', 'stroke-linejoin': 'round', opacity: s.alpha < 1 ? s.alpha : null };
    const lineWidth = s.width ?? 1;
    // uPlot shows a line's points when they are few enough (or always, if asked): so does the file.
    const showDots = s.points ? resolve(s.points.show, u, i) === true : false;
    const size = s.points ? resolve(s.points.size, u, i) || 5 : 5;
    const dotFill = (s.points && resolve(s.points.fill, u, i)) || colour;
    if (lineWidth <= 0) {
      // A series of points only (alpha per episode): the dots are its drawing.
      return el('path', { ...common, class: 'series dots', d: dotsPath(pts), stroke: dotFill, 'stroke-width': size, 'stroke-linecap': 'round' });
    }
    const ring = (s.points && resolve(s.points.stroke, u, i)) || colour;
    const ringWidth = (s.points && resolve(s.points.width, u, i)) || Math.max(1, size * 0.2);
    return el('path', { ...common, class: 'series', d, stroke: colour, 'stroke-width': lineWidth, 'stroke-dasharray': s.dash && s.dash.length ? s.dash.join(' ') : null })
      + (showDots && pts.length ? el('g', { class: 'dots', 'data-series': String(s.label), fill: dotFill, stroke: ring, 'stroke-width': ringWidth },
        pts.map(([x, y]) => el('circle', { cx: x, cy: y, r: (size - ringWidth) / 2 }))) : '');
  });

  // The legend flows in rows under the plot, as wide as the plot.
  const legend = [];
  let lx = 8;
  let ly = 0;
  for (const { s, i } of shown) {
    const label = String(s.label);
    const w = 22 + label.length * 6.6;
    if (lx > 8 && lx + w > width - 8) { lx = 8; ly += 18; }
    const colour = (s.width ?? 1) > 0 || !s.points ? resolve(s.stroke, u, i) : (resolve(s.points.fill, u, i) || resolve(s.stroke, u, i));
    legend.push(el('g', { class: 'legend-item', 'data-series': label },
      el('rect', { x: lx, y: ly + 2, width: 12, height: 10, rx: 2, fill: colour || fg }),
      text(label, { x: lx + 16, y: ly + 11, fill: fg })));
    lx += w;
  }
  const legendTop = head + u.height + 6;
  const height = legendTop + (legend.length ? ly + 20 : 0);

  const clip = el('clipPath', { id: 'plot-area' }, el('rect', { x: 0, y: 0, width: box.width, height: box.height }));
  const body = [
    el('defs', {}, clip),
    el('rect', { class: 'background', x: 0, y: 0, width, height, fill: bg }),
    text(title, { class: 'title', x: 8, y: 19, fill: fg, 'font-size': 14, 'font-weight': 600 }),
    el('g', { class: 'axes', transform: `translate(0,${head})` }, u.axes.map((a, i) => axisSvg(u, a, i, box))),
    el('g', { class: 'plot-area', transform: `translate(${px2(box.left)},${px2(head + box.top)})` },
      el('g', { 'clip-path': 'url(#plot-area)' }, extras.map((f) => f(u)), lines)),
    el('g', { class: 'legend', transform: `translate(0,${px2(legendTop)})`, 'font-size': 11 }, legend),
  ];
  return svgDocument(width, height, title, body, { 'data-x-min': String(u.scales.x.min), 'data-x-max': String(u.scales.x.max) });
}
