// uPlot wrappers: sizing to the container, a points count for tests, and three small draw
// plugins (curriculum stage marks, a time marker, the CVaR-alpha shading). The axes, scales,
// legends and lines are all uPlot's own. Colours follow the page's theme (theme.js); a card
// downloads as PNG (the canvas) or SVG (svg_export.js); with a `link` (view_state.js) the
// reader's x zoom and hidden series go into the address.
import uPlot from '/node_modules/uplot/dist/uPlot.esm.js';
import { h } from './dom.js';
import { cssColor, ink, onThemeChange } from './theme.js';
import { plotSvg, downloadSvg, fileName, el, text, px2 } from './svg_export.js';

export { uPlot };

// Tick labels with as many decimals as the tick spacing needs (uPlot's default formatter keeps
// at most three, which turns a loss axis of 0.0002 steps into a column of zeros).
export function tickValues(u, splits) {
  const step = splits.length > 1 ? Math.abs(splits[1] - splits[0]) : 1;
  let decimals = 0;
  while (decimals < 8 && step > 0 && Math.abs(step * 10 ** decimals - Math.round(step * 10 ** decimals)) > 1e-6) decimals++;
  return splits.map((v) => (v === null || v === undefined ? '' : Math.abs(v) >= 1e5 ? v.toExponential(1) : v.toFixed(decimals)));
}

// Room for the widest tick label, so "0.0012" is not cut at the left edge.
export function axisSize(u, values) {
  const longest = values && values.length ? Math.max(...values.map((v) => String(v).length)) : 4;
  return Math.max(50, Math.ceil(longest * 7.5 + 28));  // + tick length, gap and padding
}

// Whole-number spacings for axes that count something (episodes, n_obs).
const INTEGER_INCRS = [1, 2, 5, 10, 20, 25, 50, 100, 200, 250, 500, 1000, 2000, 2500, 5000, 10000, 20000, 50000, 100000, 200000, 500000, 1e6];

// uPlot draws axes on its canvas, where CSS does not reach: the colours are read from the
// theme at every draw, so a change of the system theme shows at the next redraw.
export const AXIS = {
  stroke: () => cssColor('--plot-axis'),
  grid: { stroke: () => cssColor('--plot-grid'), width: 1 },
  ticks: { stroke: () => cssColor('--plot-tick'), width: 1 },
  values: tickValues,
};

// A series colour picked for a white card, readable on the current one (theme.js ink()).
export const themed = (c) => (typeof c === 'function' ? (u, i) => ink(c(u, i)) : c ? () => ink(c) : c);
function themedSeries(s) {
  const out = { ...s, stroke: themed(s.stroke) };
  const width = s.width ?? 1;
  if (s.points && s.points.fill) out.points = { ...s.points, fill: themed(s.points.fill) };
  // uPlot fills a line's dots white: the card's colour instead, so they are not bright holes.
  else if (width > 0) out.points = { ...(s.points || {}), fill: () => cssColor('--panel') };
  return out;
}

// The user's own view of a plot: drag a range (or a box, for y too) to zoom, Shift-drag to pan,
// Ctrl-wheel (or a pinch) to zoom x at the cursor, double-click to go back to the full range.
// Once the user has a view, live data never resets it; with follow() true its x window keeps
// its width and slides to the newest point. Toggled series stay toggled (uPlot keeps `show`).
function viewControls(state, follow) {
  const pan = { on: false, x0: 0, min: 0, max: 0 };
  return {
    drag: { x: true, y: true, uni: 40 },
    bind: {
      // Shift-drag pans instead of selecting a zoom range.
      mousedown: (u, targ, handler) => (e) => {
        if (!e.shiftKey) return handler(e);
        pan.on = true;
        pan.x0 = e.clientX;
        pan.min = u.scales.x.min;
        pan.max = u.scales.x.max;
        const move = (m) => {
          const dx = ((m.clientX - pan.x0) / u.over.clientWidth) * (pan.max - pan.min);
          state.user = true;
          u.setScale('x', { min: pan.min - dx, max: pan.max - dx });
        };
        const up = () => { pan.on = false; window.removeEventListener('mousemove', move); window.removeEventListener('mouseup', up); };
        window.addEventListener('mousemove', move);
        window.addEventListener('mouseup', up);
        e.preventDefault();
        return null;
      },
      dblclick: (u, targ, handler) => (e) => { state.user = false; return handler(e); },
    },
    follow,
  };
}

