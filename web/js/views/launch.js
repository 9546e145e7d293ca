// #/launch?kind=train|eval|flight : one form per job kind. Client-side checks first (the API's
// limits, validate.js); then POST /api/v1/jobs, and the API's {"error": {"field"}} is shown next
// to that field. On success the browser goes to the new run's page.
import { h, toast } from '../dom.js';
import { api, ApiError } from '../api.js';
import { validateTrain, validateEval, validateFlight } from '../validate.js';
import { limits } from '../api_schema.js';

const KINDS = ['train', 'eval', 'flight'];

// One labelled row; `key` is the API's field name ("config.frames"), used to place errors.
function field(label, key, control, hint = '') {
  const id = `f-${key.replace(/[^a-z0-9]+/gi, '-')}`;
  if (control.tagName && !control.id && ['INPUT', 'SELECT', 'TEXTAREA'].includes(control.tagName)) control.id = id;
  return h('div', { class: 'field', 'data-field': key },
    h('label', { for: control.id || id }, label),
    h('div', { class: 'control' }, control, hint ? h('span', { class: 'hint' }, hint) : null,
      h('span', { class: 'field-error', 'data-error-for': key, role: 'alert' })));
}

function clearErrors(form) {
  for (const el of form.querySelectorAll('.field.invalid')) el.classList.remove('invalid');
  for (const el of form.querySelectorAll('.invalid')) el.classList.remove('invalid');
  for (const el of form.querySelectorAll('.field-error')) el.textContent = '';
  const top = form.querySelector('.form-error');
  if (top) top.remove();
}

// Puts `message` next to the field the API named: the exact key, else its parent keys, with the
// full key in the text
// ("config.thresholds[0].min" -> "config.thresholds[0]" -> "config.thresholds"), else the
// form's fallback field, else at the top of the form.
function showError(form, fieldKey, message, fallback) {
  let key = fieldKey || '';
  while (key) {
    const spot = form.querySelector(`[data-error-for="${CSS.escape(key)}"]`);
    if (spot) {
      // Shown beside a parent's control (the extra-settings box for "config.net.hidden"), the
      // message keeps the whole path the API named.
      const text = key === fieldKey ? message : `${fieldKey}: ${message}`;
      spot.textContent = spot.textContent ? `${spot.textContent}; ${text}` : text;
      const wrap = spot.closest('.field, .rule');
      if (wrap) wrap.classList.add('invalid');
      const input = form.querySelector(`[data-input-for="${CSS.escape(key)}"]`);
      if (input) input.classList.add('invalid');
      return;
    }
    const next = key.replace(/(\.[^.[\]]+|\[\d+\])$/, '');
    if (next === key) break;
    key = next;
  }
  if (fallback && fallback !== fieldKey) return showError(form, fallback, fieldKey ? `${fieldKey}: ${message}` : message, null);
  const top = form.querySelector('.form-error') || h('div', { class: 'form-error', role: 'alert', 'data-testid': 'form-error' });
  top.textContent = fieldKey ? `${fieldKey}: ${message}` : message;
  form.prepend(top);
}

async function submit(form, validated, fallback) {
  clearErrors(form);
  if (validated.errors.length) {
    for (const e of validated.errors) showError(form, e.field, e.message, fallback);
    const first = form.querySelector('.field.invalid input, .field.invalid select, .field.invalid textarea, .rule.invalid input');
    if (first) first.focus();
    return;
  }
  const button = form.querySelector('button[type=submit]');
  button.disabled = true;
  try {
    const res = await api.launch(validated.body);
    toast(`Job ${res.id} queued: run ${res.run_id}`);
    location.hash = `#/runs/${res.run_id}`;
  } catch (err) {
    if (err instanceof ApiError && err.status === 422) {
      // Valid but this server cannot run it (a flight on a build without the drone layer).
      showError(form, null, `This server cannot run it: ${err.message}`, null);
      form.querySelector('.form-error').dataset.status = '422';
    } else if (err instanceof ApiError) {
      showError(form, err.field, err.message, fallback);
    } else {
      showError(form, null, String(err), null);
    }
  } finally {
    button.disabled = false;
  }
}

function actions(label) {
  return h('div', { class: 'form-actions' }, h('button', { type: 'submit', class: 'primary', 'data-testid': 'submit' }, label));
}

