// #/scenarios[?open=NAME] : the scenario editor and library. Draw obstacles (rectangles, rotated
// rectangles, polylines) on the arena, place start and goal; every edit is checked by the
// engine's own map reader (POST /api/v1/scenarios/check) and what it refuses is named and marked.
// Save into the library (SQLite, the same map JSON the engine loads), open, rename, delete, and
// launch an evaluation or a simulated flight on a saved scenario in one click.
import { h, toast } from '../dom.js';
import { api, ApiError } from '../api.js';
import { ScenarioCanvas } from '../scenario_canvas.js';
import { newMap, markOf } from '../scenario_geometry.js';
import { errorText, checkLine, showPending, showFlyable, showRefused } from './scenario_check.js';
import { libraryPanel, refreshLibrary } from './scenario_library.js';

const TOOLS = [
  ['select', 'Select / move', 'Click an obstacle, the start or the goal; drag to move it'],
  ['rect', 'Rectangle', 'Drag from corner to corner'],
  ['rotated_rect', 'Rotated rectangle', 'Drag from corner to corner; it takes the angle beside'],
  ['polyline', 'Polyline', 'Click each point; double-click or Enter ends the line, Escape drops it'],
  ['start', 'Start', 'Click where the drone takes off'],
  ['goal', 'Goal', 'Click where it should fly to'],
];

function editorControls() {
  const ui = {
    canvasEl: h('canvas', { class: 'scenario-canvas', tabindex: '0', 'data-testid': 'scenario-canvas',
      'aria-label': 'Arena: draw obstacles with the chosen tool; Delete removes the selected one' }),
    check: checkLine(),
    json: h('textarea', { rows: 10, spellcheck: 'false', 'data-testid': 'scenario-json', 'aria-label': 'map JSON' }),
    jsonError: h('span', { class: 'field-error', role: 'alert', 'data-testid': 'scenario-json-error' }),
    apply: h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-apply-json' }, 'Apply JSON'),
    selection: h('span', { class: 'muted small', 'data-testid': 'scenario-selection' }, 'nothing selected'),
    angle: h('input', { type: 'number', value: '30', step: '5', min: '-180', max: '180', class: 'narrow', 'aria-label': 'angle in degrees', 'data-testid': 'scenario-angle' }),
    closed: h('input', { type: 'checkbox', 'data-testid': 'scenario-closed' }),
    finish: h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-finish' }, 'Finish line'),
    remove: h('button', { type: 'button', class: 'small', disabled: true, 'data-testid': 'scenario-delete-obstacle' }, 'Delete obstacle'),
    fresh: h('button', { type: 'button', class: 'small', 'data-testid': 'scenario-new' }, 'New map'),
    toolButtons: TOOLS.map(([tool, label, hint]) => h('button', {
      type: 'button', class: 'small tool', title: hint, 'aria-pressed': tool === 'select' ? 'true' : 'false', 'data-tool': tool,
      'data-testid': `tool-${tool}`,
    }, label)),
    nameInput: h('input', { type: 'text', maxlength: '64', placeholder: 'corridor-1', 'aria-label': 'scenario name', 'data-testid': 'scenario-name' }),
    nameError: h('span', { class: 'field-error', role: 'alert', 'data-testid': 'scenario-name-error' }),
    save: h('button', { type: 'submit', class: 'primary', 'data-testid': 'scenario-save' }, 'Save to library'),
  };
  ui.saveForm = h('form', { class: 'row scenario-save', novalidate: true }, ui.nameInput, ui.save, ui.nameError);
  return ui;
}

function editorSection(ui) {
  return h('section', { class: 'panel scenario-editor', 'aria-label': 'editor' },
    h('div', { class: 'toolbar', role: 'toolbar', 'aria-label': 'drawing tools' }, ...ui.toolButtons),
    h('div', { class: 'toolbar' },
      h('label', { class: 'inline-check' }, 'angle°', ui.angle),
      h('label', { class: 'inline-check' }, ui.closed, 'closed lines'), ui.finish, ui.remove, ui.fresh),
    ui.canvasEl,
    h('div', { class: 'row' }, ui.selection),
    ui.check,
    ui.saveForm,
    h('details', {}, h('summary', {}, 'Map JSON (the engine\'s format; edit and apply)'), ui.json, h('div', { class: 'row' }, ui.apply, ui.jsonError)));
}

function scenariosPage(container, ui, lib) {
  container.append(
    h('h1', {}, 'Scenarios'),
    h('p', { class: 'muted' }, 'Draw a world, check it with the engine, save it to the library; evaluations, flights and ',
      h('code', {}, 'artiqn eval --scenario NAME'), ' then fly it by name.'),
    h('div', { class: 'scenario-page' }, editorSection(ui), lib.el));
}

function showSelection(sc, what) {
  const { remove, selection, angle } = sc.ui;
  remove.disabled = typeof what !== 'number';
  const o = typeof what === 'number' ? sc.map.obstacles[what] : null;
  selection.textContent = what === null ? 'nothing selected'
    : o ? `obstacles[${what}]: ${o.type.replace('_', ' ')}${o.type === 'rotated_rect' ? ` at ${o.angle_deg}°` : ''}` : what;
  if (o && o.type === 'rotated_rect') angle.value = String(o.angle_deg);
}

