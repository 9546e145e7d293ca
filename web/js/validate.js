// Client-side checks with the limits the API enforces, read from the API's own openapi.json
// (api_schema.js), so most mistakes are named before a request is sent and no limit is copied
// here. The server still has the last word: its {"error": {"field"}} lands next to the same field.
// Each validator takes the form's raw strings and returns {body, errors: [{field, message}]}.
import { limits } from './api_schema.js';

const UDP_URI = /^udp:\/\/([A-Za-z0-9.-]{1,253}):(\d{1,5})$/;
const RADIO_URI = /^radio:\/\/[0-9A-Za-z]{1,32}(\/[0-9]{1,3}(\/(250K|1M|2M)(\/[0-9A-Fa-f]{1,10})?)?)?(\?.*)?$/;

const rangeText = ({ min, max, open }) => `${open ? '(' : '['}${min}, ${max.toLocaleString('en-US')}]`;
const inRange = (v, { min, max, open }) => v <= max && (open ? v > min : v >= min);

// A whole integer written in decimal (no exponent, no fraction), or NaN.
export function parseInteger(text) {
  const t = String(text).trim();
  if (!/^-?\d{1,16}$/.test(t)) return NaN;
  return Number(t);
}

export function parseNumber(text) {
  const t = String(text).trim();
  if (t === '' || !/^-?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(t)) return NaN;
  return Number(t);
}

function intIn(errors, field, text, range, label = 'an integer') {
  const v = parseInteger(text);
  if (!Number.isInteger(v)) errors.push({ field, message: `must be ${label}` });
  else if (!inRange(v, range)) errors.push({ field, message: `must be in ${rangeText(range)}` });
  return v;
}

function numberIn(errors, field, text, range) {
  const v = parseNumber(text);
  if (!Number.isFinite(v) || !inRange(v, range)) errors.push({ field, message: `must be a number in ${rangeText(range)}` });
  return v;
}

function checkName(errors, name) {
  const max = limits().name;
  if (name.length > max) errors.push({ field: 'name', message: `must be at most ${max} characters` });
  // eslint-disable-next-line no-control-regex
  if (/[\u0000-\u001f\u007f]/.test(name)) errors.push({ field: 'name', message: 'must not contain control characters' });
}

// A model reference: a run id (its trained model) or "models/NAME.model" on the server.
export function modelRef(text) {
  const t = String(text || '').trim();
  if (!t) return { value: null };
  if (/^\d+$/.test(t)) {
    const n = Number(t);
    return n > 0 && Number.isSafeInteger(n) ? { value: n } : { error: 'must be a positive run id' };
  }
  if (limits().modelFile.test(t) && !t.includes('..')) return { value: t };
  return { error: 'must be a run id or "models/NAME.model"' };
}

// Optional extra config keys as a JSON object; keys that have their own form field are refused
// so the two cannot disagree.
function parseExtra(errors, text, ownFields) {
  if (!String(text || '').trim()) return {};
  let extra;
  try {
    extra = JSON.parse(text);
  } catch (err) {
    errors.push({ field: 'config', message: `extra settings are not valid JSON (${err.message})` });
    return {};
  }
  if (!extra || typeof extra !== 'object' || Array.isArray(extra)) {
    errors.push({ field: 'config', message: 'extra settings must be a JSON object' });
    return {};
  }
  for (const key of ownFields) {
    if (key in extra) errors.push({ field: 'config', message: `set ${key} in its own field, not in the extra settings` });
  }
  return extra;
}

export function validateTrain(v) {
  const L = limits();
  const errors = [];
  checkName(errors, v.name);
  const config = {};
  const extra = parseExtra(errors, v.advanced, ['preset', 'algo', 'frames', 'seed']);
  Object.assign(config, extra);
  if (!L.presets.includes(v.preset)) errors.push({ field: 'config.preset', message: `must be one of ${L.presets.join(', ')}` });
  if (!L.algos.includes(v.algo)) errors.push({ field: 'config.algo', message: `must be one of ${L.algos.join(', ')}` });
  config.preset = v.preset;
  config.algo = v.algo;
  config.frames = intIn(errors, 'config.frames', v.frames, L.frames);
  config.seed = intIn(errors, 'config.seed', v.seed, L.seed);
  const body = { kind: 'train', config };
  if (v.name.trim()) body.name = v.name.trim();
  return { body, errors };
}