// A model reference: a stored training run (select) or a models/NAME.model file (text).
function modelControl(key, models, { allowNone = true, want = null, initial = '' } = {}) {
  const options = models.filter((m) => !want || !m.algo || m.algo === want);
  const select = h('select', { 'data-input-for': key, name: `${key}-run` },
    allowNone ? h('option', { value: '' }, '— none —') : h('option', { value: '' }, '— choose a trained run —'),
    options.map((m) => h('option', { value: String(m.id), selected: String(m.id) === String(initial) },
      `run ${m.id}: ${m.name}${m.algo ? ` (${m.algo})` : ''}${m.status === 'cancelled' ? ', cancelled' : ''}`)));
  const file = h('input', { type: 'text', name: `${key}-file`, placeholder: 'or models/NAME.model', 'aria-label': `${key} model file` });
  const wrap = h('div', { class: 'row' }, select, file);
  return { el: wrap, value: () => file.value.trim() || select.value };
}

function trainForm(prefill) {
  const name = h('input', { type: 'text', name: 'name', maxlength: String(limits().name + 50), value: prefill.get('name') || '' });
  const preset = h('select', { name: 'preset', 'data-input-for': 'config.preset' },
    h('option', { value: 'paper' }, 'paper'), h('option', { value: 'reference' }, 'reference (authors\' code)'),
    h('option', { value: 'lab' }, 'lab (reference + the ablation\'s levers)'));
  const algo = h('select', { name: 'algo', 'data-input-for': 'config.algo' }, h('option', { value: 'iqn' }, 'IQN (ART-IQN at test time)'), h('option', { value: 'dqn' }, 'DQN'));
  const frames = h('input', { type: 'text', inputmode: 'numeric', name: 'frames', value: '100000', 'data-input-for': 'config.frames' });
  const seed = h('input', { type: 'text', inputmode: 'numeric', name: 'seed', value: '1', 'data-input-for': 'config.seed' });
  const advanced = h('textarea', { name: 'advanced', rows: 3, placeholder: '{"threads": 1, "checkpoint_every_frames": 5000}', 'data-input-for': 'config' });
  const form = h('form', { class: 'job panel', novalidate: true, 'data-testid': 'train-form' },
    field('Name', 'name', name, 'Optional; shown in the runs list.'),
    field('Preset', 'config.preset', preset),
    field('Algorithm', 'config.algo', algo),
    field('Frames', 'config.frames', frames, `Environment steps, ${limits().frames.min} to ${limits().frames.max.toLocaleString('en-US')}. 100,000 is the paper's budget.`),
    field('Seed', 'config.seed', seed, 'Integer ≥ 0.'),
    field('Extra settings', 'config', advanced, 'Optional JSON object of TrainConfig keys (threads, net, adam, env, ...).'),
    actions('Start training'));
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    submit(form, validateTrain({
      name: name.value, preset: preset.value, algo: algo.value, frames: frames.value, seed: seed.value, advanced: advanced.value,
    }), 'config');
  });
  return form;
}

function thresholdRow(list, onRemove) {
  const i = list.children.length;
  const base = `config.thresholds[${i}]`;
  const agent = h('select', { 'aria-label': 'agent', 'data-input-for': `${base}.agent` }, limits().agents.map((a) => h('option', { value: a, selected: a === 'ART-IQN' }, a)));
  const nObs = h('input', { type: 'text', size: 3, value: '6', 'aria-label': 'n_obs', 'data-input-for': `${base}.n_obs` });
  const metric = h('select', { 'aria-label': 'metric', 'data-input-for': `${base}.metric` }, limits().metrics.map((m) => h('option', { value: m }, m)));
  const bound = h('select', { 'aria-label': 'bound' }, h('option', { value: 'min' }, '≥ min'), h('option', { value: 'max' }, '≤ max'));
  const value = h('input', { type: 'text', size: 5, value: '0.5', 'aria-label': 'value', 'data-input-for': `${base}.min` });
  const remove = h('button', { type: 'button', class: 'small' }, 'remove');
  const row = h('div', { class: 'rule', 'data-rule': i }, agent, 'at n_obs', nObs, metric, bound, value, remove,
    h('span', { class: 'field-error', 'data-error-for': base }));
  // Errors name .min or .max; both land in this row.
  row.appendChild(h('span', { class: 'field-error', 'data-error-for': `${base}.min` }));
  row.appendChild(h('span', { class: 'field-error', 'data-error-for': `${base}.max` }));
  for (const k of ['agent', 'n_obs', 'metric']) row.appendChild(h('span', { class: 'field-error', 'data-error-for': `${base}.${k}` }));
  remove.addEventListener('click', () => { row.remove(); onRemove(); });
  row.read = () => ({ agent: agent.value, n_obs: nObs.value, metric: metric.value, bound: bound.value, value: value.value });
  return row;
}

// A select of scenario names: the built-in ones, then the library's (saved from #/scenarios).
function scenarioSelect(key, builtins, saved, initial, first = null) {
  return h('select', { name: 'scenario', 'data-input-for': key },
    first ? h('option', { value: first[0] }, first[1]) : null,
    h('optgroup', { label: 'built-in' }, builtins.map((s) => h('option', { value: s, selected: s === initial }, s))),
    saved.length ? h('optgroup', { label: 'saved scenarios' }, saved.map((s) => h('option', { value: s, selected: s === initial }, s))) : null);
}

