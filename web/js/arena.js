// The arena on a canvas: walls, obstacles (polylines from the map JSON), start, goal, the trail
// coloured by RTV or alpha, the drone and its 4 laser beams (+x, +y, -x, -y). World metres map
// to pixels with y up; the canvas keeps its backing store at the screen's pixel ratio.
import { rampColor } from './format.js';

const LASER_MAX_M = 4.0;  // the engine's laser range: a missing reading is drawn as "nothing hit"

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
  }

  destroy() { this.ro.disconnect(); }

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
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, L.size, L.size);

    // A 1 m grid with coordinates on two edges.
    ctx.strokeStyle = '#edf0f4';
    ctx.lineWidth = 1 * dpr;
    ctx.fillStyle = '#8a95a3';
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
    ctx.strokeStyle = '#1f2a37';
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
          ctx.fillStyle = '#c9d1db';
          ctx.fill();
        }
        ctx.strokeStyle = '#3b4654';
        ctx.lineWidth = (o.closed ? 2 : 4) * dpr;
        ctx.lineJoin = 'round';
        ctx.stroke();
      }
      if (w.start) this.drawMarker(ctx, px(w.start[0], w.start[1]), '#1a7f37', 'start', dpr, 'square');
      if (w.goal) {
        const [gx, gy] = px(w.goal[0], w.goal[1]);
        ctx.beginPath();
        ctx.arc(gx, gy, Math.max(6 * dpr, this.goalRadius * scale), 0, 2 * Math.PI);
        ctx.fillStyle = 'rgba(180, 35, 24, 0.15)';
        ctx.fill();
        ctx.strokeStyle = '#b42318';
        ctx.lineWidth = 2 * dpr;
        ctx.stroke();
        this.drawMarker(ctx, [gx, gy], '#b42318', 'goal', dpr, 'dot');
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
      const v = b[this.colorBy];
      ctx.strokeStyle = rampColor(v === null || v === undefined ? NaN : (v - lo) / span);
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
      ctx.fillStyle = '#111827';
      ctx.fill();
      ctx.strokeStyle = '#ffffff';
      ctx.lineWidth = 2 * dpr;
      ctx.stroke();
      if (Number.isFinite(d.vx) && Number.isFinite(d.vy) && (d.vx || d.vy)) {
        const [hx, hy] = px(d.x + d.vx * 0.5, d.y + d.vy * 0.5);
        ctx.strokeStyle = '#111827';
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
}