// The plot as drawn (axes, series, plugins' marks) on its card with its title and the shown
// series' names, as a PNG file named after the title.
function downloadPng(u, title) {
  const src = u.ctx.canvas;
  const dpr = devicePixelRatio || 1;
  const shown = u.series.slice(1).filter((s) => s.show);
  const head = Math.round(26 * dpr);
  const foot = Math.round(22 * dpr);
  const out = document.createElement('canvas');
  out.width = src.width;
  out.height = src.height + head + foot;
  const ctx = out.getContext('2d');
  const fg = cssColor('--fg');
  ctx.fillStyle = cssColor('--panel');
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.drawImage(src, 0, head);
  ctx.fillStyle = fg;
  ctx.font = `600 ${14 * dpr}px system-ui, sans-serif`;
  ctx.textBaseline = 'middle';
  ctx.fillText(title, 8 * dpr, head / 2);
  ctx.font = `${11 * dpr}px system-ui, sans-serif`;
  let x = 8 * dpr;
  for (const s of shown) {
    const label = String(s.label);
    const colour = typeof s.stroke === 'function' ? s.stroke(u, u.series.indexOf(s)) : s.stroke;
    ctx.fillStyle = colour || '#444';
    ctx.fillRect(x, head + src.height + foot / 2 - 4 * dpr, 10 * dpr, 8 * dpr);
    ctx.fillStyle = fg;
    ctx.fillText(label, x + 14 * dpr, head + src.height + foot / 2);
    x += (22 + label.length * 6.5) * dpr;
  }
  const a = h('a', { href: out.toDataURL('image/png'), download: fileName(title, 'png'), style: { display: 'none' } });
  document.body.appendChild(a);
  a.click();
  a.remove();
}

// The legend's series toggles are reachable by keyboard: Tab to one, Enter or Space toggles it
// as a click does (uPlot listens for clicks on the row's label cell only).
function legendKeys(u) {
  if (!u.root.querySelector('.u-legend')) return;
  u.root.querySelectorAll('.u-legend .u-series').forEach((row, i) => {
    if (i === 0) return;  // the x series is not a toggle
    row.tabIndex = 0;
    row.setAttribute('role', 'button');
    const sync = () => row.setAttribute('aria-pressed', String(!row.classList.contains('u-off')));
    sync();
    // uPlot marks a hidden series' row with the class u-off: follow the class itself, at once
    // (a timer after the click let a reader, or a test, see the old state for a moment).
    new MutationObserver(sync).observe(row, { attributes: true, attributeFilter: ['class'] });
    row.addEventListener('keydown', (e) => {
      if (e.key !== 'Enter' && e.key !== ' ') return;
      e.preventDefault();
      (row.querySelector('th') || row).click();  // uPlot's toggle listens on the label cell
    });
  });
}

// uPlot colours the legend's markers once, when it builds the legend: again after a theme change.
function restyleLegend(u) {
  const m = u.legend && u.legend.markers;
  if (!m || !u.root.querySelector('.u-legend')) return;
  u.root.querySelectorAll('.u-legend .u-series').forEach((row, i) => {
    const marker = row.querySelector('.u-marker');
    if (i === 0 || !marker) return;
    if (typeof m.stroke === 'function') marker.style.borderColor = m.stroke(u, i) || '';
    if (typeof m.fill === 'function') marker.style.background = m.fill(u, i) || '';
  });
}

