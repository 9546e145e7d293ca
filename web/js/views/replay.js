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

const SPEEDS = [0.5, 1, 2, 4, 8];

// The head: the run and episode, previous / next and a picker that go to another episode.
function replayHeader(container, id, run, episode) {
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
  return { picker, next, info };
}

// The episode list (evaluations) names every stored episode; a flight has one.
function loadEpisodeList(id, episode, { picker, next, info }) {
  api.episodes(id, 10000, 0).then(({ episodes }) => {
    const list = episodes.length ? episodes : [{ idx: 1 }];
    picker.replaceChildren(...list.map((e) => h('option', { value: String(e.idx), selected: e.idx === episode },
      e.agent ? `#${e.idx} ${e.agent} n_obs ${e.n_obs} ep ${e.episode}: ${e.outcome}` : `#${e.idx}${e.outcome ? ': ' + e.outcome : ''}`)));
    next.disabled = !list.some((e) => e.idx > episode);
    const me = list.find((e) => e.idx === episode);
    if (me && me.agent) info.textContent = `${me.agent} · n_obs ${me.n_obs} · outcome ${me.outcome} · return ${num(me.return, 2)} · ${me.steps} steps`;
  }).catch(() => {});
}

// The episode's trajectory and its drawable steps, or null after saying why there is none.
async function loadSteps(container, id, episode) {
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
  return { world: traj.world, steps };
}

function playerControls(count) {
  return {
    slider: h('input', { type: 'range', min: '0', max: String(count - 1), value: '0', step: '1', 'aria-label': 'time', 'data-testid': 'slider' }),
    play: h('button', { type: 'button', 'data-testid': 'play' }, '▶ play'),
    speed: h('select', { 'aria-label': 'speed' }, SPEEDS.map((s) => h('option', { value: String(s), selected: s === 1 }, `${s}×`))),
    position: h('span', { class: 'readout', 'data-testid': 'position' }),
  };
}

// The nearest step to a time on the plots.
function nearestStep(t, tv) {
  let best = 0;
  for (let i = 0; i < t.length; i++) if (Math.abs(t[i] - tv) < Math.abs(t[best] - tv)) best = i;
  return best;
}

// Moves the replay to step i: arena, plots' marker, slider, position, and the address.
function showStep(player, i) {
  const { steps, panel, ui } = player;
  player.index = Math.max(0, Math.min(steps.length - 1, i));
  const s = steps[player.index];
  const n = steps[Math.min(steps.length - 1, player.index + 1)];
  // Evaluation steps carry no velocity: the heading is the way to the next point (0.1 s on).
  const frame = Number.isFinite(s.vx) ? s : { ...s, vx: (n.x - s.x) * 10, vy: (n.y - s.y) * 10 };
  panel.setTrailEnd(player.index);
  panel.showFrame(frame);
  ui.slider.value = String(player.index);
  ui.position.textContent = `${player.index + 1} / ${steps.length}`;
  if (player.started) player.link.set('step', player.index);
}

function stopPlaying(player) {
  clearInterval(player.timer);
  player.timer = null;
  player.ui.play.textContent = '▶ play';
}

function togglePlaying(player) {
  const { ui, steps } = player;
  if (player.timer) return stopPlaying(player);
  if (player.index >= steps.length - 1) showStep(player, 0);
  ui.play.textContent = '❚❚ pause';
  player.timer = setInterval(() => {
    if (player.index >= steps.length - 1) return stopPlaying(player);
    showStep(player, player.index + 1);
  }, 100 / Number(ui.speed.value));
}

// Slider, play / pause, speed, and the keys (arrows step, Space plays); returns the key listener.
function wirePlayer(player) {
  const { ui } = player;
  ui.slider.addEventListener('input', () => showStep(player, Number(ui.slider.value)));
  ui.play.addEventListener('click', () => togglePlaying(player));
  ui.speed.addEventListener('change', () => { if (player.timer) { stopPlaying(player); ui.play.click(); } });
  const onKey = (ev) => {
    if (ev.target && ['INPUT', 'SELECT', 'TEXTAREA'].includes(ev.target.tagName) && ev.target !== ui.slider) return;
    if (ev.key === 'ArrowRight' && ev.target !== ui.slider) { showStep(player, player.index + 1); ev.preventDefault(); }
    if (ev.key === 'ArrowLeft' && ev.target !== ui.slider) { showStep(player, player.index - 1); ev.preventDefault(); }
    if (ev.key === ' ') { ui.play.click(); ev.preventDefault(); }
  };
  document.addEventListener('keydown', onKey);
  return onKey;
}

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
  loadEpisodeList(id, episode, replayHeader(container, id, run, episode));
  const traj = await loadSteps(container, id, episode);
  if (!traj) return null;
  const { steps } = traj;
  const t = steps.map((s) => s.t);
  // started: the first showStep() is the link's step (or 0), not the reader's move.
  const player = { steps, index: 0, started: false, timer: null, link: linkedView(query), ui: playerControls(steps.length), panel: null };
  player.panel = createRiskPanel(container, {
    syncKey: `replay-${id}`,
    timeLabel: run.kind === 'eval' ? 'step' : 't (s)',
    title: `${run.name} episode ${episode}`,
    link: player.link,
    onSeek: (tv) => showStep(player, nearestStep(t, tv)),
  });
  const { ui, panel } = player;
  container.appendChild(h('div', { class: 'panel slider-row' }, ui.play, ui.speed, ui.slider, ui.position));
  panel.setWorld(traj.world || null);
  panel.setSeries(t, steps.map((s) => (Number.isFinite(s.rtv) ? s.rtv : null)), steps.map((s) => (Number.isFinite(s.alpha) ? s.alpha : null)),
    steps.map((s) => ({ x: s.x, y: s.y, rtv: s.rtv, alpha: s.alpha })));
  const onKey = wirePlayer(player);
  // A link's step, else the first.
  showStep(player, /^\d{1,9}$/.test(query.get('step') || '') ? Number(query.get('step')) : 0);
  player.started = true;

  return () => {
    player.link.destroy();
    stopPlaying(player);
    document.removeEventListener('keydown', onKey);
    panel.destroy();
  };
}
