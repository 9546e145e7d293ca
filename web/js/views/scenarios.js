// #/scenarios[?open=NAME] : the scenario editor and library. Draw obstacles (rectangles, rotated
// rectangles, polylines) on the arena, place start and goal; every edit is checked by the
// engine's own map reader (POST /api/v1/scenarios/check) and what it refuses is named and marked.
// Save into the library (SQLite, the same map JSON the engine loads), open, rename, delete, and
// launch an evaluation or a simulated flight on a saved scenario in one click.
import { h, toast } from '../dom.js';
import { api, ApiError } from '../api.js';
import { when } from '../format.js';
import { ScenarioCanvas } from '../scenario_canvas.js';
import { newMap, markOf } from '../scenario_geometry.js';

const TOOLS = [
  ['select', 'Select / move', 'Click an obstacle, the start or the goal; drag to move it'],
  ['rect', 'Rectangle', 'Drag from corner to corner'],
  ['rotated_rect', 'Rotated rectangle', 'Drag from corner to corner; it takes the angle beside'],
  ['polyline', 'Polyline', 'Click each point; double-click or Enter ends the line, Escape drops it'],
  ['start', 'Start', 'Click where the drone takes off'],
  ['goal', 'Goal', 'Click where it should fly to'],
];

const DEFAULT_MODEL = 'models/iqn-s1.model';

function errorText(err) {
  if (err instanceof ApiError) return err.field ? `${err.field}: ${err.message}` : err.message;
  return String(err);
}

// A run id ("12") or a models/NAME.model file, as the API takes a model.
function modelRef(text) {
  const t = text.trim();
  return /^[1-9][0-9]{0,15}$/.test(t) ? Number(t) : t;
}

