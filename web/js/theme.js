// The page's colours are CSS custom properties (css/app.css: light, and dark under
// prefers-color-scheme: dark). What is drawn on a canvas (uPlot's axes and grid, the arena)
// cannot use CSS, so it reads the same properties here, and redraws when the system theme
// changes: onThemeChange() tells every listener.

const media = typeof matchMedia === 'function' ? matchMedia('(prefers-color-scheme: dark)') : null;
const listeners = new Set();
let cache = new Map();

if (media) {
  media.addEventListener('change', () => {
    cache = new Map();  // the properties now resolve to the other theme's values
    for (const f of [...listeners]) f();
  });
}

// The value of a colour property (e.g. '--fg') on the root element, as the theme sets it.
export function cssColor(name) {
  if (cache.has(name)) return cache.get(name);
  const v = getComputedStyle(document.documentElement).getPropertyValue(name).trim();
  if (v) cache.set(name, v);  // not an empty value: the stylesheet may still be loading
  return v;
}

// Returns the function that stops listening.
export function onThemeChange(f) {
  listeners.add(f);
  return () => listeners.delete(f);
}

// [r, g, b, a] (0-255, alpha 0-1) of '#rgb', '#rrggbb', 'rgb(...)' or 'rgba(...)'; null otherwise.
export function parseColor(text) {
  const s = String(text || '').trim();
  let m = /^#([0-9a-f]{3})$/i.exec(s);
  if (m) return [...m[1]].map((c) => parseInt(c + c, 16)).concat(1);
  m = /^#([0-9a-f]{6})$/i.exec(s);
  if (m) return [0, 2, 4].map((i) => parseInt(m[1].slice(i, i + 2), 16)).concat(1);
  m = /^rgba?\(\s*([\d.]+)[\s,]+([\d.]+)[\s,]+([\d.]+)(?:\s*[,/]\s*([\d.]+%?))?\s*\)$/i.exec(s);
  if (!m) return null;
  const a = m[4] === undefined ? 1 : m[4].endsWith('%') ? Number(m[4].slice(0, -1)) / 100 : Number(m[4]);
  return [Number(m[1]), Number(m[2]), Number(m[3]), a];
}

// WCAG relative luminance of [r, g, b].
export function luminance([r, g, b]) {
  const lin = (v) => {
    const c = v / 255;
    return c <= 0.03928 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
  };
  return 0.2126 * lin(r) + 0.7152 * lin(g) + 0.0722 * lin(b);
}

export function contrast(a, b) {
  const [hi, lo] = [luminance(a), luminance(b)].sort((x, y) => y - x);
  return (hi + 0.05) / (lo + 0.05);
}

// A colour chosen for a white card, made readable on the current card: unchanged in the light
// theme; in the dark one mixed towards the text colour until it stands out from the card by
// 3:1 (WCAG's contrast for lines and marks). Alpha is kept, so faint lines stay faint.
export function ink(colour) {
  const c = parseColor(colour);
  const bg = parseColor(cssColor('--panel'));
  if (!c || !bg || luminance(bg) > 0.3) return colour;
  const fg = parseColor(cssColor('--fg')) || [255, 255, 255];
  let mixed = c;
  for (let f = 0.1; contrast(mixed, bg) < 3 && f <= 1.001; f += 0.1) {
    mixed = [0, 1, 2].map((k) => Math.round(c[k] + f * (fg[k] - c[k])));
  }
  return c[3] < 1 ? `rgba(${mixed[0]}, ${mixed[1]}, ${mixed[2]}, ${c[3]})` : `rgb(${mixed[0]}, ${mixed[1]}, ${mixed[2]})`;
}
