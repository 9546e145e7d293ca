// #/runs/ID : the live or stored view of one run, whatever its kind. This file holds the
// shared header (status kept live from the `jobs` topic, cancel / delete / follow-up links) and
// hands the body to the kind's own view.
import { h, toast } from '../dom.js';
import { api, jobOfRun } from '../api.js';
import { subscribe } from '../ws.js';
import { statusBadge, progressBar, pct, when, TERMINAL } from '../format.js';
import { mountTrainRun } from './train_run.js';
import { mountEvalRun } from './eval_run.js';
import { mountFlightRun } from './flight_run.js';
import { annotationPanel } from '../run_notes.js';

function runTimes(r) {
  return `created ${when(r.created_at)}` + (r.started_at ? ` · started ${when(r.started_at)}` : '') +
    (r.finished_at ? ` · finished ${when(r.finished_at)}` : '');
}

// A button that runs `act` once per click: disabled meanwhile, enabled again if it fails.
function actionButton(label, attrs, act) {
  const btn = h('button', { type: 'button', ...attrs }, label);
  btn.addEventListener('click', async () => {
    btn.disabled = true;
    try {
      await act();
    } catch (err) {
      toast(err.message, { error: true });
      btn.disabled = false;
    }
  });
  return btn;
}

async function cancelJobOf(r) {
  const job = await jobOfRun(r.id);
  if (!job) throw new Error('no job for this run');
  await api.cancel(job.id);
  toast(`Cancelling job ${job.id}`);
}

// What can be done with the run in its current status: cancel, follow-ups, links.
function runActions(r) {
  const items = [];
  if (!TERMINAL.has(r.status)) items.push(actionButton('Cancel job', { 'data-testid': 'cancel' }, () => cancelJobOf(r)));
  // A cancelled training saves its model too.
  if (r.kind === 'train' && (r.status === 'succeeded' || r.status === 'cancelled')) {
    const algo = r.config && r.config.algo === 'dqn' ? 'dqn' : 'iqn';
    items.push(h('a', { class: 'button', href: `#/launch?kind=eval&${algo}=${r.id}` }, 'Evaluate this model'));
    if (algo === 'iqn') items.push(h('a', { class: 'button', href: `#/launch?kind=flight&model=${r.id}` }, 'Fly it'));
    items.push(h('a', { class: 'button', href: `/api/v1/runs/${r.id}/model` }, 'Download model'));
  }
  if (r.kind === 'train' && ['interrupted', 'cancelled', 'failed'].includes(r.status)) {
    items.push(actionButton('Resume from checkpoint', {}, async () => {
      await api.resume(r.id);
      toast('Resumed from the last checkpoint');
    }));
  }
  items.push(h('a', { class: 'button', href: `#/compare?runs=${r.id}` }, 'Compare…'));
  if (r.kind !== 'train') items.push(h('a', { class: 'button', href: `#/runs/${r.id}/replay?episode=1` }, 'Replay'));
  items.push(h('a', { class: 'button', href: `/api/v1/runs/${r.id}/report`, target: '_blank', rel: 'noopener' }, 'Report JSON'));
  return items;
}

export function runHeader(container, run) {
  const badge = h('span', { 'data-testid': 'run-status' }, statusBadge(run.status));
  const bar = h('span', {}, progressBar(run.progress, run.status === 'succeeded'));
  const pctEl = h('span', { class: 'small muted', 'data-testid': 'run-progress' }, pct(run.progress));
  const outcome = h('span', { 'data-testid': 'run-outcome' }, run.outcome ? `outcome: ${run.outcome}` : '');
  const errorEl = h('div', { class: 'small', style: { color: 'var(--bad)' } }, run.error || '');
  const actionsEl = h('div', { class: 'actions' });
  const times = h('div', { class: 'small muted' });
  container.appendChild(h('div', { class: 'panel' },
    h('div', { class: 'run-head' },
      h('div', {},
        h('div', { class: 'kind', 'data-testid': 'run-kind' }, `${run.kind} run ${run.id}`,
          run.executor === 'slurm' ? ` · on Slurm${run.slurm_job_id ? ` (job ${run.slurm_job_id})` : ''}` : ''),
        h('h1', { 'data-testid': 'run-name' }, run.name),
        h('div', { class: 'row' }, badge, bar, pctEl, outcome),
        times, errorEl, annotationPanel(run)),
      actionsEl)));

  function update(r) {
    badge.replaceChildren(statusBadge(r.status));
    bar.replaceChildren(progressBar(r.progress, r.status === 'succeeded'));
    pctEl.textContent = pct(r.progress);
    outcome.textContent = r.outcome ? `outcome: ${r.outcome}` : '';
    errorEl.textContent = r.error || '';
    times.textContent = runTimes(r);
    actionsEl.replaceChildren(...runActions(r));
  }
  update(run);

  return {
    update,
    setProgress(f) {
      bar.replaceChildren(progressBar(f, false));
      pctEl.textContent = pct(f);
    },
  };
}

// Follows the run's job status on the `jobs` topic; calls onChange(run) with the re-read run.
// The run is also re-read whenever the socket (re)opens: a status change that happened while
// the page was loading or the socket was down is not missed.
export function followStatus(runId, onChange) {
  let timer = null;
  const reread = () => {
    clearTimeout(timer);
    timer = setTimeout(async () => {
      try { onChange(await api.run(runId)); } catch { /* deleted meanwhile */ }
    }, 100);
  };
  const sub = subscribe('jobs', {
    onOpen: reread,
    onMessage(m) {
      if (m.data && m.data.run_id === runId) reread();
    },
  });
  return () => { clearTimeout(timer); sub.close(); };
}

export async function mountRun(container, { id, query }) {
  let run;
  try {
    run = await api.run(id);
  } catch (err) {
    container.append(h('h1', {}, `Run ${id}`), h('p', { class: 'form-error' }, err.message), h('a', { href: '#/runs' }, 'All runs'));
    return null;
  }
  document.title = `${run.name} · run ${run.id} · ART-IQN`;
  const header = runHeader(container, run);
  const body = h('div');
  container.appendChild(body);
  const view = run.kind === 'train' ? mountTrainRun : run.kind === 'eval' ? mountEvalRun : mountFlightRun;
  // Status first, so nothing that happens while the view loads its history is lost.
  let viewHandle = null;
  let pending = null;
  const stopStatus = followStatus(run.id, (r) => {
    header.update(r);
    if (viewHandle && viewHandle.onRun) viewHandle.onRun(r); else pending = r;
  });
  try {
    viewHandle = await view(body, run, header, query);  // the query: a shared link's view
  } catch (err) {
    stopStatus();
    body.appendChild(h('p', { class: 'form-error' }, `This run cannot be shown: ${err.message}`));
    throw err;
  }
  if (pending && viewHandle && viewHandle.onRun) viewHandle.onRun(pending);
  return () => {
    stopStatus();
    if (viewHandle) viewHandle.destroy();
    document.title = 'ART-IQN Flight Lab';
  };
}
