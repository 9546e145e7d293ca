// uPlot wrappers: sizing to the container, a points count for tests, and three small draw
// plugins (curriculum stage marks, a time marker, the CVaR-alpha shading). The axes, scales,
// legends and lines are all uPlot's own.
import uPlot from '/node_modules/uplot/dist/uPlot.esm.js';
import { h } from './dom.js';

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

export const AXIS = { stroke: '#3c4756', grid: { stroke: '#e6eaf0', width: 1 }, ticks: { stroke: '#c9d1db', width: 1 }, values: tickValues };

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

// The plot as drawn (axes, series, plugins' marks) on a white card with its title and the
// shown series' names, as a PNG file named after the title.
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
  ctx.fillStyle = '#ffffff';
  ctx.fillRect(0, 0, out.width, out.height);
  ctx.drawImage(src, 0, head);
  ctx.fillStyle = '#1f2933';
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
    ctx.fillStyle = '#1f2933';
    ctx.fillText(label, x + 14 * dpr, head + src.height + foot / 2);
    x += (22 + label.length * 6.5) * dpr;
  }
  const a = h('a', { href: out.toDataURL('image/png'), download: `${title.replace(/[^\w.-]+/g, '-').replace(/^-+|-+$/g, '') || 'plot'}.png`, style: { display: 'none' } });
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
    row.addEventListener('click', () => setTimeout(sync));
    row.addEventListener('keydown', (e) => {
      if (e.key !== 'Enter' && e.key !== ' ') return;
      e.preventDefault();
      (row.querySelector('th') || row).click();  // uPlot's toggle listens on the label cell
    });
  });
}

// A titled plot card appended to `parent`. `series` excludes the x series (added here).
// Returns {u, el, setData(data, resetScales), redraw(), destroy()}; destroy() removes the card.
export function makePlot(parent, {
  title, height = 210, xLabel = '', yLabel = '', series, data, scales = {}, axes = null,
  plugins = [], syncKey = null, xRange = null, testId = null, legend = true, xInteger = false,
  follow = () => false,
}) {
  const png = h('button', { type: 'button', class: 'small plot-png', title: 'Download this plot as a PNG image', 'data-testid': `png-${testId || title}` }, 'PNG');
  const box = h('div', { class: 'plot', 'data-plot': testId || title, 'data-points': '0', 'data-view': 'full' },
    h('div', { class: 'plot-head' }, title ? h('h3', {}, title) : h('span'), png));
  parent.appendChild(box);
  const width = Math.max(240, box.clientWidth - 14);
  const view = { user: false };
  const controls = viewControls(view, follow);
  const showView = (u) => {
    box.dataset.view = view.user ? 'user' : 'full';
    box.dataset.xMin = String(u.scales.x.min);
    box.dataset.xMax = String(u.scales.x.max);
  };
  const opts = {
    width,
    height,
    legend: { show: legend },
    cursor: { drag: controls.drag, bind: controls.bind, ...(syncKey ? { sync: { key: syncKey } } : {}) },
    hooks: {
      // A finished drag is the user's zoom (uPlot applies it right after this hook).
      setSelect: [(u) => { if (u.select.width > 2 || u.select.height > 2) view.user = true; }],
      setScale: [(u, key) => { if (key === 'x') showView(u); }],
    },
    scales: { x: { time: false, ...(xRange ? { range: xRange } : {}) }, ...scales },
    axes: axes || [
      { ...AXIS, label: xLabel, labelSize: xLabel ? 18 : 0, ...(xInteger ? { incrs: INTEGER_INCRS } : {}) },
      { ...AXIS, label: yLabel, labelSize: yLabel ? 18 : 0, size: axisSize },
    ],
    series: [{ label: xLabel || 'x' }, ...series],
    plugins,
  };
  const initial = data || [[], ...series.map(() => [])];
  const u = new uPlot(opts, initial, box);
  box.uplot = u;  // for the browser tests: what is drawn, not what was meant to be
  legendKeys(u);
  png.addEventListener('click', () => downloadPng(u, title || testId || 'plot'));
  box.dataset.points = String(initial[0].length);

  // Follow the card's width (window resizes, sidebars) without redrawing every pixel change.
  let lastWidth = width;
  const ro = new ResizeObserver(() => {
    const w = Math.max(240, box.clientWidth - 14);
    if (Math.abs(w - lastWidth) >= 4) {
      lastWidth = w;
      u.setSize({ width: w, height });
    }
  });
  ro.observe(box);

  // Ctrl-wheel (a trackpad pinch sends the same) zooms x around the cursor; a plain wheel
  // scrolls the page as everywhere else.
  u.over.addEventListener('wheel', (e) => {
    if (!e.ctrlKey) return;
    e.preventDefault();
    const { min, max } = u.scales.x;
    const at = u.posToVal(e.offsetX, 'x');
    const f = e.deltaY < 0 ? 0.8 : 1.25;
    view.user = true;
    u.setScale('x', { min: at - (at - min) * f, max: at + (max - at) * f });
  }, { passive: false });

  return {
    u,
    el: box,
    setData(d, resetScales = true) {
      if (view.user && resetScales) {
        const { min, max } = u.scales.x;
        u.setData(d, false);  // keeps every scale as the user left it
        const xs = d[0];
        const newest = xs.length ? xs[xs.length - 1] : null;
        if (controls.follow() && Number.isFinite(newest) && newest > max) u.setScale('x', { min: newest - (max - min), max: newest });
      } else {
        u.setData(d, resetScales);
      }
      box.dataset.points = String(d[0].length);
      showView(u);
    },
    redraw() { u.redraw(false, false); },
    // Back to the full range of the data (what a double-click does).
    resetView() { view.user = false; u.setData(u.data, true); showView(u); },
    destroy() {
      ro.disconnect();
      u.destroy();
      box.remove();
    },
  };
}