function evalForm(prefill, models, saved) {
  const name = h('input', { type: 'text', name: 'name', value: prefill.get('name') || '' });
  const iqn = modelControl('config.iqn', models, { want: 'iqn', initial: prefill.get('iqn') || '' });
  const dqn = modelControl('config.dqn', models, { want: 'dqn', initial: prefill.get('dqn') || '' });
  const suite = h('select', { name: 'suite', 'data-input-for': 'config.suite' }, h('option', { value: 'table2' }, 'table2 (DQN, IQN at 5 alphas, ART-IQN)'));
  const nObs = h('input', { type: 'text', name: 'n_obs', value: '2, 6, 12', 'data-input-for': 'config.n_obs' });
  const world = scenarioSelect('config.scenario', limits().evalWorlds, saved, prefill.get('scenario') || '', ['', 'random worlds at each n_obs (Table II)']);
  const syncWorld = () => { nObs.disabled = world.value !== ''; };
  world.addEventListener('change', syncWorld);
  syncWorld();
  const episodes = h('input', { type: 'text', inputmode: 'numeric', name: 'episodes', value: '100', 'data-input-for': 'config.episodes' });
  const seed = h('input', { type: 'text', inputmode: 'numeric', name: 'seed', value: '2022', 'data-input-for': 'config.seed' });
  const preset = h('select', { name: 'preset', 'data-input-for': 'config.preset' },
    h('option', { value: '' }, 'the model\'s own'), h('option', { value: 'paper' }, 'paper'), h('option', { value: 'reference' }, 'reference'));
  const eta = h('input', { type: 'text', name: 'eta', placeholder: 'the model\'s default', 'data-input-for': 'config.eta' });
  const trace = h('input', { type: 'checkbox', name: 'trace', checked: true });
  const traceQuantiles = h('input', { type: 'checkbox', name: 'trace_quantiles' });
  const rules = h('div', { class: 'thresholds' });
  const renumber = () => {
    // Keep the rows' error keys in step with their position in the list sent.
    const rows = [...rules.children];
    rules.replaceChildren();
    for (const r of rows) {
      const v = r.read();
      const fresh = thresholdRow(rules, renumber);
      rules.appendChild(fresh);
      const inputs = fresh.querySelectorAll('select, input');
      [inputs[0].value, inputs[1].value, inputs[2].value, inputs[3].value, inputs[4].value] = [v.agent, v.n_obs, v.metric, v.bound, v.value];
    }
  };
  const addRule = h('button', { type: 'button', class: 'small', 'data-testid': 'add-threshold' }, 'Add pass rule');
  addRule.addEventListener('click', () => rules.appendChild(thresholdRow(rules, renumber)));
  const form = h('form', { class: 'job panel', novalidate: true, 'data-testid': 'eval-form' },
    field('Name', 'name', name),
    field('IQN model', 'config.iqn', iqn.el, 'Evaluated as IQN at alpha 0.1 … 1.0 and as ART-IQN.'),
    field('DQN model', 'config.dqn', dqn.el, 'Optional baseline.'),
    field('Suite', 'config.suite', suite),
    field('World', 'config.scenario', world, 'Random worlds, or one fixed world in every episode (then one row per agent at its obstacle count).'),
    field('n_obs', 'config.n_obs', nObs, '1 to 8 obstacle counts in [0, 64], comma-separated.'),
    field('Episodes', 'config.episodes', episodes, 'Per agent and n_obs, 1 to 1000 (identical seeded worlds for every agent).'),
    field('Seed', 'config.seed', seed),
    field('Environment', 'config.preset', preset),
    field('EWAF eta', 'config.eta', eta, 'Optional, in [0, 100].'),
    field('Trajectories', 'config.trace', h('label', { class: 'inline-check' }, trace, 'store every episode for replay')),
    field('Distributions', 'config.trace_quantiles', h('label', { class: 'inline-check' }, traceQuantiles,
      'with every step\'s return distribution (small evaluations: at most 60 episodes per agent)')),
    field('Pass rules', 'config.thresholds', h('div', {}, rules, addRule), 'Optional CI thresholds, judged on the 95% interval.'),
    actions('Start evaluation'));
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    submit(form, validateEval({
      name: name.value, iqn: iqn.value(), dqn: dqn.value(), suite: suite.value, n_obs: nObs.value, episodes: episodes.value,
      scenario: world.value, savedScenarios: saved,
      seed: seed.value, preset: preset.value, eta: eta.value, trace: trace.checked, trace_quantiles: traceQuantiles.checked, thresholds: [...rules.children].map((r) => r.read()),
    }), null);
  });
  return form;
}

