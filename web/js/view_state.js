// The reader's view in the address, so a copied link opens the page as it was left: the x zoom
// of each plot, the series toggled off in its legend, any setting a view adds (the plot prefs,
// the replay step). Written with history.replaceState (router.js replaceQuery) at most once per
// WRITE_MS while the reader zooms, toggles or scrubs; read once when the view mounts.
//
//   zoom=return~rates:120:480,risk-time:3.5:9   plots (by data-plot id) and their x window
//   off=return:1,heldout:2:4                    plots and their hidden series (1 = first after x);
//                                               "compare-return:" = all shown, where some start hidden
import { parseHash, replaceQuery } from './router.js';

const WRITE_MS = 150;

// Six significant digits: short links, and well below a pixel of any plot's width.
const num = (v) => String(Number(v.toPrecision(6)));

function parseZoom(text) {
  const out = new Map();
  for (const group of String(text || '').split(',')) {
    const parts = group.split(':');
    if (parts.length !== 3) continue;
    const [min, max] = [Number(parts[1]), Number(parts[2])];
    if (!(parts[1] !== '' && parts[2] !== '' && Number.isFinite(min) && Number.isFinite(max) && min < max)) continue;
    for (const id of parts[0].split('~')) if (id) out.set(id, [min, max]);
  }
  return out;
}

// Plots with the same window (plots zoom together when they share a cursor) are written once.
function zoomText(zooms) {
  const groups = new Map();
  for (const [id, [min, max]] of zooms) {
    const key = `${num(min)}:${num(max)}`;
    groups.set(key, [...(groups.get(key) || []), id]);
  }
  return [...groups].map(([range, ids]) => `${ids.join('~')}:${range}`).join(',');
}

function parseOff(text) {
  const out = new Map();
  for (const group of String(text || '').split(',')) {
    const [id, ...rest] = group.split(':');
    if (!id || !rest.length) continue;
    out.set(id, new Set(rest.filter((s) => /^[1-9]\d{0,3}$/.test(s)).map(Number)));
  }
  return out;
}

function offText(hidden) {
  return [...hidden].map(([id, set]) => [id, ...[...set].sort((a, b) => a - b)].join(':')).join(',');
}

const sameSet = (a, b) => a.size === b.size && [...a].every((v) => b.has(v));

// The link state of the view mounted at the current address. `query` is the address' query
// when the view mounted (URLSearchParams); destroy() stops any pending write.
export function linkedView(query) {
  const path = parseHash(location.hash).path;
  const pendingZoom = parseZoom(query.get('zoom'));  // applied once, when each plot has data
  const zooms = new Map();
  const hidden = parseOff(query.get('off'));
  const values = new Map();  // other keys: step, smooth, ...
  const providers = [];
  let timer = null;

  function write() {
    timer = null;
    const { path: now, query: q } = parseHash(location.hash);
    if (now !== path) return;  // the reader has gone to another page meanwhile
    // A window still waiting for its plot's data stays in the address.
    const params = { zoom: zoomText(new Map([...pendingZoom, ...zooms])) || null, off: offText(hidden) || null };
    for (const f of providers) Object.assign(params, f());
    for (const [k, v] of values) params[k] = v;
    for (const [k, v] of Object.entries(params)) {
      if (v === null || v === undefined) q.delete(k); else q.set(k, String(v));
    }
    replaceQuery(path, q);
  }
  const changed = () => { if (!timer) timer = setTimeout(write, WRITE_MS); };

  return {
    query,
    changed,
    // A value of this view in the address (null removes it).
    set(key, value) {
      const v = value === null || value === undefined ? null : String(value);
      if (values.get(key) === v) return;
      values.set(key, v);
      changed();
    },
    // Keys computed at every write (the plot prefs): their values join any change.
    provide(f) { providers.push(f); },
    // The link state of one plot, by its data-plot id.
    plot(id) {
      return {
        // The x window the link asked for, once (a plot made again later starts at full range).
        takeZoom() {
          const z = pendingZoom.get(id) || null;
          pendingZoom.delete(id);
          return z;
        },
        pendingZoom: () => pendingZoom.has(id),
        setZoom(range) {
          if (range && !(Number.isFinite(range[0]) && Number.isFinite(range[1]) && range[0] < range[1])) return;
          const old = zooms.get(id);
          if (!range) {
            if (!old) return;
            zooms.delete(id);
          } else {
            if (old && num(old[0]) === num(range[0]) && num(old[1]) === num(range[1])) return;
            zooms.set(id, [range[0], range[1]]);
          }
          changed();
        },
        // The series hidden by the link or by the reader so far (null: as the plot starts).
        hidden: () => hidden.get(id) || null,
        setHidden(set, defaults) {
          const old = hidden.get(id);
          const next = sameSet(set, defaults) ? undefined : new Set(set);
          if ((!old && !next) || (old && next && sameSet(old, next))) return;
          if (next) hidden.set(id, next); else hidden.delete(id);
          changed();
        },
      };
    },
    destroy() {
      clearTimeout(timer);
      timer = null;
    },
  };
}
