// The scenario editor's canvas: draws a map (walls, 1 m grid, obstacles, start, goal) and turns
// pointer gestures into edits for the current tool:
//   select  click picks an obstacle (or the start / goal), dragging moves it
//   rect, rotated_rect  drag from corner to corner (rotated ones take the angle given)
//   polyline  click each point; double-click, Enter or finishLine() ends it, Escape drops it
//   start, goal  click places it
// World metres map to CSS pixels with y up; data-margin-px and data-scale-px-per-m on the canvas
// say how, so tests (and anyone scripting the page) can point at world coordinates.
import { outline, obstacleAt, moved, rectFromCorners, snap, tidy } from './scenario_geometry.js';

const MARGIN_PX = 16;

function cssVar(name, fallback) {
  const v = getComputedStyle(document.documentElement).getPropertyValue(name).trim();
  return v || fallback;
}

export class ScenarioCanvas {
  // onEdit(map) after every change the user makes; onSelect(index|'start'|'goal'|null).
  constructor(canvas, { onEdit, onSelect }) {
    this.canvas = canvas;
    this.onEdit = onEdit;
    this.onSelect = onSelect;
    this.map = null;
    this.tool = 'select';
    this.angleDeg = 30;
    this.closeLines = false;
    this.selected = null;  // obstacle index, 'start', 'goal' or null
    this.mark = null;      // {kind, index}: what the last check complained about
    this.drag = null;      // {kind: 'rect' | 'move', from: [x, y], last: [x, y]}
    this.line = null;      // points of the polyline being drawn
    this.pointer = null;   // last pointer position, for the rubber band
    this.ro = new ResizeObserver(() => this.draw());
    this.ro.observe(canvas);
    const on = (type, fn) => canvas.addEventListener(type, fn);
    on('pointerdown', (e) => this.down(e));
    on('pointermove', (e) => this.move(e));
    on('pointerup', (e) => this.up(e));
    on('dblclick', (e) => { e.preventDefault(); this.finishLine(); });
    on('keydown', (e) => this.key(e));
  }

  destroy() { this.ro.disconnect(); }

  setMap(map) {
    this.map = map;
    if (typeof this.selected === 'number' && this.selected >= map.obstacles.length) this.select(null);
    this.draw();
  }

  setTool(tool) {
    if (this.line && tool !== 'polyline') this.line = null;
    this.tool = tool;
    this.canvas.dataset.tool = tool;
    this.draw();
  }

  setMark(mark) {
    this.mark = mark;
    this.draw();
  }

  select(what) {
    this.selected = what;
    this.canvas.dataset.selected = what === null ? '' : String(what);
    if (this.onSelect) this.onSelect(what);
    this.draw();
  }

  layout() {
    const css = this.canvas.clientWidth || 480;
    const half = (this.map && this.map.arena_half_width_m) || 4;
    const scale = (css - 2 * MARGIN_PX) / (2 * half);
    this.canvas.dataset.marginPx = String(MARGIN_PX);
    this.canvas.dataset.scalePxPerM = String(scale);
    this.canvas.dataset.halfWidthM = String(half);
    return {
      css, half, scale,
      px: (x, y) => [MARGIN_PX + (x + half) * scale, MARGIN_PX + (half - y) * scale],
      world: (px, py) => [(px - MARGIN_PX) / scale - half, half - (py - MARGIN_PX) / scale],
    };
  }

  // The pointer's world position, snapped and kept inside the walls.
  at(e) {
    const r = this.canvas.getBoundingClientRect();
    const L = this.layout();
    const [x, y] = L.world(e.clientX - r.left, e.clientY - r.top);
    const clamp = (v) => Math.max(-L.half, Math.min(L.half, v));
    return [tidy(clamp(snap(x))), tidy(clamp(snap(y)))];
  }

  edit(map) {
    this.map = map;
    this.draw();
    this.onEdit(map);
  }