// The hidden series of a plot, as indices (1 = the first after x).
const hiddenOf = (u) => new Set(u.series.map((s, i) => (i > 0 && !s.show ? i : 0)).filter(Boolean));

// The card around a plot: its title and the PNG / SVG buttons; uPlot draws into `box`.
function plotCard(parent, id, title) {
  const png = h('button', { type: 'button', class: 'small plot-png', title: 'Download this plot as a PNG image', 'data-testid': `png-${id}` }, 'PNG');
  const svg = h('button', { type: 'button', class: 'small plot-svg', title: 'Download this plot as an SVG drawing (vector: axes, shown series, legend)', 'data-testid': `svg-${id}` }, 'SVG');
  const box = h('div', { class: 'plot', 'data-plot': id, 'data-points': '0', 'data-view': 'full' },
    h('div', { class: 'plot-head' }, title ? h('h3', {}, title) : h('span'), png, svg));
  parent.appendChild(box);
  return { box, png, svg };
}

// The card's view state for the address and the tests: the reader's own window or the full range.
function showView(plot, u) {
  const { box, view, linked } = plot;
  box.dataset.view = view.user ? 'user' : 'full';
  box.dataset.xMin = String(u.scales.x.min);
  box.dataset.xMax = String(u.scales.x.max);
  // A window waiting for the data is not the reader's "full range" yet; a scale without
  // data (min and max null) says nothing.
  const { min, max } = u.scales.x;
  if (linked && !plot.pendingZoom && Number.isFinite(min) && Number.isFinite(max)) linked.setZoom(view.user ? [min, max] : null);
}

// The x window a link brought, once the plot has data to show in it.
function applyLinkZoom(plot, d) {
  if (!plot.pendingZoom || !d[0].length) return;
  const [min, max] = plot.pendingZoom;
  plot.pendingZoom = null;
  plot.view.user = true;
  plot.u.setScale('x', { min, max });
}

// uPlot's options: the reader's view controls, the hooks that track it, the themed axes.
function plotOptions(plot, { width, height, legend, xLabel, yLabel, xInteger, xRange, scales, axes, series, plugins, syncKey, follow }) {
  const { view, linked, defaultsOff } = plot;
  const controls = viewControls(view, follow);
  // Plots sharing a cursor zoom together (uPlot replays the drag on each); a double-click on one
  // resets them all, so each leaves the reader's view then, not only the one clicked.
  const sync = syncKey ? {
    key: syncKey,
    filters: { pub: () => true, sub: (type) => { if (type === 'dblclick') view.user = false; return true; } },
  } : null;
  return {
    width,
    height,
    legend: { show: legend },
    cursor: { drag: controls.drag, bind: controls.bind, ...(sync ? { sync } : {}) },
    hooks: {
      // A finished drag is the user's zoom (uPlot applies it right after this hook).
      setSelect: [(u) => { if (u.select.width > 2 || u.select.height > 2) view.user = true; }],
      setScale: [(u, key) => { if (key === 'x') showView(plot, u); }],
      setSeries: [(u) => { if (linked) linked.setHidden(hiddenOf(u), defaultsOff); }],
    },
    scales: { x: { time: false, ...(xRange ? { range: xRange } : {}) }, ...scales },
    axes: axes || [
      { ...AXIS, label: xLabel, labelSize: xLabel ? 18 : 0, ...(xInteger ? { incrs: INTEGER_INCRS } : {}) },
      { ...AXIS, label: yLabel, labelSize: yLabel ? 18 : 0, size: axisSize },
    ],
    series: [{ label: xLabel || 'x' }, ...series],
    plugins,
  };
}

// The series as shown: a link's hidden (or shown) series over the plot's own defaults, themed.
function linkedSeries(series, linked) {
  const defaultsOff = new Set(series.map((s, j) => (s.show === false ? j + 1 : 0)).filter(Boolean));
  const off = linked && linked.hidden();
  const shown = series.map((s, j) => themedSeries(off ? { ...s, show: !off.has(j + 1) } : s));
  return { defaultsOff, shown };
}

