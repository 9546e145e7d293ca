// The editor's status line: what the engine's map reader says of the map being drawn.
import { h } from '../dom.js';
import { ApiError } from '../api.js';

export function errorText(err) {
  if (err instanceof ApiError) return err.field ? `${err.field}: ${err.message}` : err.message;
  return String(err);
}

export function checkLine() {
  return h('div', { class: 'scenario-check', role: 'status', 'data-testid': 'scenario-check' }, 'Checking…');
}

export function showPending(check) {
  check.className = 'scenario-check';
  check.dataset.state = 'pending';
  check.dataset.field = '';
  check.textContent = 'Checking…';
}

export function showFlyable(check, obstacles) {
  check.className = 'scenario-check ok';
  check.dataset.state = 'ok';
  check.textContent = `Flyable: start and goal are clear, ${obstacles} obstacle${obstacles === 1 ? '' : 's'}.`;
}

// `field` names the part of the map refused; undefined leaves the last one named as it was.
export function showRefused(check, text, field) {
  check.className = 'scenario-check bad';
  check.dataset.state = 'bad';
  if (field !== undefined) check.dataset.field = field;
  check.textContent = text;
}
