// The API's own limits, enums and statuses, read once at start-up from /api/v1/openapi.json (the
// server fills its schemas in from the readers that enforce them), so the dashboard holds no copy.
// main.js loads it before the first view mounts; tests hand in a document with useApiDocument.

const state = { schemas: null };

export function useApiDocument(doc) {
  state.schemas = doc.components.schemas;
}

export async function loadApiSchema() {
  const res = await fetch('/api/v1/openapi.json');
  if (!res.ok) throw new Error(`openapi.json: HTTP ${res.status}`);
  useApiDocument(await res.json());
}

function schemas() {
  if (!state.schemas) throw new Error('the API schema is not loaded yet');
  return state.schemas;
}

const range = (p) => ({ min: p.minimum, max: p.maximum, open: Boolean(p.exclusiveMinimum) });

// Everything the launch forms check, in the shapes validate.js uses.
export function limits() {
  const s = schemas();
  const train = s.TrainConfig.properties;
  const evaluation = s.EvalConfig.properties;
  const flight = s.FlightConfig.properties;
  const rule = evaluation.thresholds.items.properties;
  return {
    name: s.JobRequest.properties.name.maxLength,
    presets: train.preset.enum,
    algos: train.algo.enum,
    frames: range(train.frames),
    seed: range(train.seed),
    episodes: range(evaluation.episodes),
    nObs: range(evaluation.n_obs.items),
    nObsCount: evaluation.n_obs.maxItems,
    evalPresets: evaluation.preset.enum,
    eta: range(evaluation.eta),
    quantileEpisodes: evaluation.trace_quantiles['x-max-episodes'],
    thresholds: evaluation.thresholds.maxItems,
    agentName: rule.agent.maxLength,
    agents: rule.agent.enum,
    metrics: rule.metric.enum,
    evalWorlds: evaluation.scenario['x-fixed-worlds'],
    modelFile: new RegExp(evaluation.iqn.oneOf[1].pattern),
    flightScenarios: flight.scenario.enum.filter((n) => n !== 'map'),
    alpha: range(flight.alpha),
    flightEta: range(flight.eta),
  };
}

export function runStatuses() {
  return schemas().RunStatus.enum;
}

export function isTerminalStatus(status) {
  return schemas().RunStatus['x-terminal'].includes(status);
}