export function validateEval(v) {
  const L = limits();
  const errors = [];
  checkName(errors, v.name);
  const config = { suite: 'table2' };
  for (const key of ['iqn', 'dqn']) {
    const ref = modelRef(v[key]);
    if (ref.error) errors.push({ field: `config.${key}`, message: ref.error });
    else if (ref.value !== null) config[key] = ref.value;
  }
  if (!('iqn' in config) && !('dqn' in config) && !errors.some((e) => e.field.startsWith('config.iqn') || e.field.startsWith('config.dqn'))) {
    errors.push({ field: 'config.iqn', message: 'an evaluation needs an iqn and/or a dqn model' });
  }
  if (v.suite !== 'table2') errors.push({ field: 'config.suite', message: 'must be "table2"' });
  const parts = String(v.n_obs).split(/[\s,]+/).filter(Boolean);
  // A fixed world (built-in or saved): one row per agent at its obstacle count, so no n_obs.
  const saved = v.savedScenarios || [];
  if (v.scenario) {
    if (!L.evalWorlds.includes(v.scenario) && !saved.includes(v.scenario)) {
      errors.push({ field: 'config.scenario', message: `must be one of ${[...L.evalWorlds, ...saved].join(', ')}` });
    }
    config.scenario = v.scenario;
  } else if (parts.length < 1 || parts.length > L.nObsCount) {
    errors.push({ field: 'config.n_obs', message: `must be 1 to ${L.nObsCount} integers` });
  } else {
    const list = parts.map(parseInteger);
    const bad = list.findIndex((n) => !Number.isInteger(n) || !inRange(n, L.nObs));
    if (bad >= 0) errors.push({ field: 'config.n_obs', message: `"${parts[bad]}" is not an integer in ${rangeText(L.nObs)}` });
    config.n_obs = list;
  }
  config.episodes = intIn(errors, 'config.episodes', v.episodes, L.episodes);
  config.seed = intIn(errors, 'config.seed', v.seed, L.seed);
  if (!L.evalPresets.includes(v.preset)) errors.push({ field: 'config.preset', message: `must be one of ${L.evalPresets.filter(Boolean).join(', ')}` });
  if (v.preset) config.preset = v.preset;
  if (String(v.eta).trim() !== '') config.eta = numberIn(errors, 'config.eta', v.eta, L.eta);
  config.trace = Boolean(v.trace);
  if (v.trace_quantiles) {
    // The API's limits: every step's distribution is ~10x the trace.
    if (!config.trace) errors.push({ field: 'config.trace_quantiles', message: 'needs trajectories' });
    else if (Array.isArray(config.n_obs) && Number.isInteger(config.episodes) && config.episodes * config.n_obs.length > L.quantileEpisodes)
      errors.push({ field: 'config.trace_quantiles', message: `is for small evaluations: at most ${L.quantileEpisodes} episodes per agent (episodes x n_obs)` });
    config.trace_quantiles = true;
  }
  if (v.thresholds.length > L.thresholds) errors.push({ field: 'config.thresholds', message: `at most ${L.thresholds} rules` });
  const rules = [];
  v.thresholds.forEach((r, i) => {
    const base = `config.thresholds[${i}]`;
    const rule = {};
    if (!r.agent || r.agent.length > L.agentName) errors.push({ field: `${base}.agent`, message: 'must be an agent name such as "ART-IQN"' });
    rule.agent = r.agent;
    rule.n_obs = intIn(errors, `${base}.n_obs`, r.n_obs, L.nObs);
    if (!L.metrics.includes(r.metric)) errors.push({ field: `${base}.metric`, message: `must be one of ${L.metrics.join(', ')}` });
    rule.metric = r.metric;
    const value = parseNumber(r.value);
    if (!Number.isFinite(value)) errors.push({ field: `${base}.${r.bound}`, message: 'must be a finite number' });
    rule[r.bound === 'max' ? 'max' : 'min'] = value;
    rules.push(rule);
  });
  if (rules.length) config.thresholds = rules;
  const body = { kind: 'eval', config };
  if (v.name.trim()) body.name = v.name.trim();
  return { body, errors };
}

export function validateFlight(v) {
  const L = limits();
  const errors = [];
  checkName(errors, v.name);
  const extra = parseExtra(errors, v.advanced, ['model', 'drone', 'scenario', 'art', 'alpha', 'eta']);
  const config = { ...extra };
  const ref = modelRef(v.model);
  if (ref.error) errors.push({ field: 'config.model', message: ref.error });
  else if (ref.value === null) errors.push({ field: 'config.model', message: 'a flight needs a model' });
  else config.model = ref.value;
  let drone = v.drone;
  if (drone === 'udp' || drone === 'radio') {
    drone = String(v.droneUri || '').trim();
    const m = UDP_URI.exec(drone);
    if (v.drone === 'udp' && (!m || Number(m[2]) < 1 || Number(m[2]) > 65535)) {
      errors.push({ field: 'config.drone', message: 'must look like udp://HOST:PORT (port 1 to 65535)' });
    }
    if (v.drone === 'radio' && !RADIO_URI.test(drone)) {
      errors.push({ field: 'config.drone', message: 'must look like radio://0/80/2M/E7E7E7E7E7' });
    }
  } else if (drone !== 'sim') {
    errors.push({ field: 'config.drone', message: 'must be sim, udp://HOST:PORT or radio://...' });
  }
  config.drone = drone;
  const saved = v.savedScenarios || [];
  if (!L.flightScenarios.includes(v.scenario) && !saved.includes(v.scenario)) {
    errors.push({ field: 'config.scenario', message: `must be one of ${[...L.flightScenarios, ...saved].join(', ')}` });
  }
  config.scenario = v.scenario;
  config.art = Boolean(v.art);
  config.alpha = numberIn(errors, 'config.alpha', v.alpha, L.alpha);
  if (String(v.eta).trim() !== '') config.eta = numberIn(errors, 'config.eta', v.eta, L.flightEta);
  const body = { kind: 'flight', config };
  if (v.name.trim()) body.name = v.name.trim();
  return { body, errors };
}