function wireDownloads({ png, svg }, u, name, plugins) {
  png.addEventListener('click', () => downloadPng(u, name));
  // What the plugins draw goes into the SVG too, where they say how (a `svg(u)` function).
  const extras = plugins.map((p) => p.svg).filter(Boolean);
  svg.addEventListener('click', () => downloadSvg(fileName(name, 'svg'), plotSvg(u, name, extras)));
}

// Follow the card's width (window resizes, sidebars) without redrawing every pixel change.
function followWidth(box, u, width, height) {
  let lastWidth = width;
  const ro = new ResizeObserver(() => {
    const w = Math.max(240, box.clientWidth - 14);
    if (Math.abs(w - lastWidth) >= 4) {
      lastWidth = w;
      u.setSize({ width: w, height });
    }
  });
  ro.observe(box);
  return ro;
}

// Ctrl-wheel (a trackpad pinch sends the same) zooms x around the cursor; a plain wheel
// scrolls the page as everywhere else.
function ctrlWheelZoom(u, view) {
  u.over.addEventListener('wheel', (e) => {
    if (!e.ctrlKey) return;
    e.preventDefault();
    const { min, max } = u.scales.x;
    const at = u.posToVal(e.offsetX, 'x');
    const f = e.deltaY < 0 ? 0.8 : 1.25;
    view.user = true;
    u.setScale('x', { min: at - (at - min) * f, max: at + (max - at) * f });
  }, { passive: false });
}

// New data keeps the reader's view: with follow() its window slides to the newest point.
function setPlotData(plot, d, resetScales, follow) {
  const { u, view } = plot;
  if (view.user && resetScales) {
    const { min, max } = u.scales.x;
    u.setData(d, false);  // keeps every scale as the user left it
    const xs = d[0];
    const newest = xs.length ? xs[xs.length - 1] : null;
    if (follow() && Number.isFinite(newest) && newest > max) u.setScale('x', { min: newest - (max - min), max: newest });
  } else {
    u.setData(d, resetScales);
  }
  applyLinkZoom(plot, d);
  plot.box.dataset.points = String(d[0].length);
  showView(plot, u);
}

// A titled plot card appended to `parent`. `series` excludes the x series (added here).
// `link` (view_state.js linkedView) keeps the reader's x zoom and hidden series in the address
// and applies the ones a link brings. Returns {u, el, setData(data, resetScales), redraw(),
// resetView(), destroy()}; destroy() removes the card.
export function makePlot(parent, {
  title, height = 210, xLabel = '', yLabel = '', series, data, scales = {}, axes = null,
  plugins = [], syncKey = null, xRange = null, testId = null, legend = true, xInteger = false,
  follow = () => false, link = null,
}) {
  const id = testId || title;
  const card = plotCard(parent, id, title);
  const { box } = card;
  const width = Math.max(240, box.clientWidth - 14);
  const linked = link ? link.plot(id) : null;
  const { defaultsOff, shown } = linkedSeries(series, linked);
  // One plain object for what the hooks and the handle share; `u` is set once uPlot exists.
  const plot = { box, u: null, view: { user: false }, linked, defaultsOff, pendingZoom: linked ? linked.takeZoom() : null };
  const opts = plotOptions(plot, { width, height, legend, xLabel, yLabel, xInteger, xRange, scales, axes, series: shown, plugins, syncKey, follow });
  const initial = data || [[], ...series.map(() => [])];
  const u = new uPlot(opts, initial, box);
  plot.u = u;
  box.uplot = u;  // for the browser tests: what is drawn, not what was meant to be
  legendKeys(u);
  applyLinkZoom(plot, initial);
  wireDownloads(card, u, title || testId || 'plot', plugins);
  box.dataset.points = String(initial[0].length);
  const stopTheme = onThemeChange(() => {
    u.redraw(false, true);
    restyleLegend(u);
  });
  const ro = followWidth(box, u, width, height);
  ctrlWheelZoom(u, plot.view);

  return {
    u,
    el: box,
    setData(d, resetScales = true) { setPlotData(plot, d, resetScales, follow); },
    redraw() { u.redraw(false, false); },
    // Back to the full range of the data (what a double-click does).
    resetView() { plot.view.user = false; u.setData(u.data, true); showView(plot, u); },
    destroy() {
      stopTheme();
      ro.disconnect();
      u.destroy();
      box.remove();
    },
  };
}

