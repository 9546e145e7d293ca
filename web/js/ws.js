// WebSocket subscriptions: one socket per topic, so `since=` resumes each topic exactly (seqs
// are per topic). The WebSocket port comes from GET /api/v1/health (ws_port). A dropped socket
// reconnects with since=<last seq seen>, and the server replays what was missed from its store.
import { api, getToken } from './api.js';

let portPromise = null;
function wsPort() {
  if (!portPromise) {
    portPromise = api.health().then((h) => h.ws_port).catch((err) => {
      portPromise = null;  // ask again next time
      throw err;
    });
  }
  return portPromise;
}

const openSockets = new Set();
function publishState() {
  const el = document.getElementById('conn');
  if (!el) return;
  const subs = [...openSockets];
  const up = subs.filter((s) => s.state === 'open').length;
  el.classList.toggle('up', subs.length > 0 && up === subs.length);
  el.classList.toggle('down', subs.length > 0 && up < subs.length);
  // One wording on every page: a page that streams says whether its stream is up; a page of
  // stored data says that nothing streams (not "idle", which read as a stalled job).
  el.textContent = subs.length === 0 ? '● stored data' : up === subs.length ? '● live' : '● reconnecting';
  el.title = subs.length === 0 ? 'This page shows stored data; nothing is streaming.' : `WebSocket: ${up} of ${subs.length} streams open`;
}

// subscribe('run:7', {since: 0, onMessage(m) {...}}) -> {close(), opened: Promise}
// since: null for live messages only, a number to replay stored messages with seq > since first.
export function subscribe(topic, { since = null, onMessage, onOpen } = {}) {
  const sub = { topic, state: 'connecting', lastSeq: since, closed: false, ws: null, timer: null, retries: 0 };
  let resolveOpened;
  const opened = new Promise((r) => { resolveOpened = r; });
  openSockets.add(sub);
  publishState();

  async function connect() {
    let port;
    try {
      port = await wsPort();
    } catch {
      retry();
      return;
    }
    if (sub.closed) return;
    const params = new URLSearchParams({ topics: topic });
    if (sub.lastSeq !== null && sub.lastSeq !== undefined) params.set('since', String(sub.lastSeq));
    const token = getToken();
    if (token) params.set('token', token);
    const scheme = location.protocol === 'https:' ? 'wss' : 'ws';
    const ws = new WebSocket(`${scheme}://${location.hostname}:${port}/ws?${params}`);
    sub.ws = ws;
    ws.onopen = () => {
      // Closing a socket that is still connecting makes the browser log an error; close it
      // here instead when the page was left meanwhile.
      if (sub.closed) {
        ws.close(1000);
        return;
      }
      sub.state = 'open';
      sub.retries = 0;
      publishState();
      resolveOpened(true);
      if (onOpen) onOpen();
    };
    ws.onmessage = (ev) => {
      let m;
      try { m = JSON.parse(ev.data); } catch { return; }
      if (typeof m.seq === 'number') {
        // A resumed socket may repeat what the last one delivered: skip what we have.
        if (sub.lastSeq !== null && m.seq <= sub.lastSeq && m.type !== 'lagged') return;
        sub.lastSeq = m.seq;
      }
      if (!sub.closed && onMessage) onMessage(m);
    };
    ws.onerror = () => { /* onclose follows and retries */ };
    ws.onclose = () => {
      sub.ws = null;
      if (sub.closed) return;
      sub.state = 'closed';
      publishState();
      retry();
    };
  }

  function retry() {
    if (sub.closed) return;
    const delay = Math.min(5000, 250 * 2 ** sub.retries++);
    sub.timer = setTimeout(connect, delay);
  }

  connect();
  return {
    opened,
    close() {
      sub.closed = true;
      clearTimeout(sub.timer);
      if (sub.ws && sub.ws.readyState === WebSocket.OPEN) sub.ws.close(1000);
      openSockets.delete(sub);
      publishState();
      resolveOpened(false);
    },
  };
}

// Resolves when the socket is open or after `ms`, whichever comes first (a page still loads its
// history when the WebSocket port is unreachable).
export function openedOrTimeout(sub, ms = 1500) {
  return Promise.race([sub.opened, new Promise((r) => setTimeout(() => r(false), ms))]);
}
