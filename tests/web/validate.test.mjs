// The launch forms' own checks (web/js/validate.js) under node's test runner: good forms become
// the API's bodies, bad ones name the field the API would name. The limits come from the API's
// document as `artiqn openapi` prints it (the one the server serves), and a test proves the
// dashboard holds no copy of them: change the document and the forms follow.
//   ARTIQN_BINARY=build/artiqn node --test tests/web/validate.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { readFileSync, readdirSync } from 'node:fs';
import { join } from 'node:path';
import { validateTrain, validateEval, validateFlight, modelRef, parseInteger, parseNumber }
  from '../../web/js/validate.js';
import { useApiDocument, limits } from '../../web/js/api_schema.js';

const binary = process.env.ARTIQN_BINARY;
if (!binary) throw new Error('set ARTIQN_BINARY to the artiqn binary');
const served = JSON.parse(execFileSync(binary, ['openapi'], { encoding: 'utf8' }));
useApiDocument(served);

const fields = (r) => r.errors.map((e) => e.field);

const train = (over = {}) => validateTrain({ name: 'a', preset: 'paper', algo: 'iqn', frames: '1000', seed: '1', advanced: '', ...over });
const evaluation = (over = {}) => validateEval({
  name: '', iqn: '3', dqn: '', suite: 'table2', n_obs: '2, 6, 12', episodes: '100', seed: '2022',
  preset: '', eta: '', trace: true, trace_quantiles: false, thresholds: [], ...over,
});
const flight = (over = {}) => validateFlight({
  name: '', model: '3', drone: 'sim', droneUri: '', scenario: 'representative', art: true,
  alpha: '1.0', eta: '', advanced: '', ...over,
});

test('numbers are read whole: no exponents, fractions or blanks pass as integers', () => {
  assert.equal(parseInteger(' 42 '), 42);
  for (const bad of ['4.2', '1e3', '', 'x', '12345678901234567']) assert.ok(Number.isNaN(parseInteger(bad)), bad);
  assert.equal(parseNumber('1e-3'), 0.001);
  assert.ok(Number.isNaN(parseNumber('0x10')));
});

test('a model is a positive run id or a plain file under models/', () => {
  assert.deepEqual(modelRef('7'), { value: 7 });
  assert.deepEqual(modelRef('models/iqn-s1.model'), { value: 'models/iqn-s1.model' });
  assert.deepEqual(modelRef(''), { value: null });
  for (const bad of ['0', 'models/../x.model', '/etc/passwd', 'models/x.txt', 'iqn-s1.model']) assert.ok(modelRef(bad).error, bad);
});

test('a training form becomes the API body, and every bad field is named', () => {
  const ok = train({ advanced: '{"threads": 1}' });
  assert.deepEqual(ok.errors, []);
  assert.deepEqual(ok.body, { kind: 'train', name: 'a', config: { threads: 1, preset: 'paper', algo: 'iqn', frames: 1000, seed: 1 } });
  assert.deepEqual(fields(train({ preset: 'moon' })), ['config.preset']);
  assert.deepEqual(fields(train({ frames: String(limits().frames.max + 1) })), ['config.frames']);
  assert.deepEqual(fields(train({ seed: '-1' })), ['config.seed']);
  assert.deepEqual(fields(train({ advanced: '{"frames": 5}' })), ['config']);  // has its own field
  assert.deepEqual(fields(train({ advanced: '[1]' })), ['config']);
  assert.deepEqual(fields(train({ name: 'bad\u0007name' })), ['name']);
});

test('an evaluation names its bad n_obs, episodes, eta and each pass rule\'s field', () => {
  assert.deepEqual(evaluation().errors, []);
  assert.deepEqual(evaluation().body.config.n_obs, [2, 6, 12]);
  assert.deepEqual(fields(evaluation({ iqn: '' })), ['config.iqn']);
  assert.deepEqual(fields(evaluation({ n_obs: '2, 65' })), ['config.n_obs']);
  assert.deepEqual(fields(evaluation({ n_obs: '1,2,3,4,5,6,7,8,9' })), ['config.n_obs']);
  assert.deepEqual(fields(evaluation({ episodes: '100001' })), ['config.episodes']);
  assert.deepEqual(fields(evaluation({ eta: '101' })), ['config.eta']);
  assert.deepEqual(fields(evaluation({ eta: '0' })), ['config.eta']);  // eta = 0 freezes alpha
  assert.deepEqual(fields(evaluation({ trace: false, trace_quantiles: true })), ['config.trace_quantiles']);
  assert.deepEqual(fields(evaluation({ episodes: '30', trace_quantiles: true })), ['config.trace_quantiles']);  // 30 x 3 > 60
  const rules = [
    { agent: 'ART-IQN', n_obs: '6', metric: 'success_rate', bound: 'min', value: '0.5' },
    { agent: 'ART-IQN', n_obs: 'x', metric: 'nope', bound: 'max', value: 'y' },
  ];
  assert.deepEqual(fields(evaluation({ thresholds: rules })),
    ['config.thresholds[1].n_obs', 'config.thresholds[1].metric', 'config.thresholds[1].max']);
  assert.deepEqual(evaluation({ thresholds: rules.slice(0, 1) }).body.config.thresholds,
    [{ agent: 'ART-IQN', n_obs: 6, metric: 'success_rate', min: 0.5 }]);
});

