// The REST client for /api/v1. Every failure becomes an ApiError carrying the API's
// {"error": {"code", "message", "field"}} so forms can put the message next to the field.

const BASE = '/api/v1';
const TOKEN_KEY = 'artiqn.token';

export class ApiError extends Error {
  constructor(status, code, message, field) {
    super(message);
    this.status = status;
    this.code = code;
    this.field = field || null;
  }
}

export function getToken() {
  try { return localStorage.getItem(TOKEN_KEY) || ''; } catch { return ''; }
}
export function setToken(token) {
  try {
    if (token) localStorage.setItem(TOKEN_KEY, token);
    else localStorage.removeItem(TOKEN_KEY);
  } catch { /* private mode: the token lives for this page only */ }
}

export async function request(path, { method = 'GET', body, signal } = {}) {
  const headers = {};
  const token = getToken();
  if (token) headers.Authorization = `Bearer ${token}`;
  let payload;
  if (body !== undefined) {
    headers['Content-Type'] = 'application/json';
    payload = JSON.stringify(body);
  } else if (method !== 'GET' && method !== 'DELETE') {
    payload = '';  // httplib waits for a body on POST without Content-Length
  }
  let res;
  try {
    res = await fetch(BASE + path, { method, headers, body: payload, signal });
  } catch (err) {
    if (err.name === 'AbortError') throw err;
    throw new ApiError(0, 'network', `cannot reach the server (${err.message})`, null);
  }
  const text = await res.text();
  let data = null;
  if (text) {
    try { data = JSON.parse(text); } catch { data = text; }
  }
  if (!res.ok) {
    const e = data && data.error ? data.error : {};
    throw new ApiError(res.status, e.code || 'http_' + res.status, e.message || `HTTP ${res.status}`, e.field);
  }
  return data;
}

const q = (params) => {
  const s = new URLSearchParams();
  for (const [k, v] of Object.entries(params || {})) if (v !== undefined && v !== null && v !== '') s.set(k, v);
  const text = s.toString();
  return text ? '?' + text : '';
};

export const api = {
  health: () => request('/health'),
  runs: (params) => request('/runs' + q(params)),
  run: (id) => request(`/runs/${id}`),
  deleteRun: (id) => request(`/runs/${id}`, { method: 'DELETE' }),
  annotateRun: (id, annotation) => request(`/runs/${id}`, { method: 'PATCH', body: annotation }),
  tags: () => request('/tags'),
  scenarios: () => request('/scenarios'),
  scenario: (name) => request(`/scenarios/${encodeURIComponent(name)}`),
  saveScenario: (name, map) => request('/scenarios', { method: 'POST', body: { name, map } }),
  updateScenario: (name, change) => request(`/scenarios/${encodeURIComponent(name)}`, { method: 'PATCH', body: change }),
  deleteScenario: (name) => request(`/scenarios/${encodeURIComponent(name)}`, { method: 'DELETE' }),
  checkScenario: (map) => request('/scenarios/check', { method: 'POST', body: { map } }),
  metrics: (id, keys, maxPoints, since) =>
    request(`/runs/${id}/metrics` + q({ keys: keys.join(','), max_points: maxPoints, since })),
  episodes: (id, limit, offset) => request(`/runs/${id}/episodes` + q({ limit, offset })),
  trajectory: (id, episode) => request(`/runs/${id}/trajectory` + q({ episode })),
  report: (id) => request(`/runs/${id}/report`),
  compare: (ids) => request('/compare' + q({ runs: ids.join(',') })),
  sweeps: (limit = 100) => request('/sweeps' + q({ limit })),
  sweep: (id) => request(`/sweeps/${id}`),
  cancelSweep: (id) => request(`/sweeps/${id}/cancel`, { method: 'POST' }),
  jobs: (limit = 500) => request('/jobs' + q({ limit })),
  launch: (body) => request('/jobs', { method: 'POST', body }),
  resume: (runId) => request(`/runs/${runId}/resume`, { method: 'POST' }),
  cancel: (jobId) => request(`/jobs/${jobId}/cancel`, { method: 'POST' }),
  command: (jobId, op, value) =>
    request(`/jobs/${jobId}/command`, { method: 'POST', body: value === undefined ? { op } : { op, value } }),
};

// The newest job of a run (cancel and flight commands address jobs, the pages address runs).
export async function jobOfRun(runId) {
  const { jobs } = await api.jobs(500);
  return jobs.find((j) => j.run_id === runId) || null;
}

// Every page of a run's episodes, at most `cap` of the newest (a very long training has more
// episodes than a plot needs; its rates then start where the fetched window starts).
export async function allEpisodes(runId, total = null, cap = 20000) {
  const page = 10000;
  let offset = total && total > cap ? total - cap : 0;
  const out = [];
  for (;;) {
    const { episodes } = await api.episodes(runId, page, offset);
    out.push(...episodes);
    if (episodes.length < page || out.length >= cap) break;
    offset += episodes.length;
  }
  return out;
}
