// A tiny element builder: h('a', {href: '#/runs', class: 'x', onclick: fn}, 'text', child).
// Text always goes in as text nodes, so run names and API messages can never inject markup.

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs || {})) {
    if (value === null || value === undefined || value === false) continue;
    if (key === 'class') el.className = value;
    else if (key === 'dataset') Object.assign(el.dataset, value);
    else if (key === 'style' && typeof value === 'object') Object.assign(el.style, value);
    else if (key.startsWith('on') && typeof value === 'function') el.addEventListener(key.slice(2), value);
    else if (key in el && typeof value !== 'string') el[key] = value;  // value, checked, disabled ...
    else el.setAttribute(key, value === true ? '' : String(value));
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.appendChild(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}

export function clear(el) {
  el.replaceChildren();
  return el;
}

let toastTimer = null;
// A short message at the bottom of the window (command accepted, delete failed, ...).
export function toast(message, { error = false, ms = 3500 } = {}) {
  let el = document.querySelector('.toast');
  if (!el) {
    el = h('div', { class: 'toast', role: 'status' });
    document.body.appendChild(el);
  }
  el.textContent = message;
  el.classList.toggle('error', error);
  el.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { el.hidden = true; }, ms);
}

export function banner(message, { error = false } = {}) {
  const el = document.getElementById('banner');
  if (!el) return;
  if (!message) {
    el.hidden = true;
    return;
  }
  el.textContent = message;
  el.classList.toggle('error', error);
  el.hidden = false;
}

// Calls fn at most once per animation frame, however often it is asked to.
export function rafThrottle(fn) {
  let pending = false;
  return () => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      fn();
    });
  };
}

export function figure(label, valueEl) {
  return h('div', { class: 'figure' }, h('span', { class: 'label' }, label), valueEl);
}
