// The arena on a canvas: walls, obstacles (polylines from the map JSON), start, goal, the trail
// coloured by RTV or alpha, the drone and its 4 laser beams (+x, +y, -x, -y). World metres map
// to pixels with y up; the canvas keeps its backing store at the screen's pixel ratio. Colours
// are the theme's (theme.js); toSvg() writes the same map as a vector drawing.
import { rampColor } from './format.js';
import { cssColor, ink, onThemeChange } from './theme.js';
import { el, text, px2, svgDocument } from './svg_export.js';

const LASER_MAX_M = 4.0;  // the engine's laser range: a missing reading is drawn as "nothing hit"

// The arena's colours in the current theme (start and goal keep their green and red).
function palette() {
  return {
    bg: cssColor('--arena-bg'), grid: cssColor('--arena-grid'), label: cssColor('--arena-label'),
    wall: cssColor('--arena-wall'), obstacle: cssColor('--arena-obstacle'), obstacleFill: cssColor('--arena-obstacle-fill'),
    drone: cssColor('--arena-drone'), ring: cssColor('--arena-drone-ring'), start: ink('#1a7f37'), goal: ink('#b42318'),
  };
}

const trailColour = (v, lo, span) => ink(rampColor(v === null || v === undefined ? NaN : (v - lo) / span));

export class Arena {
  constructor(canvas) {
    this.canvas = canvas;
    this.world = null;
    this.trail = [];          // [{x, y, rtv, alpha}]
    this.trailEnd = null;     // draw the trail up to this index (replay); null = all of it
    this.drone = null;        // {x, y, vx, vy, lasers: [4]}
    this.colorBy = 'rtv';
    this.range = { rtv: [0, 1], alpha: [0, 1] };
    this.goalRadius = 0.1;
    this.pending = false;
    this.ro = new ResizeObserver(() => this.requestDraw());
    this.ro.observe(canvas);
    this.stopTheme = onThemeChange(() => this.requestDraw());
  }

  destroy() {
    this.ro.disconnect();
    this.stopTheme();
  }

  setWorld(world) {
    this.world = world;
    this.canvas.dataset.obstacles = String(world && world.obstacles ? world.obstacles.length : 0);
    this.requestDraw();
  }

  setTrail(points) {
    this.trail = points;
    this.requestDraw();
  }

  setDrone(d) {
    this.drone = d;
    if (d) {
      this.canvas.dataset.droneX = d.x.toFixed(3);
      this.canvas.dataset.droneY = d.y.toFixed(3);
    }
    this.requestDraw();
  }

