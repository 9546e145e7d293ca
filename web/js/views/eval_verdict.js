// An evaluation's pass rules (CI thresholds), judged by the report on the 95% bound: a banner
// and a line per rule, so a red gate says which rule failed and by how much.
import { h } from '../dom.js';
import { sig, TERMINAL } from '../format.js';

const plural = (n) => `rule${n > 1 ? 's' : ''}`;

export function verdictBox() {
  return h('div', { class: 'verdict hidden', 'data-testid': 'verdict', role: 'status' });
}

function headline(state, rules, failed, run) {
  if (state === 'pending') return `${rules.length} pass ${plural(rules.length)}, judged when the run ends`;
  if (state === 'pass') return `PASS: all ${rules.length} ${plural(rules.length)} hold`;
  return `FAIL: ${failed} of ${rules.length} ${plural(rules.length)} ${failed === 1 ? 'fails' : 'fail'}${run.status !== 'succeeded' ? ` (the run ${run.status})` : ''}`;
}

function ruleLine(r) {
  const bound = r.min !== undefined ? `≥ ${r.min}` : `≤ ${r.max}`;
  const side = r.min !== undefined ? 'lower' : 'upper';
  const seen = r.observed === null || r.observed === undefined ? (r.reason || 'no value')
    : `observed ${sig(r.observed, 3)}, judged on ${sig(r.judged_on, 3)}${r.metric === 'return_mean' ? '' : ` (${side} end of the 95% interval)`}`;
  return h('li', { 'data-rule-pass': String(Boolean(r.pass)) }, h('span', { class: `badge ${r.pass ? 'succeeded' : 'failed'}` }, r.pass ? 'pass' : 'fail'),
    ` ${r.agent} at n_obs ${r.n_obs}: ${r.metric} ${bound}; ${seen}`);
}

// Pending while the run is live; hidden when the evaluation has no rules.
export function renderVerdict(box, report, run) {
  const rules = report.thresholds || [];
  if (!rules.length) { box.classList.add('hidden'); return; }
  const failed = rules.filter((r) => !r.pass).length;
  const finished = TERMINAL.has(run.status);
  const state = !finished ? 'pending' : report.pass ? 'pass' : 'fail';
  box.className = `verdict ${state}`;
  box.dataset.state = state;
  box.replaceChildren(h('strong', {}, headline(state, rules, failed, run)), h('ul', {}, rules.map(ruleLine)));
}
