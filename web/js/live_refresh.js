// Keeps a page's data fresh while something it shows is still running: `load()` is called again
// every `everyMs` while `isLive()` says so, and soon after every message on the `jobs` WebSocket
// topic (a run queued, started or ended), so a status change shows at once and the progress
// bars move between events. One load at a time: a refresh asked for meanwhile runs once more
// when the current one ends, so the page always ends up showing the latest state.
import { subscribe } from './ws.js';
import { toast } from './dom.js';

// -> {refresh(): Promise, soon(ms), close()}
export function liveRefresh(load, { isLive, everyMs = 2000 } = {}) {
  const s = { inflight: null, again: false, closed: false, debounce: null };

  function refresh() {
    if (s.closed) return Promise.resolve();
    if (s.inflight) {
      s.again = true;
      return s.inflight;
    }
    s.inflight = (async () => {
      try {
        await load();
      } catch (err) {
        if (!s.closed) toast(err.message, { error: true });
      } finally {
        s.inflight = null;
      }
      if (s.again && !s.closed) {
        s.again = false;
        await refresh();
      }
    })();
    return s.inflight;
  }

  function soon(ms = 250) {
    clearTimeout(s.debounce);
    s.debounce = setTimeout(refresh, ms);
  }

  const sub = subscribe('jobs', {
    onOpen: () => soon(50),  // catch up on what happened while the socket was down
    onMessage: () => soon(300),
  });
  const poll = setInterval(() => { if (isLive()) refresh(); }, everyMs);

  return {
    refresh,
    soon,
    close() {
      s.closed = true;
      sub.close();
      clearInterval(poll);
      clearTimeout(s.debounce);
    },
  };
}
