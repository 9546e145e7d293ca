// #/runs/ID/replay?episode=N : a stored episode (evaluation) or flight, with a time slider that
// scrubs the arena (drone, lasers, trail so far), the RTV and alpha plots (a marker at the
// current time; a click on a plot jumps there) and, for flights, the return distribution.
// The address keeps the position (step=, the slider's index) and the plots' zoom and hidden
// series (view_state.js): a copied link opens the replay where the reader left it.
import { h } from '../dom.js';
import { api } from '../api.js';
import { createRiskPanel } from '../riskpanel.js';
import { linkedView } from '../view_state.js';
import { num } from '../format.js';

export async function mountReplay(container, { id, query }) {
  const episode = /^\d{1,9}$/.test(query.get('episode') || '') ? Number(query.get('episode')) : 1;
  let run;
  try {
    run = await api.run(id);
  } catch (err) {
    container.append(h('h1', {}, `Replay of run ${id}`), h('p', { class: 'form-error' }, err.message));
    return null;
  }
  document.title = `Replay ${run.name} #${episode} · ART-IQN`;
  const isEval = run.kind === 'eval';
  const go = (n) => { location.hash = `#/runs/${id}/replay?episode=${n}`; };

  const picker = h('select', { 'aria-label': 'episode', 'data-testid': 'episode-picker' });
  const prev = h('button', { type: 'button', disabled: episode <= 1 }, '← previous');
  const next = h('button', { type: 'button' }, 'next →');
  prev.addEventListener('click', () => go(episode - 1));
  next.addEventListener('click', () => go(episode + 1));
  picker.addEventListener('change', () => go(Number(picker.value)));
  const info = h('div', { class: 'small muted', 'data-testid': 'episode-info' });
  container.append(h('div', { class: 'panel' },
    h('div', { class: 'run-head' },
      h('div', {}, h('div', { class: 'kind' }, `${run.kind} run ${run.id} · replay`),
        h('h1', {}, `${run.name}: episode ${episode}`), info),
      h('div', { class: 'actions' }, prev, picker, next, h('a', { class: 'button', href: `#/runs/${id}` }, 'Back to the run')))));

  // The episode list (evaluations) names every stored episode; a flight has one.
  api.episodes(id, 10000, 0).then(({ episodes }) => {
    const list = episodes.length ? episodes : [{ idx: 1 }];
    picker.replaceChildren(...list.map((e) => h('option', { value: String(e.idx), selected: e.idx === episode },
      e.agent ? `#${e.idx} ${e.agent} n_obs ${e.n_obs} ep ${e.episode}: ${e.outcome}` : `#${e.idx}${e.outcome ? ': ' + e.outcome : ''}`)));
    next.disabled = !list.some((e) => e.idx > episode);
    const me = list.find((e) => e.idx === episode);
    if (me && me.agent) info.textContent = `${me.agent} · n_obs ${me.n_obs} · outcome ${me.outcome} · return ${num(me.return, 2)} · ${me.steps} steps`;
  }).catch(() => {});

  let traj;
  try {
    traj = await api.trajectory(id, episode);
  } catch (err) {
    container.append(h('p', { class: 'form-error', 'data-testid': 'replay-error' }, `No trajectory: ${err.message}`));
    return null;
  }
  const steps = (traj.steps || []).filter((s) => Number.isFinite(s.x) && Number.isFinite(s.y));
  if (!steps.length) {
    container.append(h('p', { class: 'muted' }, 'This trajectory has no steps.'));
    return null;
  }
  if (!traj.world) container.append(h('p', { class: 'muted small' }, 'This trajectory was stored without its map: only the arena walls are drawn.'));

  const t = steps.map((s) => s.t);
  const slider = h('input', { type: 'range', min: '0', max: String(steps.length - 1), value: '0', step: '1', 'aria-label': 'time', 'data-testid': 'slider' });
  const play = h('button', { type: 'button', 'data-testid': 'play' }, '▶ play');
  const speed = h('select', { 'aria-label': 'speed' }, [0.5, 1, 2, 4, 8].map((s) => h('option', { value: String(s), selected: s === 1 }, `${s}×`)));
  const position = h('span', { class: 'readout', 'data-testid': 'position' });

  let index = 0;
  let started = false;  // the first show() is the link's step (or 0): not the reader's move
  const link = linkedView(query);
  const panel = createRiskPanel(container, {
    syncKey: `replay-${id}`,
    timeLabel: isEval ? 'step' : 't (s)',
    title: `${run.name} episode ${episode}`,
    link,
    onSeek: (tv) => {
      let best = 0;
      for (let i = 0; i < t.length; i++) if (Math.abs(t[i] - tv) < Math.abs(t[best] - tv)) best = i;
      show(best);
    },
  });
  container.appendChild(h('div', { class: 'panel slider-row' }, play, speed, slider, position));
  panel.setWorld(traj.world || null);
  panel.setSeries(t, steps.map((s) => (Number.isFinite(s.rtv) ? s.rtv : null)), steps.map((s) => (Number.isFinite(s.alpha) ? s.alpha : null)),
    steps.map((s) => ({ x: s.x, y: s.y, rtv: s.rtv, alpha: s.alpha })));

  function show(i) {
    index = Math.max(0, Math.min(steps.length - 1, i));
    const s = steps[index];
    const n = steps[Math.min(steps.length - 1, index + 1)];
    // Evaluation steps carry no velocity: the heading is the way to the next point (0.1 s on).
    const frame = Number.isFinite(s.vx) ? s : { ...s, vx: (n.x - s.x) * 10, vy: (n.y - s.y) * 10 };
    panel.setTrailEnd(index);
    panel.showFrame(frame);
    slider.value = String(index);
    position.textContent = `${index + 1} / ${steps.length}`;
    if (started) link.set('step', index);
  }
  slider.addEventListener('input', () => show(Number(slider.value)));

  let timer = null;
  const stopPlay = () => { clearInterval(timer); timer = null; play.textContent = '▶ play'; };
  play.addEventListener('click', () => {
    if (timer) return stopPlay();
    if (index >= steps.length - 1) show(0);
    play.textContent = '❚❚ pause';
    timer = setInterval(() => {
      if (index >= steps.length - 1) return stopPlay();
      show(index + 1);
    }, 100 / Number(speed.value));
  });
  speed.addEventListener('change', () => { if (timer) { stopPlay(); play.click(); } });
  const onKey = (ev) => {
    if (ev.target && ['INPUT', 'SELECT', 'TEXTAREA'].includes(ev.target.tagName) && ev.target !== slider) return;
    if (ev.key === 'ArrowRight' && ev.target !== slider) { show(index + 1); ev.preventDefault(); }
    if (ev.key === 'ArrowLeft' && ev.target !== slider) { show(index - 1); ev.preventDefault(); }
    if (ev.key === ' ') { play.click(); ev.preventDefault(); }
  };
  document.addEventListener('keydown', onKey);
  // A link's step, else the first.
  show(/^\d{1,9}$/.test(query.get('step') || '') ? Number(query.get('step')) : 0);
  started = true;

  return () => {
    link.destroy();
    stopPlay();
    document.removeEventListener('keydown', onKey);
    panel.destroy();
  };
}