// Every change: the JSON view follows, and the engine judges the map (debounced; only the
// answer to the newest map is shown).
function changed(sc) {
  sc.ui.json.value = JSON.stringify(sc.map, null, 2);
  sc.ui.jsonError.textContent = '';
  clearTimeout(sc.checkTimer);
  showPending(sc.ui.check);
  sc.checkTimer = setTimeout(() => runCheck(sc), 200);
}

async function runCheck(sc) {
  const mine = ++sc.checkSeq;
  try {
    const res = await api.checkScenario(sc.map);
    if (!sc.alive || mine !== sc.checkSeq) return;
    showFlyable(sc.ui.check, res.obstacles);
    sc.editor.setMark(null);
  } catch (err) {
    if (!sc.alive || mine !== sc.checkSeq) return;
    showRefused(sc.ui.check, `Not flyable: ${errorText(err)}`, err.field || '');
    sc.editor.setMark(markOf(err.field));
  }
}

// A map into the editor; `name` is its library name when it came from there.
function loadMap(sc, map, name) {
  sc.map = map;
  sc.opened = name;
  sc.ui.nameInput.value = name || '';
  sc.ui.nameError.textContent = '';
  sc.editor.select(null);
  sc.editor.setMap(map);
  changed(sc);
}

// Saving over the scenario that was opened updates it; any other name saves a new one.
async function saveToLibrary(sc) {
  const { nameInput, nameError, save, check } = sc.ui;
  nameError.textContent = '';
  const name = nameInput.value.trim();
  save.disabled = true;
  try {
    if (sc.opened && sc.opened === name) await api.updateScenario(name, { map: sc.map });
    else await api.saveScenario(name, sc.map);
    sc.opened = name;
    toast(`Saved ${name}`);
    history.replaceState(null, '', `#/scenarios?open=${encodeURIComponent(name)}`);
    await refreshLibrary(sc);
  } catch (err) {
    if (err instanceof ApiError && err.field && err.field.startsWith('map')) {
      showRefused(check, `Not saved: ${errorText(err)}`);
      sc.editor.setMark(markOf(err.field));
    } else {
      nameError.textContent = errorText(err);
    }
  } finally {
    save.disabled = false;
  }
}

// A new angle is the next rotated rectangle's, and the selected one's if it is one.
function setAngle(sc) {
  const { editor } = sc;
  const a = Number(sc.ui.angle.value);
  if (!Number.isFinite(a)) return;
  editor.angleDeg = a;
  const i = editor.selected;
  if (typeof i === 'number' && sc.map.obstacles[i].type === 'rotated_rect') {
    const obstacles = sc.map.obstacles.slice();
    obstacles[i] = { ...obstacles[i], angle_deg: a };
    sc.map = { ...sc.map, obstacles };
    editor.setMap(sc.map);
    editor.select(i);
    changed(sc);
  }
}

function applyJson(sc) {
  try {
    const parsed = JSON.parse(sc.ui.json.value);
    if (!parsed || typeof parsed !== 'object' || !Array.isArray(parsed.obstacles)) throw new Error('needs start, goal and an obstacles list');
    sc.map = parsed;
    sc.editor.select(null);
    sc.editor.setMap(sc.map);
    changed(sc);
  } catch (err) {
    sc.ui.jsonError.textContent = `map JSON: ${err.message}`;
  }
}

function setTool(sc, tool) {
  for (const b of sc.ui.toolButtons) b.setAttribute('aria-pressed', b.dataset.tool === tool ? 'true' : 'false');
  sc.editor.setTool(tool);
}

function wireEditor(sc) {
  const { ui, editor } = sc;
  ui.saveForm.addEventListener('submit', (ev) => {
    ev.preventDefault();
    saveToLibrary(sc);
  });
  for (const b of ui.toolButtons) b.addEventListener('click', () => setTool(sc, b.dataset.tool));
  ui.angle.addEventListener('change', () => setAngle(sc));
  ui.closed.addEventListener('change', () => { editor.closeLines = ui.closed.checked; });
  ui.finish.addEventListener('click', () => editor.finishLine());
  ui.remove.addEventListener('click', () => editor.deleteSelected());
  ui.fresh.addEventListener('click', () => loadMap(sc, newMap(), null));
  ui.apply.addEventListener('click', () => applyJson(sc));
}

// The scenario a link opens (?open=NAME), else a new map.
async function openFromLink(sc, wanted) {
  if (!wanted) return loadMap(sc, newMap(), null);
  try {
    const s = await api.scenario(wanted);
    if (sc.alive) loadMap(sc, s.map, s.name);
  } catch (err) {
    loadMap(sc, newMap(), null);
    toast(errorText(err), { error: true });
  }
}

export async function mountScenarios(container, { query }) {
  // opened: the library name the editor holds, when it came from there.
  const sc = { map: newMap(), opened: null, checkTimer: null, checkSeq: 0, alive: true, ui: editorControls(), lib: libraryPanel(), editor: null };
  sc.editor = new ScenarioCanvas(sc.ui.canvasEl, {
    onEdit: (m) => { sc.map = m; changed(sc); },
    onSelect: (what) => showSelection(sc, what),
  });
  wireEditor(sc);
  scenariosPage(container, sc.ui, sc.lib);
  await openFromLink(sc, query.get('open'));
  refreshLibrary(sc);
  return () => {
    sc.alive = false;
    clearTimeout(sc.checkTimer);
    sc.editor.destroy();
  };
}