  down(e) {
    if (!this.map || e.button !== 0) return;
    this.canvas.focus({ preventScroll: true });  // a scroll mid-gesture would move the shape
    this.canvas.setPointerCapture(e.pointerId);
    const p = this.at(e);
    if (this.tool === 'rect' || this.tool === 'rotated_rect') {
      this.drag = { kind: 'rect', from: p, last: p };
    } else if (this.tool === 'polyline') {
      this.line = [...(this.line || []), p];
    } else if (this.tool === 'start' || this.tool === 'goal') {
      this.edit({ ...this.map, [this.tool]: p });
      this.select(this.tool);
    } else {
      const near = (q) => Math.hypot(q[0] - p[0], q[1] - p[1]) <= 0.2;
      const hit = near(this.map.start) ? 'start' : near(this.map.goal) ? 'goal' : obstacleAt(this.map, p, 0.1);
      this.select(hit === -1 ? null : hit);
      if (hit !== -1) this.drag = { kind: 'move', from: p, last: p };
    }
    this.draw();
  }

  move(e) {
    if (!this.map) return;
    const p = this.at(e);
    this.pointer = p;
    if (this.drag && this.drag.kind === 'move') {
      const dx = p[0] - this.drag.last[0];
      const dy = p[1] - this.drag.last[1];
      if (dx !== 0 || dy !== 0) {
        this.drag.last = p;
        this.drag.moved = true;
        const what = this.selected;
        if (what === 'start' || what === 'goal') {
          this.map = { ...this.map, [what]: p };
        } else if (typeof what === 'number') {
          const obstacles = this.map.obstacles.slice();
          obstacles[what] = moved(obstacles[what], dx, dy);
          this.map = { ...this.map, obstacles };
        }
      }
    } else if (this.drag) {
      this.drag.last = p;
    }
    if (this.drag || this.line) this.draw();
  }

  up(e) {
    if (!this.drag) return;
    const drag = this.drag;
    this.drag = null;
    if (drag.kind === 'rect') {
      const o = rectFromCorners(drag.from, this.at(e), this.tool === 'rotated_rect' ? this.angleDeg : null);
      if (o) {
        this.edit({ ...this.map, obstacles: [...this.map.obstacles, o] });
        this.select(this.map.obstacles.length - 1);
      }
    } else if (drag.moved) {
      this.edit(this.map);  // the moves so far, as one edit
    }
    this.draw();
  }

  key(e) {
    if (e.key === 'Enter' && this.line) {
      e.preventDefault();
      this.finishLine();
    } else if (e.key === 'Escape' && this.line) {
      this.line = null;
      this.draw();
    } else if ((e.key === 'Delete' || e.key === 'Backspace') && typeof this.selected === 'number') {
      e.preventDefault();
      this.deleteSelected();
    }
  }

  // Ends the polyline being drawn (a double-click also adds its point twice: repeats drop).
  finishLine() {
    if (!this.line) return;
    const pts = this.line.filter((p, i, all) => i === 0 || p[0] !== all[i - 1][0] || p[1] !== all[i - 1][1]);
    this.line = null;
    if (pts.length >= 2) {
      this.edit({ ...this.map, obstacles: [...this.map.obstacles, { type: 'polyline', points: pts, closed: this.closeLines }] });
      this.select(this.map.obstacles.length - 1);
    }
    this.draw();
  }

  deleteSelected() {
    if (typeof this.selected !== 'number') return;
    const obstacles = this.map.obstacles.filter((_, i) => i !== this.selected);
    this.select(null);
    this.edit({ ...this.map, obstacles });
  }