// Curriculum stages on the x axis: a dashed line where each stage starts, a light band over
// it, and its name at the top. marks() returns [{x, label}] sorted by x.
export function stageMarksPlugin(marks) {
  return {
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
          ctx.fillStyle = i % 2 === 0 ? 'rgba(230, 159, 0, 0.10)' : 'rgba(0, 114, 178, 0.08)';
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
          ctx.strokeStyle = '#9a6700';
          ctx.lineWidth = 1.5 * dpr;
          ctx.setLineDash([5 * dpr, 4 * dpr]);
          ctx.beginPath();
          ctx.moveTo(x, bbox.top);
          ctx.lineTo(x, bbox.top + bbox.height);
          ctx.stroke();
          ctx.setLineDash([]);
          // A tick below the axis line: the stage is marked on the x axis itself.
          ctx.fillStyle = '#9a6700';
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
    hooks: {
      draw: [(u) => {
        const x = at();
        if (x === null || x === undefined) return;
        const px = u.valToPos(x, 'x', true);
        const { ctx, bbox } = u;
        if (px < bbox.left || px > bbox.left + bbox.width) return;
        ctx.save();
        ctx.strokeStyle = '#b42318';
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
  return {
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
        ctx.fillStyle = '#a04000';
        const dpr = devicePixelRatio || 1;
        ctx.font = `${11 * dpr}px system-ui, sans-serif`;
        ctx.textAlign = 'left';  // uPlot leaves the y axis' right alignment behind
        ctx.textBaseline = 'alphabetic';
        // Say which levels the shade stands for, also when alpha lies past the drawn range.
        const beyond = a > u.scales.x.max;
        ctx.fillText(beyond ? `CVaR α = ${a.toFixed(2)}: τ ≤ ${a.toFixed(2)}, beyond the plot` : `CVaR α = ${a.toFixed(2)}: τ ≤ α`,
          Math.max(bbox.left, x0) + 4 * dpr, bbox.top + 12 * dpr);
        ctx.restore();
      }],
    },
  };
}