// The plot area's size in CSS pixels, for the plugins' SVG parts.
const areaOf = (u) => {
  const dpr = devicePixelRatio || 1;
  return { w: u.bbox.width / dpr, h: u.bbox.height / dpr };
};

// Curriculum stages on the x axis: a dashed line where each stage starts, a light band over
// it, and its name at the top. marks() returns [{x, label}] sorted by x.
export function stageMarksPlugin(marks) {
  const BANDS = ['rgba(230, 159, 0, 0.10)', 'rgba(0, 114, 178, 0.08)'];
  return {
    svg(u) {
      const list = marks();
      const { w, h: ht } = areaOf(u);
      const colour = ink('#9a6700');
      return el('g', { class: 'stage-marks' }, list.map((m, i) => {
        const x0 = u.valToPos(m.x, 'x');
        const x1 = i + 1 < list.length ? u.valToPos(list[i + 1].x, 'x') : w;
        const left = Math.max(0, x0);
        const right = Math.min(w, x1);
        if (right <= left) return '';
        return el('rect', { x: left, y: 0, width: right - left, height: ht, fill: BANDS[i % 2] })
          + (x0 >= 0 && x0 <= w ? el('path', { d: `M${px2(x0)},0V${px2(ht)}`, stroke: colour, 'stroke-width': 1.5, 'stroke-dasharray': '5 4' })
            + text(m.label, { x: x0 + 4, y: 12, fill: colour, 'font-size': 11 }) : '');
      }));
    },
    hooks: {
      drawAxes: [(u) => {
        const list = marks();
        if (!list.length) return;
        const { ctx, bbox } = u;
        ctx.save();
        for (let i = 0; i < list.length; i++) {
          const x0 = u.valToPos(list[i].x, 'x', true);
          const x1 = i + 1 < list.length ? u.valToPos(list[i + 1].x, 'x', true) : bbox.left + bbox.width;
          const left = Math.max(bbox.left, x0);
          const right = Math.min(bbox.left + bbox.width, x1);
          if (right <= left) continue;
          ctx.fillStyle = BANDS[i % 2];
          ctx.fillRect(left, bbox.top, right - left, bbox.height);
        }
        ctx.restore();
      }],
      draw: [(u) => {
        const list = marks();
        const { ctx, bbox } = u;
        const dpr = devicePixelRatio || 1;
        ctx.save();
        ctx.font = `${11 * dpr}px system-ui, sans-serif`;
        ctx.textAlign = 'left';  // uPlot leaves the y axis' right alignment behind
        ctx.textBaseline = 'alphabetic';
        for (const m of list) {
          const x = u.valToPos(m.x, 'x', true);
          if (x < bbox.left - 1 || x > bbox.left + bbox.width + 1) continue;
          ctx.strokeStyle = ink('#9a6700');
          ctx.lineWidth = 1.5 * dpr;
          ctx.setLineDash([5 * dpr, 4 * dpr]);
          ctx.beginPath();
          ctx.moveTo(x, bbox.top);
          ctx.lineTo(x, bbox.top + bbox.height);
          ctx.stroke();
          ctx.setLineDash([]);
          // A tick below the axis line: the stage is marked on the x axis itself.
          ctx.fillStyle = ink('#9a6700');
          ctx.beginPath();
          ctx.moveTo(x, bbox.top + bbox.height);
          ctx.lineTo(x - 5 * dpr, bbox.top + bbox.height + 8 * dpr);
          ctx.lineTo(x + 5 * dpr, bbox.top + bbox.height + 8 * dpr);
          ctx.closePath();
          ctx.fill();
          ctx.fillText(m.label, x + 4 * dpr, bbox.top + 12 * dpr);
        }
        ctx.restore();
      }],
    },
  };
}