function flightForm(prefill, models, saved) {
  const name = h('input', { type: 'text', name: 'name', value: prefill.get('name') || '' });
  const model = modelControl('config.model', models, { allowNone: false, want: 'iqn', initial: prefill.get('model') || '' });
  const drone = h('select', { name: 'drone', 'data-input-for': 'config.drone' },
    h('option', { value: 'sim' }, 'simulator'), h('option', { value: 'udp' }, 'Crazyflie over UDP (software in the loop)'), h('option', { value: 'radio' }, 'Crazyflie over Crazyradio'));
  const uri = h('input', { type: 'text', name: 'drone-uri', placeholder: 'udp://127.0.0.1:19850', hidden: true, 'aria-label': 'drone URI' });
  drone.addEventListener('change', () => {
    uri.hidden = drone.value === 'sim';
    uri.placeholder = drone.value === 'radio' ? 'radio://0/80/2M/E7E7E7E7E7' : 'udp://127.0.0.1:19850';
  });
  const scenario = scenarioSelect('config.scenario', limits().flightScenarios, saved, prefill.get('scenario') || 'representative');
  const art = h('input', { type: 'checkbox', name: 'art', checked: true });
  const alpha = h('input', { type: 'text', name: 'alpha', value: '1.0', 'data-input-for': 'config.alpha' });
  const eta = h('input', { type: 'text', name: 'eta', placeholder: 'the model\'s default', 'data-input-for': 'config.eta' });
  const advanced = h('textarea', { name: 'advanced', rows: 2, placeholder: '{"time_scale": 2, "max_steps": 600, "lease_s": 5}', 'data-input-for': 'config' });
  const form = h('form', { class: 'job panel', novalidate: true, 'data-testid': 'flight-form' },
    field('Name', 'name', name),
    field('Model', 'config.model', model.el, 'A trained IQN run, or a models/NAME.model file on the server.'),
    field('Drone', 'config.drone', h('div', { class: 'row' }, drone, uri)),
    field('Scenario', 'config.scenario', scenario),
    field('ART', 'config.art', h('label', { class: 'inline-check' }, art, 'adapt alpha with EWAF (ART-IQN)')),
    field('Alpha', 'config.alpha', alpha, 'CVaR alpha in [0.01, 1]: the fixed alpha when ART is off.'),
    field('EWAF eta', 'config.eta', eta, 'Optional, in [0, 100].'),
    field('Extra settings', 'config', advanced, 'Optional JSON: height_m, max_steps, lease_s, time_scale (sim), seed, sim, map (scenario "map").'),
    actions('Take off'));
  form.addEventListener('submit', (ev) => {
    ev.preventDefault();
    submit(form, validateFlight({
      name: name.value, model: model.value(), drone: drone.value, droneUri: uri.value, scenario: scenario.value, savedScenarios: saved,
      art: art.checked, alpha: alpha.value, eta: eta.value, advanced: advanced.value,
    }), 'config');
  });
  return form;
}

// Trained runs to pick models from, with their algorithm (read from each run's config).
async function trainedModels() {
  try {
    // A cancelled training still saves its model; the API refuses a run without one.
    const { runs } = await api.runs({ kind: 'train', limit: 60 });
    const usable = runs.filter((r) => r.status === 'succeeded' || r.status === 'cancelled').slice(0, 30);
    const detailed = await Promise.all(usable.map((r) => api.run(r.id).catch(() => r)));
    return detailed.map((r) => ({ id: r.id, name: r.name, status: r.status, algo: r.config ? r.config.algo : null }));
  } catch {
    return [];
  }
}

async function savedScenarios() {
  try {
    const { scenarios } = await api.scenarios();
    return scenarios.map((s) => s.name);
  } catch {
    return [];
  }
}

export async function mountLaunch(container, { query }) {
  const kind = KINDS.includes(query.get('kind')) ? query.get('kind') : 'train';
  container.append(
    h('h1', {}, 'Launch a job'),
    h('nav', { class: 'tabs' }, KINDS.map((k) => h('a', { href: `#/launch?kind=${k}`, class: k === kind ? 'active' : '', 'data-testid': `tab-${k}` },
      { train: 'Training', eval: 'Evaluation', flight: 'Flight' }[k]))));
  const models = kind === 'train' ? [] : await trainedModels();
  const saved = kind === 'train' ? [] : await savedScenarios();
  const form = kind === 'train' ? trainForm(query) : kind === 'eval' ? evalForm(query, models, saved) : flightForm(query, models, saved);
  container.appendChild(form);
  const first = form.querySelector('input, select');
  if (first) first.focus();
}