test('an evaluation on a fixed world sends its scenario and no n_obs', () => {
  const fixed = evaluation({ scenario: 'room2', n_obs: 'ignored' });
  assert.deepEqual(fixed.errors, []);
  assert.equal(fixed.body.config.scenario, 'room2');
  assert.ok(!('n_obs' in fixed.body.config));
  assert.deepEqual(evaluation({ scenario: 'my-corridor', savedScenarios: ['my-corridor'] }).errors, []);
  assert.deepEqual(fields(evaluation({ scenario: 'my-corridor', savedScenarios: [] })), ['config.scenario']);
});

test('a flight names a bad drone address, alpha, scenario or a duplicated extra key', () => {
  assert.deepEqual(flight().errors, []);
  assert.deepEqual(flight({ drone: 'udp', droneUri: 'udp://127.0.0.1:19850' }).body.config.drone, 'udp://127.0.0.1:19850');
  assert.deepEqual(fields(flight({ drone: 'udp', droneUri: 'udp://host:70000' })), ['config.drone']);
  assert.deepEqual(fields(flight({ drone: 'radio', droneUri: 'radio://x/y' })), ['config.drone']);
  assert.deepEqual(fields(flight({ alpha: '0' })), ['config.alpha']);
  assert.deepEqual(fields(flight({ model: '' })), ['config.model']);
  assert.deepEqual(fields(flight({ scenario: 'moon' })), ['config.scenario']);
  assert.deepEqual(flight({ scenario: 'saved-one', savedScenarios: ['saved-one'] }).errors, []);
  assert.deepEqual(fields(flight({ advanced: '{"alpha": 0.5}' })), ['config']);
  assert.deepEqual(flight({ advanced: '{"max_steps": 600}' }).body.config.max_steps, 600);
});

test('the forms follow the API document: no limit, list or status is copied in the dashboard', () => {
  const changed = structuredClone(served);
  const s = changed.components.schemas;
  s.TrainConfig.properties.frames.maximum = 500;
  s.EvalConfig.properties.episodes.maximum = 7;
  s.EvalConfig.properties.n_obs.items.maximum = 3;
  s.EvalConfig.properties.thresholds.items.properties.metric.enum = ['success_rate'];
  s.EvalConfig.properties.scenario['x-fixed-worlds'] = ['ushape'];
  s.FlightConfig.properties.alpha.minimum = 0.5;
  s.FlightConfig.properties.scenario.enum = ['room1', 'map'];
  s.JobRequest.properties.name.maxLength = 3;
  useApiDocument(changed);
  try {
    assert.deepEqual(fields(train({ frames: '501' })), ['config.frames']);
    assert.deepEqual(fields(train({ name: 'abcd', frames: '100' })), ['name']);
    const small = (over) => evaluation({ n_obs: '2', episodes: '5', ...over });
    assert.deepEqual(small({}).errors, []);
    assert.deepEqual(fields(small({ episodes: '8' })), ['config.episodes']);
    assert.deepEqual(fields(small({ n_obs: '2, 4' })), ['config.n_obs']);
    assert.deepEqual(fields(small({ scenario: 'room2' })), ['config.scenario']);
    const rule = { agent: 'ART-IQN', n_obs: '2', metric: 'collision_rate', bound: 'max', value: '0.1' };
    assert.deepEqual(fields(small({ thresholds: [rule] })), ['config.thresholds[0].metric']);
    assert.deepEqual(fields(flight({ scenario: 'room1', alpha: '0.4' })), ['config.alpha']);
    assert.deepEqual(fields(flight({ scenario: 'representative' })), ['config.scenario']);
    assert.deepEqual(flight({ scenario: 'room1' }).errors, []);
  } finally {
    useApiDocument(served);
  }
  // And no copy lies about in the source: the status list and the enums live only in the API.
  const dir = new URL('../../web/js/', import.meta.url).pathname;
  const sources = [];
  const walk = (d) => {
    for (const e of readdirSync(d, { withFileTypes: true })) {
      if (e.isDirectory()) walk(join(d, e.name));
      else if (e.name.endsWith('.js')) sources.push([join(d, e.name), readFileSync(join(d, e.name), 'utf8')]);
    }
  };
  walk(dir);
  for (const [file, text] of sources) {
    assert.doesNotMatch(text, /'succeeded',\s*'failed',\s*'cancelled'/, `${file} lists the statuses`);
    assert.doesNotMatch(text, /'room1',\s*'room2',\s*'room3'/, `${file} lists the scenarios`);
    assert.doesNotMatch(text, /\bLIMITS\b|2 \*\* 53|10_000_000/, `${file} holds a limit`);
  }
});
