// Geometry of the engine's map JSON for the scenario editor: an obstacle's outline, what lies
// under the pointer, moving a shape, tidy numbers. The engine's map reader and its flyability
// check (POST /api/v1/scenarios/check) judge a map; nothing here decides whether one is valid.

export const SNAP_M = 0.05;  // drawn coordinates land on a 5 cm grid: readable JSON, exact repeats

export const snap = (v) => Math.round(v / SNAP_M) * SNAP_M;
// Two decimals: the grid's precision, without float noise such as 0.30000000000000004.
export const tidy = (v) => Math.round(v * 100) / 100;

export function newMap() {
  return { arena_half_width_m: 4, start: [0, -3], goal: [0, 3], obstacles: [] };
}

// Outline of an obstacle as [[x, y], ...] and whether it is closed (rectangles always are).
export function outline(o) {
  if (o.type === 'polyline') return { points: o.points, closed: Boolean(o.closed) };
  const [cx, cy] = o.center;
  const [w, hgt] = o.size;
  const a = ((o.type === 'rotated_rect' ? o.angle_deg : 0) * Math.PI) / 180;
  const c = Math.cos(a);
  const s = Math.sin(a);
  const corners = [[-w / 2, -hgt / 2], [w / 2, -hgt / 2], [w / 2, hgt / 2], [-w / 2, hgt / 2]];
  return { points: corners.map(([x, y]) => [cx + x * c - y * s, cy + x * s + y * c]), closed: true };
}

function segmentDistance(p, a, b) {
  const dx = b[0] - a[0];
  const dy = b[1] - a[1];
  const len2 = dx * dx + dy * dy;
  const t = len2 > 0 ? Math.max(0, Math.min(1, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2)) : 0;
  return Math.hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
}

function insidePolygon(p, pts) {
  let inside = false;
  for (let i = 0, j = pts.length - 1; i < pts.length; j = i++) {
    const [xi, yi] = pts[i];
    const [xj, yj] = pts[j];
    if ((yi > p[1]) !== (yj > p[1]) && p[0] < ((xj - xi) * (p[1] - yi)) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

// Index of the topmost obstacle under `p` (inside a closed one, or within `tolerance_m` of an
// outline), or -1.
export function obstacleAt(map, p, tolerance_m) {
  for (let i = map.obstacles.length - 1; i >= 0; i--) {
    const { points, closed } = outline(map.obstacles[i]);
    if (closed && insidePolygon(p, points)) return i;
    const n = closed ? points.length : points.length - 1;
    for (let k = 0; k < n; k++) {
      if (segmentDistance(p, points[k], points[(k + 1) % points.length]) <= tolerance_m) return i;
    }
  }
  return -1;
}

// The obstacle moved by (dx, dy) metres.
export function moved(o, dx, dy) {
  if (o.type === 'polyline') return { ...o, points: o.points.map(([x, y]) => [tidy(x + dx), tidy(y + dy)]) };
  return { ...o, center: [tidy(o.center[0] + dx), tidy(o.center[1] + dy)] };
}

// A rectangle (or a rotated one at `angle_deg`) spanning two corners, or null when too thin.
export function rectFromCorners(a, b, angle_deg = null) {
  const w = tidy(Math.abs(b[0] - a[0]));
  const hgt = tidy(Math.abs(b[1] - a[1]));
  if (w < SNAP_M || hgt < SNAP_M) return null;
  const center = [tidy((a[0] + b[0]) / 2), tidy((a[1] + b[1]) / 2)];
  if (angle_deg === null) return { type: 'rect', center, size: [w, hgt] };
  return { type: 'rotated_rect', center, size: [w, hgt], angle_deg };
}

// The map's field an API error names ("map.start", "map.obstacles[2].size") as what to mark.
export function markOf(field) {
  const m = /^map\.(start|goal|obstacles\[(\d+)\])/.exec(field || '');
  if (!m) return null;
  if (m[1] === 'start' || m[1] === 'goal') return { kind: m[1] };
  return { kind: 'obstacle', index: Number(m[2]) };
}
