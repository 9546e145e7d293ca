// Entry point: routes, the top bar, the token prompt.
import { startRouter } from './router.js';
import { getToken, setToken } from './api.js';
import { mountRuns } from './views/runs.js';
import { mountLaunch } from './views/launch.js';
import { mountRun } from './views/run.js';
import { mountReplay } from './views/replay.js';
import { mountCompare } from './views/compare.js';
import { mountScenarios } from './views/scenarios.js';
import { mountSweeps } from './views/sweeps.js';
import { mountSweep } from './views/sweep.js';
import { loadApiSchema } from './api_schema.js';

const id = (s) => (/^[1-9][0-9]{0,17}$/.test(s) ? Number(s) : null);

const routes = [
  { name: 'runs', match: (p) => (p.length === 1 && p[0] === 'runs' ? {} : null), mount: mountRuns },
  { name: 'launch', match: (p) => (p.length === 1 && p[0] === 'launch' ? {} : null), mount: mountLaunch },
  { name: 'compare', match: (p) => (p.length === 1 && p[0] === 'compare' ? {} : null), mount: mountCompare },
  { name: 'scenarios', match: (p) => (p.length === 1 && p[0] === 'scenarios' ? {} : null), mount: mountScenarios },
  { name: 'sweeps', match: (p) => (p.length === 1 && p[0] === 'sweeps' ? {} : null), mount: mountSweeps },
  { name: 'sweeps', match: (p) => (p.length === 2 && p[0] === 'sweeps' && id(p[1]) ? { id: id(p[1]) } : null), mount: mountSweep },
  { name: 'runs', match: (p) => (p.length === 2 && p[0] === 'runs' && id(p[1]) ? { id: id(p[1]) } : null), mount: mountRun },
  {
    name: 'runs',
    match: (p) => (p.length === 3 && p[0] === 'runs' && id(p[1]) && p[2] === 'replay' ? { id: id(p[1]) } : null),
    mount: mountReplay,
  },
];

function highlightNav(name) {
  for (const a of document.querySelectorAll('[data-nav]')) a.classList.toggle('active', a.dataset.nav === name);
}

document.getElementById('token-button').addEventListener('click', () => {
  // A server listening beyond loopback needs a bearer token for launches, deletes and commands.
  const value = window.prompt('Bearer token for this server (empty to clear):', getToken());
  if (value !== null) setToken(value.trim());
});

// The forms' limits, enums and statuses come from the API's own document: load it before the
// first view mounts.
loadApiSchema()
  .then(() => startRouter(routes, document.getElementById('view'), (name) => highlightNav(name)))
  .catch((err) => {
    document.getElementById('view').textContent = `Cannot reach the API: ${err.message}`;
  });
