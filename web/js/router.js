// Hash routes, so every view has an address that can be bookmarked and shared:
//   #/runs  #/launch[?kind=eval]  #/runs/ID  #/runs/ID/replay?episode=N  #/compare?runs=1,2
//   #/sweeps  #/sweeps/ID[?x=&y=&metric=]
// A view is a function mount(container, params) returning a cleanup function (or nothing).

export function parseHash(hash) {
  const raw = (hash || '').replace(/^#/, '') || '/runs';
  const [path, query = ''] = raw.split('?');
  const parts = path.split('/').filter(Boolean);
  return { parts, query: new URLSearchParams(query), path };
}

export function startRouter(routes, container, onRoute) {
  let cleanup = null;
  let generation = 0;

  async function render() {
    const { parts, query, path } = parseHash(location.hash);
    if (!location.hash) {
      history.replaceState(null, '', '#/runs');
    }
    let match = null;
    for (const r of routes) {
      const params = r.match(parts);
      if (params) {
        match = { route: r, params: { ...params, query } };
        break;
      }
    }
    if (cleanup) {
      try { cleanup(); } catch (err) { console.warn('view cleanup failed', err); }
      cleanup = null;
    }
    const mine = ++generation;
    container.replaceChildren();
    window.scrollTo(0, 0);
    if (onRoute) onRoute(match ? match.route.name : null, path);
    if (!match) {
      container.textContent = `No page at #${path}.`;
      return;
    }
    const result = await match.route.mount(container, match.params);
    if (mine !== generation) {
      // The address changed while the view was loading: drop what it set up.
      if (typeof result === 'function') result();
      return;
    }
    cleanup = typeof result === 'function' ? result : null;
  }

  window.addEventListener('hashchange', render);
  render();
}

// A query as readable text: commas, colons and tildes stay as typed (runs=1,2 rather than
// runs=1%2C2); everything else is percent-encoded.
export function queryText(params) {
  return [...params.entries()].map(([k, v]) => `${encodeURIComponent(k)}=${encodeURIComponent(v).replace(/%2C/gi, ',').replace(/%3A/gi, ':')}`).join('&');
}

// Rewrites the query of the address for the view at `path`, keeping its path: a view records
// the reader's zoom, hidden series or replay position there, so the address can be shared.
// history.replaceState adds no history entry and fires no hashchange, so nothing re-renders.
// Does nothing (returns false) once the address has moved to another page.
export function replaceQuery(path, params) {
  if (parseHash(location.hash).path !== path) return false;
  const q = queryText(params);
  const next = `#${path}${q ? `?${q}` : ''}`;
  if (next !== location.hash) history.replaceState(history.state, '', next);
  return true;
}