  requestDraw() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      this.draw();
    });
  }

  // World -> canvas pixels.
  layout() {
    const dpr = window.devicePixelRatio || 1;
    const css = this.canvas.clientWidth || 480;
    const size = Math.round(css * dpr);
    if (this.canvas.width !== size || this.canvas.height !== size) {
      this.canvas.width = size;
      this.canvas.height = size;
    }
    const half = (this.world && this.world.arena_half_width_m) || 4;
    const margin = 18 * dpr;
    const scale = (size - 2 * margin) / (2 * half);
    return {
      dpr, size, half, scale,
      px: (x, y) => [margin + (x + half) * scale, margin + (half - y) * scale],
    };
  }

  draw() {
    const ctx = this.canvas.getContext('2d');
    const L = this.layout();
    const { dpr, half, scale, px } = L;
    const c = palette();
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = c.bg;
    ctx.fillRect(0, 0, L.size, L.size);

    // A 1 m grid with coordinates on two edges.
    ctx.strokeStyle = c.grid;
    ctx.lineWidth = 1 * dpr;
    ctx.fillStyle = c.label;
    ctx.font = `${9 * dpr}px system-ui, sans-serif`;
    for (let v = -Math.floor(half); v <= half; v++) {
      const [gx] = px(v, 0);
      const [, gy] = px(0, v);
      const [x0, y0] = px(-half, half);
      const [x1, y1] = px(half, -half);
      ctx.beginPath();
      ctx.moveTo(gx, y0); ctx.lineTo(gx, y1);
      ctx.moveTo(x0, gy); ctx.lineTo(x1, gy);
      ctx.stroke();
      ctx.fillText(String(v), gx - 3 * dpr, y1 + 12 * dpr);
      ctx.fillText(String(v), 2 * dpr, gy + 3 * dpr);
    }

    // Walls.
    const [ax, ay] = px(-half, half);
    ctx.strokeStyle = c.wall;
    ctx.lineWidth = 3 * dpr;
    ctx.strokeRect(ax, ay, 2 * half * scale, 2 * half * scale);

    const w = this.world;
    if (w) {
      for (const o of w.obstacles || []) {
        const pts = o.points || [];
        if (pts.length < 2) continue;
        ctx.beginPath();
        pts.forEach((p, i) => {
          const [x, y] = px(p[0], p[1]);
          if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
        });
        if (o.closed) {
          ctx.closePath();
          ctx.fillStyle = c.obstacleFill;
          ctx.fill();
        }
        ctx.strokeStyle = c.obstacle;
        ctx.lineWidth = (o.closed ? 2 : 4) * dpr;
        ctx.lineJoin = 'round';
        ctx.stroke();
      }
      if (w.start) this.drawMarker(ctx, px(w.start[0], w.start[1]), c.start, 'start', dpr, 'square');
      if (w.goal) {
        const [gx, gy] = px(w.goal[0], w.goal[1]);
        ctx.beginPath();
        ctx.arc(gx, gy, Math.max(6 * dpr, this.goalRadius * scale), 0, 2 * Math.PI);
        ctx.fillStyle = 'rgba(180, 35, 24, 0.15)';
        ctx.fill();
        ctx.strokeStyle = c.goal;
        ctx.lineWidth = 2 * dpr;
        ctx.stroke();
        this.drawMarker(ctx, [gx, gy], c.goal, 'goal', dpr, 'dot');
      }
    }

    // The trail, one segment per step in the colour of its value.
    const end = this.trailEnd === null ? this.trail.length : Math.min(this.trail.length, this.trailEnd + 1);
    const [lo, hi] = this.range[this.colorBy] || [0, 1];
    const span = hi - lo || 1;
    ctx.lineWidth = 3 * dpr;
    ctx.lineCap = 'round';
    for (let i = 1; i < end; i++) {
      const a = this.trail[i - 1];
      const b = this.trail[i];
      ctx.strokeStyle = trailColour(b[this.colorBy], lo, span);
      const [x0, y0] = px(a.x, a.y);
      const [x1, y1] = px(b.x, b.y);
      ctx.beginPath();
      ctx.moveTo(x0, y0);
      ctx.lineTo(x1, y1);
      ctx.stroke();
    }
    this.canvas.dataset.trail = String(end);

    const d = this.drone;
    if (d && Number.isFinite(d.x) && Number.isFinite(d.y)) {
      const [cx, cy] = px(d.x, d.y);
      // Lasers along +x, +y, -x, -y; a null/NaN reading means nothing within range.
      const dirs = [[1, 0], [0, 1], [-1, 0], [0, -1]];
      (d.lasers || []).slice(0, 4).forEach((r, i) => {
        const hit = Number.isFinite(r) && r < LASER_MAX_M - 0.05;  // noise keeps a clear beam near 4 m
        const len = Number.isFinite(r) ? Math.min(r, LASER_MAX_M) : LASER_MAX_M;
        const [ex, ey] = px(d.x + dirs[i][0] * len, d.y + dirs[i][1] * len);
        ctx.strokeStyle = hit ? 'rgba(200, 30, 30, 0.85)' : 'rgba(120, 130, 140, 0.55)';
        ctx.lineWidth = 1.5 * dpr;
        ctx.setLineDash(hit ? [] : [4 * dpr, 4 * dpr]);
        ctx.beginPath();
        ctx.moveTo(cx, cy);
        ctx.lineTo(ex, ey);
        ctx.stroke();
        ctx.setLineDash([]);
        if (hit) {
          ctx.fillStyle = '#c81e1e';
          ctx.beginPath();
          ctx.arc(ex, ey, 3 * dpr, 0, 2 * Math.PI);
          ctx.fill();
        }
      });
      ctx.beginPath();
      ctx.arc(cx, cy, Math.max(6 * dpr, 0.05 * scale), 0, 2 * Math.PI);
      ctx.fillStyle = c.drone;
      ctx.fill();
      ctx.strokeStyle = c.ring;
      ctx.lineWidth = 2 * dpr;
      ctx.stroke();
      if (Number.isFinite(d.vx) && Number.isFinite(d.vy) && (d.vx || d.vy)) {
        const [hx, hy] = px(d.x + d.vx * 0.5, d.y + d.vy * 0.5);
        ctx.strokeStyle = c.drone;
        ctx.lineWidth = 2.5 * dpr;
        ctx.beginPath();
        ctx.moveTo(cx, cy);
        ctx.lineTo(hx, hy);
        ctx.stroke();
      }
    }
  }

  drawMarker(ctx, [x, y], colour, label, dpr, shape) {
    ctx.fillStyle = colour;
    if (shape === 'square') ctx.fillRect(x - 5 * dpr, y - 5 * dpr, 10 * dpr, 10 * dpr);
    else {
      ctx.beginPath();
      ctx.arc(x, y, 4 * dpr, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.font = `600 ${11 * dpr}px system-ui, sans-serif`;
    ctx.fillText(label, x + 8 * dpr, y - 6 * dpr);
  }

  // The map as an SVG document, laid out as the canvas is at 480 px: the 1 m grid with its
  // coordinates, walls, obstacles, start, goal, the trail so far (one polyline of its points,
  // under its segments in the colours of their values), the drone, a 1 m scale bar and the
  // trail's colour scale. The root carries data-px-per-m, the drawing's scale.
  toSvg(title) {
    const size = 480;
    const margin = 18;
    const head = 28;
    const foot = 44;
    const half = (this.world && this.world.arena_half_width_m) || 4;
    const scale = (size - 2 * margin) / (2 * half);
    const px = (x, y) => [margin + (x + half) * scale, head + margin + (half - y) * scale];
    const pts = (list) => list.map(([x, y]) => px(x, y).map(px2).join(',')).join(' ');
    const c = palette();
    const fg = cssColor('--fg');
    const parts = [el('rect', { class: 'background', x: 0, y: 0, width: size, height: head + size + foot, fill: c.bg }),
      text(title, { class: 'title', x: 8, y: 19, fill: fg, 'font-size': 14, 'font-weight': 600 })];

    const grid = [];
    const coords = [];
    const [x0, y0] = px(-half, half);
    const [x1, y1] = px(half, -half);
    for (let v = -Math.floor(half); v <= half; v++) {
      const [gx] = px(v, 0);
      const [, gy] = px(0, v);
      grid.push(`M${px2(gx)},${px2(y0)}V${px2(y1)}M${px2(x0)},${px2(gy)}H${px2(x1)}`);
      coords.push(text(String(v), { x: gx - 3, y: y1 + 12 }), text(String(v), { x: 2, y: gy + 3 }));
    }
    parts.push(el('path', { class: 'grid', d: grid.join(''), stroke: c.grid, fill: 'none' }),
      el('g', { class: 'coordinates', fill: c.label, 'font-size': 9 }, coords),
      el('rect', { class: 'walls', x: x0, y: y0, width: 2 * half * scale, height: 2 * half * scale, fill: 'none', stroke: c.wall, 'stroke-width': 3 }));

    const w = this.world;
    if (w) {
      parts.push(el('g', { class: 'obstacles', 'stroke-linejoin': 'round' }, (w.obstacles || []).filter((o) => (o.points || []).length >= 2).map((o) => (o.closed
        ? el('polygon', { class: 'obstacle', points: pts(o.points), fill: c.obstacleFill, stroke: c.obstacle, 'stroke-width': 2 })
        : el('polyline', { class: 'obstacle', points: pts(o.points), fill: 'none', stroke: c.obstacle, 'stroke-width': 4, 'stroke-linecap': 'round' })))));
      if (w.start) {
        const [sx, sy] = px(w.start[0], w.start[1]);
        parts.push(el('g', { class: 'start' }, el('rect', { x: sx - 5, y: sy - 5, width: 10, height: 10, fill: c.start }),
          text('start', { x: sx + 8, y: sy - 6, fill: c.start, 'font-size': 11, 'font-weight': 600 })));
      }
      if (w.goal) {
        const [gx, gy] = px(w.goal[0], w.goal[1]);
        parts.push(el('g', { class: 'goal' },
          el('circle', { cx: gx, cy: gy, r: Math.max(6, this.goalRadius * scale), fill: 'rgba(180, 35, 24, 0.15)', stroke: c.goal, 'stroke-width': 2 }),
          el('circle', { cx: gx, cy: gy, r: 4, fill: c.goal }),
          text('goal', { x: gx + 8, y: gy - 6, fill: c.goal, 'font-size': 11, 'font-weight': 600 })));
      }
    }

    const end = this.trailEnd === null ? this.trail.length : Math.min(this.trail.length, this.trailEnd + 1);
    const trail = this.trail.slice(0, end);
    const [lo, hi] = this.range[this.colorBy] || [0, 1];
    const span = hi - lo || 1;
    if (trail.length) {
      const segments = [];
      for (let i = 1; i < trail.length; i++) {
        const [ax, ay] = px(trail[i - 1].x, trail[i - 1].y);
        const [bx, by] = px(trail[i].x, trail[i].y);
        segments.push(el('line', { x1: ax, y1: ay, x2: bx, y2: by, stroke: trailColour(trail[i][this.colorBy], lo, span) }));
      }
      parts.push(el('polyline', { class: 'trail', 'data-points': String(trail.length), points: pts(trail.map((p) => [p.x, p.y])), fill: 'none', stroke: c.wall, 'stroke-opacity': 0.25, 'stroke-width': 5, 'stroke-linejoin': 'round', 'stroke-linecap': 'round' }),
        el('g', { class: 'trail-colours', 'stroke-width': 3, 'stroke-linecap': 'round' }, segments));
    }
    const d = this.drone;
    if (d && Number.isFinite(d.x) && Number.isFinite(d.y)) {
      const [cx, cy] = px(d.x, d.y);
      parts.push(el('circle', { class: 'drone', cx, cy, r: Math.max(6, 0.05 * scale), fill: c.drone, stroke: c.ring, 'stroke-width': 2 }));
    }

    // A 1 m bar under the map, and the trail's colour scale beside it.
    const by = head + size + 18;
    const bar = `M${px2(margin)},${px2(by)}h${px2(scale)}M${px2(margin)},${px2(by - 4)}v8M${px2(margin + scale)},${px2(by - 4)}v8`;
    parts.push(el('g', { class: 'scale-bar', 'data-metres': '1', 'data-length-px': px2(scale) },
      el('path', { d: bar, stroke: fg, 'stroke-width': 1.5, fill: 'none' }),
      text('1 m', { x: margin + scale + 6, y: by + 4, fill: fg, 'font-size': 11 })));
    const stops = [0, 0.33, 0.66, 1].map((t) => el('stop', { offset: String(t), 'stop-color': ink(rampColor(t)) }));
    const lx = margin + scale + 48;
    const fmt = (v) => String(Number(Number(v).toPrecision(3)));
    parts.push(el('defs', {}, el('linearGradient', { id: 'trail-ramp' }, stops)),
      el('g', { class: 'trail-legend', fill: fg, 'font-size': 11 },
        text(`trail coloured by ${this.colorBy === 'rtv' ? 'RTV' : 'alpha'}`, { x: lx, y: by + 4 }),
        text(fmt(lo), { x: lx + 150, y: by + 4, 'text-anchor': 'end' }),
        el('rect', { x: lx + 154, y: by - 5, width: 120, height: 10, rx: 3, fill: 'url(#trail-ramp)' }),
        text(fmt(hi), { x: lx + 278, y: by + 4 })));
    return svgDocument(size, head + size + foot, title, parts, { 'data-px-per-m': px2(scale), 'data-half-width-m': String(half) });
  }
}