  draw() {
    if (!this.map) return;
    const ctx = this.canvas.getContext('2d');
    const L = this.layout();
    const dpr = window.devicePixelRatio || 1;
    const size = Math.round(L.css * dpr);
    if (this.canvas.width !== size || this.canvas.height !== size) {
      this.canvas.width = size;
      this.canvas.height = size;
    }
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    const color = {
      bg: cssVar('--arena-bg', '#ffffff'), grid: cssVar('--arena-grid', '#edf0f4'), label: cssVar('--arena-label', '#8a95a3'),
      wall: cssVar('--arena-wall', '#1f2a37'), line: cssVar('--arena-obstacle', '#3b4654'), fill: cssVar('--arena-obstacle-fill', '#c9d1db'),
      accent: cssVar('--accent', '#0b62b0'), bad: cssVar('--bad', '#b42318'), ok: cssVar('--ok', '#18773a'),
    };
    ctx.fillStyle = color.bg;
    ctx.fillRect(0, 0, L.css, L.css);
    // 1 m grid, labelled along two edges.
    ctx.strokeStyle = color.grid;
    ctx.lineWidth = 1;
    ctx.fillStyle = color.label;
    ctx.font = '10px system-ui, sans-serif';
    for (let v = -Math.floor(L.half); v <= L.half; v++) {
      const [gx] = L.px(v, 0);
      const [, gy] = L.px(0, v);
      ctx.beginPath();
      ctx.moveTo(gx, MARGIN_PX); ctx.lineTo(gx, L.css - MARGIN_PX);
      ctx.moveTo(MARGIN_PX, gy); ctx.lineTo(L.css - MARGIN_PX, gy);
      ctx.stroke();
      ctx.fillText(String(v), gx - 3, L.css - 4);
      ctx.fillText(String(v), 2, gy + 3);
    }
    const [x0, y0] = L.px(-L.half, L.half);
    ctx.strokeStyle = color.wall;
    ctx.lineWidth = 2;
    ctx.strokeRect(x0, y0, 2 * L.half * L.scale, 2 * L.half * L.scale);

    const path = (points, closed) => {
      ctx.beginPath();
      points.forEach(([x, y], i) => (i ? ctx.lineTo(...L.px(x, y)) : ctx.moveTo(...L.px(x, y))));
      if (closed) ctx.closePath();
    };
    this.map.obstacles.forEach((o, i) => {
      const { points, closed } = outline(o);
      const marked = this.mark && this.mark.kind === 'obstacle' && this.mark.index === i;
      path(points, closed);
      if (closed) {
        ctx.fillStyle = color.fill;
        ctx.fill();
      }
      ctx.strokeStyle = marked ? color.bad : i === this.selected ? color.accent : color.line;
      ctx.lineWidth = marked || i === this.selected ? 3 : 2;
      ctx.stroke();
    });
    // What is being drawn: the rubber-band rectangle or the open polyline.
    ctx.setLineDash([5, 4]);
    ctx.strokeStyle = color.accent;
    ctx.lineWidth = 2;
    if (this.drag && this.drag.kind === 'rect') {
      const o = rectFromCorners(this.drag.from, this.drag.last, this.tool === 'rotated_rect' ? this.angleDeg : null);
      if (o) { const { points } = outline(o); path(points, true); ctx.stroke(); }
    }
    if (this.line) {
      path(this.pointer ? [...this.line, this.pointer] : this.line, false);
      ctx.stroke();
    }
    ctx.setLineDash([]);
    const marker = (p, label, fill, which) => {
      const [mx, my] = L.px(p[0], p[1]);
      const marked = this.mark && this.mark.kind === which;
      ctx.beginPath();
      ctx.arc(mx, my, 7, 0, 2 * Math.PI);
      ctx.fillStyle = marked ? color.bad : fill;
      ctx.fill();
      ctx.lineWidth = this.selected === which ? 3 : 1.5;
      ctx.strokeStyle = this.selected === which ? color.accent : color.bg;
      ctx.stroke();
      ctx.fillStyle = color.label;
      ctx.font = '11px system-ui, sans-serif';
      ctx.fillText(label, mx + 10, my + 4);
    };
    marker(this.map.start, 'start', color.accent, 'start');
    marker(this.map.goal, 'goal', color.ok, 'goal');
    this.canvas.dataset.obstacles = String(this.map.obstacles.length);
  }
}