export async function mountScenarios(container, { query }) {
  let map = newMap();
  let opened = null;  // the library name the editor holds, when it came from there
  let checkTimer = null;
  let checkSeq = 0;
  let alive = true;

  const canvasEl = h('canvas', { class: 'scenario-canvas', tabindex: '0', 'data-testid': 'scenario-canvas',
    'aria-label': 'Arena: draw obstacles with the chosen tool; Delete removes the selected one' });
  const check = h('div', { class: 'scenario-check', role: 'status', 'data-testid': 'scenario-check' }, 'Checking…');
  const json = h('textarea', { rows: 10, spellcheck: 'false', 'data-testid': 'scenario-json', 'aria-label': 'map JSON' });
  const jsonError = h('span', { class: 'field-error', role: 'alert', 'data-testid': 'scenario-json-error' });
  const selection = h('span', { class: 'muted small', 'data-testid': 'scenario-selection' }, 'nothing selected');
  const angle = h('input', { type: 'number', value: '30', step: '5', min: '-180', max: '180', class: 'narrow', 'aria-label': 'angle in degrees', 'data-testid': 'scenario-angle' });
  const closed = h('input', { type: 'checkbox', 'data-testid': 'scenario-closed' });
  const finish = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-finish' }, 'Finish line');
  const remove = h('button', { type: 'button', class: 'small', disabled: true, 'data-testid': 'scenario-delete-obstacle' }, 'Delete obstacle');
  const fresh = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-new' }, 'New map');
  const toolButtons = TOOLS.map(([tool, label, hint]) => h('button', {
    type: 'button', class: 'small tool', title: hint, 'aria-pressed': tool === 'select' ? 'true' : 'false', 'data-tool': tool,
    'data-testid': `tool-${tool}`,
  }, label));
  const nameInput = h('input', { type: 'text', maxlength: '64', placeholder: 'corridor-1', 'aria-label': 'scenario name', 'data-testid': 'scenario-name' });
  const nameError = h('span', { class: 'field-error', role: 'alert', 'data-testid': 'scenario-name-error' });
  const save = h('button', { type: 'submit', class: 'primary', 'data-testid': 'scenario-save' }, 'Save to library');
  const saveForm = h('form', { class: 'row scenario-save', novalidate: true }, nameInput, save, nameError);
  const listBody = h('tbody');
  const model = h('input', { type: 'text', value: DEFAULT_MODEL, 'aria-label': 'model for evaluations and flights', 'data-testid': 'scenario-model' });
  const episodes = h('input', { type: 'number', value: '20', min: '1', max: '1000', class: 'narrow', 'aria-label': 'episodes per agent', 'data-testid': 'scenario-episodes' });
  const launchStatus = h('div', { class: 'field-error', role: 'alert', 'data-testid': 'scenario-launch-error' });

  const editor = new ScenarioCanvas(canvasEl, {
    onEdit: (m) => { map = m; changed(); },
    onSelect: (what) => {
      remove.disabled = typeof what !== 'number';
      const o = typeof what === 'number' ? map.obstacles[what] : null;
      selection.textContent = what === null ? 'nothing selected'
        : o ? `obstacles[${what}]: ${o.type.replace('_', ' ')}${o.type === 'rotated_rect' ? ` at ${o.angle_deg}°` : ''}` : what;
      if (o && o.type === 'rotated_rect') angle.value = String(o.angle_deg);
    },
  });

  function setTool(tool) {
    for (const b of toolButtons) b.setAttribute('aria-pressed', b.dataset.tool === tool ? 'true' : 'false');
    editor.setTool(tool);
  }

  // Every change: the JSON view follows, and the engine judges the map (debounced; only the
  // answer to the newest map is shown).
  function changed() {
    json.value = JSON.stringify(map, null, 2);
    jsonError.textContent = '';
    clearTimeout(checkTimer);
    check.className = 'scenario-check';
    check.dataset.state = 'pending';
    check.dataset.field = '';
    check.textContent = 'Checking…';
    checkTimer = setTimeout(runCheck, 200);
  }

  async function runCheck() {
    const mine = ++checkSeq;
    try {
      const res = await api.checkScenario(map);
      if (!alive || mine !== checkSeq) return;
      check.className = 'scenario-check ok';
      check.dataset.state = 'ok';
      check.textContent = `Flyable: start and goal are clear, ${res.obstacles} obstacle${res.obstacles === 1 ? '' : 's'}.`;
      editor.setMark(null);
    } catch (err) {
      if (!alive || mine !== checkSeq) return;
      check.className = 'scenario-check bad';
      check.dataset.state = 'bad';
      check.dataset.field = err.field || '';
      check.textContent = `Not flyable: ${errorText(err)}`;
      editor.setMark(markOf(err.field));
    }
  }

  function load(newMapValue, name) {
    map = newMapValue;
    opened = name;
    nameInput.value = name || '';
    nameError.textContent = '';
    editor.select(null);
    editor.setMap(map);
    changed();
  }

  async function refreshList() {
    let scenarios = [];
    try {
      ({ scenarios } = await api.scenarios());
    } catch (err) {
      listBody.replaceChildren(h('tr', {}, h('td', { colspan: 4, class: 'field-error' }, errorText(err))));
      return;
    }
    if (!alive) return;
    listBody.replaceChildren(...(scenarios.length ? scenarios.map(row)
      : [h('tr', {}, h('td', { colspan: 4, class: 'muted' }, 'No saved scenarios yet: draw one and save it.'))]));
  }

  function row(s) {
    const nameCell = h('td', {}, h('a', { href: `#/scenarios?open=${encodeURIComponent(s.name)}`, 'data-testid': 'scenario-open' }, s.name));
    const renameButton = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-rename' }, 'Rename');
    const deleteButton = h('button', { type: 'button', class: 'small danger', 'data-testid': 'scenario-delete' }, 'Delete');
    const evalButton = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-eval' }, 'Evaluate');
    const flyButton = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-fly' }, 'Fly');
    const tr = h('tr', { 'data-scenario': s.name }, nameCell, h('td', { class: 'num' }, String(s.obstacles)),
      h('td', { class: 'small muted' }, when(s.updated_at)),
      h('td', {}, h('div', { class: 'scenario-actions' }, evalButton, flyButton, renameButton, deleteButton)));
    renameButton.addEventListener('click', () => {
      const input = h('input', { type: 'text', value: s.name, maxlength: '64', 'aria-label': `new name for ${s.name}`, 'data-testid': 'scenario-rename-input' });
      const ok = h('button', { type: 'submit', class: 'small primary', 'data-testid': 'scenario-rename-ok' }, 'OK');
      const error = h('span', { class: 'field-error', role: 'alert' });
      const form = h('form', { class: 'row' }, input, ok, error);
      form.addEventListener('submit', async (ev) => {
        ev.preventDefault();
        try {
          await api.updateScenario(s.name, { name: input.value.trim() });
          if (opened === s.name) { opened = input.value.trim(); nameInput.value = opened; }
          toast(`Renamed ${s.name} to ${input.value.trim()}`);
          refreshList();
        } catch (err) {
          error.textContent = errorText(err);
        }
      });
      input.addEventListener('keydown', (ev) => { if (ev.key === 'Escape') refreshList(); });
      nameCell.replaceChildren(form);
      input.focus();
      input.select();
    });
    // Two clicks delete: the first asks, the second (within 4 s) does it.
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
        if (opened === s.name) opened = null;
        toast(`Deleted ${s.name} (runs keep their copy of its map)`);
        refreshList();
      } catch (err) {
        toast(errorText(err), { error: true });
      }
    });
    const launch = async (kind) => {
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
    };
    evalButton.addEventListener('click', () => launch('eval'));
    flyButton.addEventListener('click', () => launch('flight'));
    return tr;
  }

  saveForm.addEventListener('submit', async (ev) => {
    ev.preventDefault();
    nameError.textContent = '';
    const name = nameInput.value.trim();
    save.disabled = true;
    try {
      if (opened && opened === name) await api.updateScenario(name, { map });
      else await api.saveScenario(name, map);
      opened = name;
      toast(`Saved ${name}`);
      history.replaceState(null, '', `#/scenarios?open=${encodeURIComponent(name)}`);
      await refreshList();
    } catch (err) {
      if (err instanceof ApiError && err.field && err.field.startsWith('map')) {
        check.className = 'scenario-check bad';
        check.dataset.state = 'bad';
        check.textContent = `Not saved: ${errorText(err)}`;
        editor.setMark(markOf(err.field));
      } else {
        nameError.textContent = errorText(err);
      }
    } finally {
      save.disabled = false;
    }
  });

  for (const b of toolButtons) b.addEventListener('click', () => setTool(b.dataset.tool));
  angle.addEventListener('change', () => {
    const a = Number(angle.value);
    if (!Number.isFinite(a)) return;
    editor.angleDeg = a;
    const i = editor.selected;
    if (typeof i === 'number' && map.obstacles[i].type === 'rotated_rect') {
      const obstacles = map.obstacles.slice();
      obstacles[i] = { ...obstacles[i], angle_deg: a };
      map = { ...map, obstacles };
      editor.setMap(map);
      editor.select(i);
      changed();
    }
  });
  closed.addEventListener('change', () => { editor.closeLines = closed.checked; });
  finish.addEventListener('click', () => editor.finishLine());
  remove.addEventListener('click', () => editor.deleteSelected());
  fresh.addEventListener('click', () => load(newMap(), null));
  const apply = h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-apply-json' }, 'Apply JSON');
  apply.addEventListener('click', () => {
    try {
      const parsed = JSON.parse(json.value);
      if (!parsed || typeof parsed !== 'object' || !Array.isArray(parsed.obstacles)) throw new Error('needs start, goal and an obstacles list');
      map = parsed;
      editor.select(null);
      editor.setMap(map);
      changed();
    } catch (err) {
      jsonError.textContent = `map JSON: ${err.message}`;
    }
  });

  container.append(
    h('h1', {}, 'Scenarios'),
    h('p', { class: 'muted' }, 'Draw a world, check it with the engine, save it to the library; evaluations, flights and ',
      h('code', {}, 'artiqn eval --scenario NAME'), ' then fly it by name.'),
    h('div', { class: 'scenario-page' },
      h('section', { class: 'panel scenario-editor', 'aria-label': 'editor' },
        h('div', { class: 'toolbar', role: 'toolbar', 'aria-label': 'drawing tools' }, ...toolButtons),
        h('div', { class: 'toolbar' },
          h('label', { class: 'inline-check' }, 'angle°', angle),
          h('label', { class: 'inline-check' }, closed, 'closed lines'), finish, remove, fresh),
        canvasEl,
        h('div', { class: 'row' }, selection),
        check,
        saveForm,
        h('details', {}, h('summary', {}, 'Map JSON (the engine\'s format; edit and apply)'), json, h('div', { class: 'row' }, apply, jsonError))),
      h('section', { class: 'panel scenario-library', 'aria-label': 'library' },
        h('h2', {}, 'Library'),
        h('div', { class: 'table-wrap' }, h('table', { class: 'runs', 'data-testid': 'scenario-list' },
          h('thead', {}, h('tr', {}, h('th', {}, 'name'), h('th', {}, 'obstacles'), h('th', {}, 'updated'), h('th', {}, ''))), listBody)),
        h('h3', {}, 'Evaluate or fly a saved scenario'),
        h('div', { class: 'field' }, h('label', {}, 'Model'), h('div', { class: 'control' }, model,
          h('span', { class: 'hint' }, 'An IQN training run\'s id, or a models/NAME.model file on the server.'))),
        h('div', { class: 'field' }, h('label', {}, 'Episodes'), h('div', { class: 'control' }, episodes,
          h('span', { class: 'hint' }, 'Per agent, for evaluations (every episode flies the same map).'))),
        launchStatus)));

  const wanted = query.get('open');
  if (wanted) {
    try {
      const s = await api.scenario(wanted);
      if (alive) load(s.map, s.name);
    } catch (err) {
      load(newMap(), null);
      toast(errorText(err), { error: true });
    }
  } else {
    load(newMap(), null);
  }
  refreshList();
  return () => {
    alive = false;
    clearTimeout(checkTimer);
    editor.destroy();
  };
}
