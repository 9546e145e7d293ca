// The scenario library beside the editor: every saved scenario with open, rename, delete, and
// an evaluation or a simulated flight on it in one click (with the model and episodes below).
import { h, toast } from '../dom.js';
import { api } from '../api.js';
import { when } from '../format.js';
import { errorText } from './scenario_check.js';

const DEFAULT_MODEL = 'models/iqn-s1.model';

// A run id ("12") or a models/NAME.model file, as the API takes a model.
function modelRef(text) {
  const t = text.trim();
  return /^[1-9][0-9]{0,15}$/.test(t) ? Number(t) : t;
}

export function libraryPanel() {
  const lib = {
    listBody: h('tbody'),
    model: h('input', { type: 'text', value: DEFAULT_MODEL, 'aria-label': 'model for evaluations and flights', 'data-testid': 'scenario-model' }),
    episodes: h('input', { type: 'number', value: '20', min: '1', max: '1000', class: 'narrow', 'aria-label': 'episodes per agent', 'data-testid': 'scenario-episodes' }),
    launchStatus: h('div', { class: 'field-error', role: 'alert', 'data-testid': 'scenario-launch-error' }),
  };
  lib.el = h('section', { class: 'panel scenario-library', 'aria-label': 'library' },
    h('h2', {}, 'Library'),
    h('div', { class: 'table-wrap' }, h('table', { class: 'runs', 'data-testid': 'scenario-list' },
      h('thead', {}, h('tr', {}, h('th', {}, 'name'), h('th', {}, 'obstacles'), h('th', {}, 'updated'), h('th', {}, ''))), lib.listBody)),
    h('h3', {}, 'Evaluate or fly a saved scenario'),
    h('div', { class: 'field' }, h('label', {}, 'Model'), h('div', { class: 'control' }, lib.model,
      h('span', { class: 'hint' }, 'An IQN training run\'s id, or a models/NAME.model file on the server.'))),
    h('div', { class: 'field' }, h('label', {}, 'Episodes'), h('div', { class: 'control' }, lib.episodes,
      h('span', { class: 'hint' }, 'Per agent, for evaluations (every episode flies the same map).'))),
    lib.launchStatus);
  return lib;
}

// sc: the page's state (scenarios.js); its `opened` and name input follow a rename or delete.
export async function refreshLibrary(sc) {
  const { listBody } = sc.lib;
  let scenarios = [];
  try {
    ({ scenarios } = await api.scenarios());
  } catch (err) {
    listBody.replaceChildren(h('tr', {}, h('td', { colspan: 4, class: 'field-error' }, errorText(err))));
    return;
  }
  if (!sc.alive) return;
  listBody.replaceChildren(...(scenarios.length ? scenarios.map((s) => libraryRow(sc, s))
    : [h('tr', {}, h('td', { colspan: 4, class: 'muted' }, 'No saved scenarios yet: draw one and save it.'))]));
}

function libraryRow(sc, s) {
  const nameCell = h('td', {}, h('a', { href: `#/scenarios?open=${encodeURIComponent(s.name)}`, 'data-testid': 'scenario-open' }, s.name));
  const renameButton = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-rename' }, 'Rename');
  const deleteButton = h('button', { type: 'button', class: 'small danger', 'data-testid': 'scenario-delete' }, 'Delete');
  const evalButton = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-eval' }, 'Evaluate');
  const flyButton = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-fly' }, 'Fly');
  const tr = h('tr', { 'data-scenario': s.name }, nameCell, h('td', { class: 'num' }, String(s.obstacles)),
    h('td', { class: 'small muted' }, when(s.updated_at)),
    h('td', {}, h('div', { class: 'scenario-actions' }, evalButton, flyButton, renameButton, deleteButton)));
  renameButton.addEventListener('click', () => startRename(sc, s, nameCell));
  wireDelete(sc, s, deleteButton);
  evalButton.addEventListener('click', () => launchOn(sc, s, 'eval'));
  flyButton.addEventListener('click', () => launchOn(sc, s, 'flight'));
  return tr;
}

// The name cell becomes a small form; Escape gives it back unchanged.
function startRename(sc, s, nameCell) {
  const input = h('input', { type: 'text', value: s.name, maxlength: '64', 'aria-label': `new name for ${s.name}`, 'data-testid': 'scenario-rename-input' });
  const ok = h('button', { type: 'submit', class: 'small primary', 'data-testid': 'scenario-rename-ok' }, 'OK');
  const error = h('span', { class: 'field-error', role: 'alert' });
  const form = h('form', { class: 'row' }, input, ok, error);
  form.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    try {
      await api.updateScenario(s.name, { name: input.value.trim() });
      if (sc.opened === s.name) { sc.opened = input.value.trim(); sc.ui.nameInput.value = sc.opened; }
      toast(`Renamed ${s.name} to ${input.value.trim()}`);
      refreshLibrary(sc);
    } catch (err) {
      error.textContent = errorText(err);
    }
  });
  input.addEventListener('keydown', (ev) => { if (ev.key === 'Escape') refreshLibrary(sc); });
  nameCell.replaceChildren(form);
  input.focus();
  input.select();
}

// Two clicks delete: the first asks, the second (within 4 s) does it.
function wireDelete(sc, s, deleteButton) {
  let armed = null;
  deleteButton.addEventListener('click', async () => {
    if (!armed) {
      deleteButton.textContent = 'Confirm delete';
      armed = setTimeout(() => { armed = null; deleteButton.textContent = 'Delete'; }, 4000);
      return;
    }
    clearTimeout(armed);
    try {
      await api.deleteScenario(s.name);
      if (sc.opened === s.name) sc.opened = null;
      toast(`Deleted ${s.name} (runs keep their copy of its map)`);
      refreshLibrary(sc);
    } catch (err) {
      toast(errorText(err), { error: true });
    }
  });
}

async function launchOn(sc, s, kind) {
  const { model, episodes, launchStatus } = sc.lib;
  launchStatus.textContent = '';
  const config = kind === 'eval'
    ? { iqn: modelRef(model.value), scenario: s.name, episodes: Number(episodes.value) }
    : { model: modelRef(model.value), drone: 'sim', scenario: s.name };
  try {
    const res = await api.launch({ kind, name: `${kind === 'eval' ? 'evaluate' : 'fly'} ${s.name}`, config });
    toast(`Job ${res.id} queued: run ${res.run_id}`);
    location.hash = `#/runs/${res.run_id}`;
  } catch (err) {
    launchStatus.textContent = errorText(err);
  }
}