// A vertical marker at x = at() (the replay's current time).
export function markerPlugin(at) {
  return {
    svg(u) {
      const x = at();
      if (x === null || x === undefined) return '';
      const px = u.valToPos(x, 'x');
      const { w, h: ht } = areaOf(u);
      if (!(px >= 0 && px <= w)) return '';
      return el('path', { class: 'time-marker', d: `M${px2(px)},0V${px2(ht)}`, stroke: ink('#b42318'), 'stroke-width': 2 });
    },
    hooks: {
      draw: [(u) => {
        const x = at();
        if (x === null || x === undefined) return;
        const px = u.valToPos(x, 'x', true);
        const { ctx, bbox } = u;
        if (px < bbox.left || px > bbox.left + bbox.width) return;
        ctx.save();
        ctx.strokeStyle = ink('#b42318');
        ctx.lineWidth = 2 * (devicePixelRatio || 1);
        ctx.beginPath();
        ctx.moveTo(px, bbox.top);
        ctx.lineTo(px, bbox.top + bbox.height);
        ctx.stroke();
        ctx.restore();
      }],
    },
  };
}

// Shades tau in [0, alpha]: the part of the return distribution that CVaR-alpha averages.
export function cvarShadePlugin(alpha) {
  const caption = (a, u) => (a > u.scales.x.max ? `CVaR α = ${a.toFixed(2)}: τ ≤ ${a.toFixed(2)}, beyond the plot` : `CVaR α = ${a.toFixed(2)}: τ ≤ α`);
  return {
    svg(u) {
      const a = alpha();
      if (!Number.isFinite(a)) return '';
      const { w, h: ht } = areaOf(u);
      const x0 = Math.max(0, u.valToPos(0, 'x'));
      const x1 = Math.min(w, u.valToPos(a, 'x'));
      if (x1 <= x0) return '';
      return el('g', { class: 'cvar-shade' }, el('rect', { x: x0, y: 0, width: x1 - x0, height: ht, fill: 'rgba(213, 94, 0, 0.12)' }),
        text(caption(a, u), { x: x0 + 4, y: 12, fill: ink('#a04000'), 'font-size': 11 }));
    },
    hooks: {
      drawAxes: [(u) => {
        const a = alpha();
        if (!Number.isFinite(a)) return;
        const { ctx, bbox } = u;
        const x0 = u.valToPos(0, 'x', true);
        const x1 = Math.min(bbox.left + bbox.width, u.valToPos(a, 'x', true));
        if (x1 <= x0) return;
        ctx.save();
        ctx.fillStyle = 'rgba(213, 94, 0, 0.12)';
        ctx.fillRect(Math.max(bbox.left, x0), bbox.top, x1 - Math.max(bbox.left, x0), bbox.height);
        ctx.fillStyle = ink('#a04000');
        const dpr = devicePixelRatio || 1;
        ctx.font = `${11 * dpr}px system-ui, sans-serif`;
        ctx.textAlign = 'left';  // uPlot leaves the y axis' right alignment behind
        ctx.textBaseline = 'alphabetic';
        // Say which levels the shade stands for, also when alpha lies past the drawn range.
        ctx.fillText(caption(a, u), Math.max(bbox.left, x0) + 4 * dpr, bbox.top + 12 * dpr);
        ctx.restore();
      }],
    },
  };
}
