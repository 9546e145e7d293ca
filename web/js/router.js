// Hash routes, so every view has an address that can be bookmarked and shared:
//   #/runs  #/launch[?kind=eval]  #/runs/ID  #/runs/ID/replay?episode=N  #/compare?runs=1,2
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
