// The dashboard end to end in a real browser: a real `artiqn serve` on loopback ephemeral ports
// with a fresh data folder, Debian's chromium driven headless by playwright-core (never a
// downloaded browser). Every step goes through the page as a person would: forms, links,
// sliders, buttons; the API is only read to wait for jobs and to check what the page claims.
//
//   node --test-reporter=spec tests/web/dashboard.test.mjs ARTIQN_BINARY SOURCE_DIR OUT_DIR
//
// (or ARTIQN_BINARY / ARTIQN_SOURCE_DIR / ARTIQN_WEB_OUT in the environment). Screenshots of
// every page go to OUT_DIR. Any console error or uncaught exception on a page fails its test,
// except the 4xx answers a test provokes on purpose.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const here = path.dirname(new URL(import.meta.url).pathname);
const binary = process.argv[2] || process.env.ARTIQN_BINARY || path.resolve(here, '../../build/artiqn');
const sourceDir = path.resolve(process.argv[3] || process.env.ARTIQN_SOURCE_DIR || path.resolve(here, '../..'));
const outDir = path.resolve(process.argv[4] || process.env.ARTIQN_WEB_OUT || path.join(os.tmpdir(), 'artiqn-web-test'));
const chromiumPath = process.env.ARTIQN_CHROMIUM || '/usr/bin/chromium';

const state = { ok: 0, steps: 0, server: null, dataDir: null, base: null, browser: null, context: null, page: null, errors: [], trainRun: null, evalRuns: [], flightRun: null };

function fail(message) {
  throw new Error(message);
}

async function loadPlaywright() {
  const entry = path.join(sourceDir, 'web/node_modules/playwright-core/index.mjs');
  if (!fs.existsSync(entry)) fail(`${entry} is missing: run "npm ci" in ${sourceDir}/web (scripts/setup does)`);
  return import(pathToFileURL(entry).href);
}

async function startServer() {
  state.dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'artiqn-web-'));
  const portFile = path.join(state.dataDir, 'ports.json');
  const log = fs.openSync(path.join(state.dataDir, 'server.log'), 'a');
  state.server = spawn(binary, ['serve', '--port', '0', '--ws-port', '0', '--data', state.dataDir,
    '--web', path.join(sourceDir, 'web'), '--migrations', path.join(sourceDir, 'migrations'),
    '--models', path.join(sourceDir, 'models'), '--port-file', portFile, '--max-jobs', '2'],
  { stdio: ['ignore', log, log] });
  let exited = null;
  state.server.on('exit', (code) => { exited = code; });
  for (let i = 0; i < 300; i++) {
    if (exited !== null) fail(`artiqn serve exited with ${exited}; see ${state.dataDir}/server.log`);
    if (fs.existsSync(portFile)) {
      const ports = JSON.parse(fs.readFileSync(portFile, 'utf8'));
      state.base = `http://127.0.0.1:${ports.http_port}`;
      return;
    }
    await sleep(100);
  }
  fail('artiqn serve did not write its port file within 30 s');
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function api(pathname, options = {}) {
  const res = await fetch(state.base + '/api/v1' + pathname, {
    method: options.method || 'GET',
    headers: options.body ? { 'Content-Type': 'application/json' } : {},
    body: options.body ? JSON.stringify(options.body) : options.method === 'POST' ? '' : undefined,
  });
  const text = await res.text();
  let body = null;
  try { body = JSON.parse(text); } catch { body = text; }
  return { status: res.status, body };
}

async function waitUntil(what, fn, timeoutMs = 60000, everyMs = 250) {
  const end = Date.now() + timeoutMs;
  let last;
  while (Date.now() < end) {
    last = await fn();
    if (last) return last;
    await sleep(everyMs);
  }
  fail(`timed out after ${timeoutMs / 1000} s waiting for ${what}`);
}

async function shot(name) {
  await state.page.screenshot({ path: path.join(outDir, `${name}.png`), fullPage: true });
}

// Console errors since the last check, less the ones matching `allowed` (regexps on "text @ url").
function takeErrors(allowed = []) {
  const errors = state.errors.filter((e) => !allowed.some((re) => re.test(e)));
  state.errors = [];
  return errors;
}
function assertNoConsoleErrors(allowed = []) {
  const errors = takeErrors(allowed);
  assert.deepEqual(errors, [], `console errors on the page:\n${errors.join('\n')}`);
}

async function goto(hash) {
  await state.page.goto(`${state.base}/${hash}`);
}

async function points(testId) {
  return Number(await state.page.getAttribute(`[data-plot="${testId}"]`, 'data-points'));
}

before(async () => {
  fs.mkdirSync(outDir, { recursive: true });
  if (!fs.existsSync(binary)) fail(`artiqn binary not found at ${binary}`);
  if (!fs.existsSync(chromiumPath)) fail(`${chromiumPath} is missing: apt-get install chromium (scripts/setup with ARTIQN_SETUP_TEST=1)`);
  const { chromium } = await loadPlaywright();
  await startServer();
  state.browser = await chromium.launch({
    executablePath: chromiumPath,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync'],
  });
  state.context = await state.browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  state.page = await state.context.newPage();
  state.page.setDefaultTimeout(30000);
  state.page.on('console', (m) => {
    if (m.type() === 'error') state.errors.push(`${m.text()} @ ${m.location().url}`);
  });
  state.page.on('pageerror', (e) => state.errors.push(`uncaught: ${e.message}`));
});

after(async () => {
  if (state.browser) await state.browser.close();
  if (state.server && state.server.exitCode === null) {
    state.server.kill('SIGTERM');
    await Promise.race([new Promise((r) => state.server.once('exit', r)), sleep(10000)]);
    if (state.server.exitCode === null) state.server.kill('SIGKILL');
  }
  if (state.dataDir && state.ok === state.steps) fs.rmSync(state.dataDir, { recursive: true, force: true });
  else if (state.dataDir) console.log(`server data and log kept for a look: ${state.dataDir}`);
  console.log(`screenshots: ${outDir}`);
});

// A test whose completion is counted: the server's data folder is removed when all completed.
function step(name, fn) {
  state.steps++;
  test(name, async (t) => {
    await fn(t);
    state.ok++;
  });
}

// A provoked 400 shows up as a failed resource load on the jobs endpoint: expected there only.
const LAUNCH_REFUSED = /Failed to load resource: the server responded with a status of (400|422).*\/api\/v1\/jobs$/;

step('the launch form names a bad field, from its own checks and from the API', async () => {
  const page = state.page;
  await goto('#/launch');
  await page.fill('input[name=frames]', '0');
  await page.click('[data-testid=submit]');
  const own = page.locator('[data-error-for="config.frames"]');
  // The form's message carries the API's published limit (openapi.json), not a copy.
  const frames = (await api('/openapi.json')).body.components.schemas.TrainConfig.properties.frames;
  const limit = `must be in [${frames.minimum}, ${frames.maximum.toLocaleString('en-US')}]`;
  await assert.doesNotReject(own.filter({ hasText: limit }).waitFor());
  assert.equal((await api('/runs')).body.total, 0, 'a refused form must not launch anything');
  await page.fill('input[name=frames]', '12.5');
  await page.click('[data-testid=submit]');
  await own.filter({ hasText: 'must be an integer' }).waitFor();
  await shot('launch-field-error');

  // The API's own verdict: a model file the server does not have.
  await page.click('[data-testid=tab-eval]');
  await page.waitForSelector('[data-testid=eval-form]');
  await page.fill('input[name="config.iqn-file"]', 'models/not-there.model');
  await page.fill('input[name=episodes]', '5');
  await page.click('[data-testid=submit]');
  const fromApi = page.locator('[data-error-for="config.iqn"]');
  await fromApi.filter({ hasText: 'does not exist' }).waitFor();
  assert.match(await fromApi.textContent(), /models\/not-there\.model does not exist/);
  assert.equal((await api('/runs')).body.total, 0);
  await shot('launch-api-error');

  // A nested key the API refuses is shown with its whole path beside the extra-settings box.
  for (const [extra, key] of [['{"treads": 1}', 'config.treads'], ['{"net": {"hidden": 0}}', 'config.net.hidden']]) {
    await goto('#/launch?kind=train');
    await page.fill('input[name=frames]', '1000');
    await page.fill('textarea[name=advanced]', extra);
    await page.click('[data-testid=submit]');
    const box = page.locator('[data-error-for="config"]');
    await box.filter({ hasText: key }).waitFor();
    assert.match(await box.textContent(), new RegExp(`^${key.replace(/\./g, '\\.')}: `));
  }
  assert.equal((await api('/runs')).body.total, 0);
  assertNoConsoleErrors([LAUNCH_REFUSED]);
});

step('a training launched from the form shows its curves growing live', async () => {
  const page = state.page;
  await goto('#/launch?kind=train');
  await page.fill('input[name=name]', 'web-train');
  await page.selectOption('select[name=preset]', 'paper');
  await page.fill('input[name=frames]', '1500');
  await page.fill('input[name=seed]', '7');
  // A held-out check every 400 frames (2 environments per n_obs), so the short run shows some.
  await page.fill('textarea[name=advanced]', '{"threads": 1, "heldout_every_frames": 400, "heldout_episodes": 2}');
  await page.click('[data-testid=submit]');
  await page.waitForURL(/#\/runs\/\d+$/);
  state.trainRun = Number(page.url().match(/#\/runs\/(\d+)$/)[1]);
  assert.equal(await page.textContent('[data-testid=run-name]'), 'web-train');

  // The return plot gains points from WebSocket events, without a reload.
  const first = await waitUntil('two episodes on the return plot', async () => (await points('return')) >= 2 && (await points('return')), 90000, 200);
  // The user zooms into the first episodes and hides the raw return: live episodes keep both.
  const view = async (id) => page.locator(`[data-plot="${id}"]`).evaluate((el) => ({ view: el.dataset.view, min: Number(el.dataset.xMin), max: Number(el.dataset.xMax) }));
  const over = await page.locator('[data-plot="return"] .u-over').boundingBox();
  await page.mouse.move(over.x + 2, over.y + over.height / 2);
  await page.mouse.down();
  await page.mouse.move(over.x + over.width * 0.5, over.y + over.height / 2 + 5, { steps: 5 });
  await page.mouse.up();
  const zoomed = await view('return');
  assert.equal(zoomed.view, 'user', 'a drag is the user\'s zoom');
  await page.locator('[data-plot="return"] .u-legend .u-series').nth(1).click();  // "raw"
  const grown = await waitUntil('more episodes on the return plot', async () => {
    const n = await points('return');
    return n > first ? n : 0;
  }, 90000, 200);
  assert.ok(grown > first);
  assert.deepEqual(await view('return'), zoomed, 'live episodes must not reset the zoom');
  assert.ok(await page.locator('[data-plot="return"] .u-legend .u-series').nth(1).evaluate((el) => el.classList.contains('u-off')), 'the hidden series stays hidden');
  // Follow latest: the window keeps its width and slides to the newest episode.
  await page.check('[data-testid=follow-latest]');
  const before = await points('return');
  await waitUntil('an episode past the zoomed window', async () => (await points('return')) > before, 90000, 200);
  const slid = await view('return');
  assert.ok(Math.abs((slid.max - slid.min) - (zoomed.max - zoomed.min)) < 1e-6 * Math.max(1, zoomed.max), `width kept: ${JSON.stringify([zoomed, slid])}`);
  assert.ok(slid.max > zoomed.max, 'the window follows the newest episode');
  await page.uncheck('[data-testid=follow-latest]');
  await page.click('[data-testid=full-range]');
  assert.equal((await view('return')).view, 'full');
  await page.locator('[data-plot="return"] .u-legend .u-series').nth(1).click();  // "raw" back on
  assert.ok((await points('rates')) >= 1, 'rates plot has points');
  assert.ok((await points('loss')) >= 1, 'loss plot has points');
  assert.ok((await points('explore')) >= 1, 'epsilon/alpha plot has points');
  await waitUntil('a held-out check on its plot', async () => (await points('heldout')) >= 1, 90000, 200);
  const episodesShown = Number((await page.textContent('[data-testid=fig-episodes]')).replace(/,/g, ''));
  assert.ok(episodesShown >= 2, `episodes figure ${episodesShown}`);
  assert.match(await page.textContent('[data-testid=fig-fps]'), /^\d+(\.\d)?$/);
  await shot('train-live');

  // The runs list follows the status live on the `jobs` topic.
  await goto('#/runs');
  const badge = page.locator(`tr[data-run="${state.trainRun}"] .badge`);
  await badge.waitFor();
  await page.locator(`tr[data-run="${state.trainRun}"] .badge[data-status=succeeded]`).waitFor({ timeout: 150000 });
  await shot('runs-after-training');

  // The stored run draws the same history from the decimated metrics.
  await goto(`#/runs/${state.trainRun}`);
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
  const stored = await waitUntil('the stored curve', async () => points('return'), 15000);
  assert.ok(stored >= grown, `stored curve ${stored} points, live had ${grown}`);
  // The checks after 400 and 800 frames and the one at the end, from the stored metrics.
  const { body: held } = await api(`/runs/${state.trainRun}/metrics?keys=heldout_success_n6,heldout_collision_n12`);
  assert.ok(held.series.heldout_success_n6.steps.length >= 2, JSON.stringify(held));
  assert.equal(await points('heldout'), held.series.heldout_success_n6.steps.length);
  await shot('train-done');
  assertNoConsoleErrors();
});

// What a plot draws: uPlot's own data columns and scales.
async function drawn(testId) {
  return state.page.locator(`[data-plot="${testId}"]`).evaluate((el) => ({
    data: el.uplot.data.map((c) => Array.from(c)),
    xLabel: el.uplot.axes[0].label,
    yDistr: el.uplot.scales.y.distr,
    title: el.querySelector('h3') ? el.querySelector('h3').textContent : '',
  }));
}

// The return plot as drawn once its smoothed line is near `want` (episode -> value) wherever it
// has a point: the training page redraws on the animation frame after a change of the
// smoothing, so a read right after setting it can still see the old line. After 10 s it is
// returned as it is, for the assertions to say what differs.
async function smoothedReturnDrawn(want, near) {
  let d = null;
  await waitUntil('the smoothed return redrawn', async () => {
    d = await drawn('return');
    return d.data[0].every((x, i) => d.data[2][i] === null || near(d.data[2][i], want.get(x)));
  }, 10000).catch(() => {});
  return d;
}

async function setSmoothing(weight) {
  await state.page.locator('[data-testid=smoothing]').evaluate((el, w) => {
    el.value = String(w);
    el.dispatchEvent(new Event('input', { bubbles: true }));
  }, weight);
}

step('a training page smooths, rescales and re-bases its x axis as the reader chooses', async () => {
  const page = state.page;
  await goto(`#/runs/${state.trainRun}`);
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
  await waitUntil('the stored curve', async () => points('return'), 15000);
  const { body } = await api(`/runs/${state.trainRun}/episodes?limit=100000`);
  const episodes = body.episodes;
  assert.ok(episodes.length >= 3, `${episodes.length} episodes`);
  const returnOf = new Map(episodes.map((e) => [e.episode, e.return]));

  // Smoothing 0: the smoothed line is every episode's own return.
  await setSmoothing(0);
  let d = await smoothedReturnDrawn(returnOf, (got, want) => Math.abs(got - want) < 1e-9);
  const pairs = d.data[0].map((x, i) => [x, d.data[2][i]]).filter(([, y]) => y !== null);
  assert.equal(pairs.length, episodes.length);
  for (const [x, y] of pairs) assert.ok(Math.abs(y - returnOf.get(x)) < 1e-9, `episode ${x}: ${y} vs ${returnOf.get(x)}`);

  // 0.6: TensorBoard's debiased EMA, computed here from the API's returns.
  await setSmoothing(0.6);
  assert.equal(await page.textContent('[data-testid=smoothing-value]'), '0.60');
  const ema = new Map();
  episodes.reduce((acc, e, n) => {
    const next = 0.6 * acc + 0.4 * e.return;
    ema.set(e.episode, next / (1 - 0.6 ** (n + 1)));
    return next;
  }, 0);
  d = await smoothedReturnDrawn(ema, (got, want) => Math.abs(got - want) < 1e-6 * Math.max(1, Math.abs(want)));
  let last = 0;
  episodes.forEach((e, n) => {
    last = 0.6 * last + 0.4 * e.return;
    const want = last / (1 - 0.6 ** (n + 1));
    const got = d.data[2][d.data[0].indexOf(e.episode)];
    assert.ok(Math.abs(got - want) < 1e-6 * Math.max(1, Math.abs(want)), `episode ${e.episode}: ${got} vs ${want}`);
  });

  // x by frames, then by wall time: each episode's own frames and elapsed minutes.
  await page.selectOption('[data-testid=x-axis]', 'frames');
  await waitUntil('the frames axis', async () => (await drawn('return')).xLabel === 'frames', 10000);
  d = await drawn('return');
  const framesOf = new Set(episodes.map((e) => e.frames));
  for (const x of d.data[0]) assert.ok(framesOf.has(x), `x ${x} is no episode's frames`);
  assert.equal(Math.max(...d.data[0]), episodes[episodes.length - 1].frames);
  const heldout = await drawn('heldout');
  assert.ok(heldout.data[0].length >= 1 && heldout.data[0].every((x) => framesOf.has(x)), JSON.stringify(heldout.data[0]));
  await page.selectOption('[data-testid=x-axis]', 'wall');
  await waitUntil('the wall-time axis', async () => (await drawn('return')).xLabel === 'wall time (min)', 10000);
  d = await drawn('rates');
  const wall = episodes.map((e) => e.elapsed_s / 60);
  assert.deepEqual(d.data[0].map((x) => x.toFixed(9)), wall.map((x) => x.toFixed(9)));
  assert.equal(await page.locator('.plot').count(), 5, 'a new axis replaces the cards, it does not add any');

  // A legend's series toggles by keyboard: Tab reaches it, Enter and Space toggle it.
  const legendRow = page.locator('[data-plot="return"] .u-legend .u-series').nth(1);
  assert.equal(await legendRow.getAttribute('tabindex'), '0');
  await legendRow.focus();
  await page.keyboard.press('Enter');
  await waitUntil('the raw return hidden', async () => legendRow.evaluate((el) => el.classList.contains('u-off')), 5000);
  assert.equal(await legendRow.getAttribute('aria-pressed'), 'false');
  await page.keyboard.press(' ');
  await waitUntil('the raw return shown', async () => legendRow.evaluate((el) => !el.classList.contains('u-off')), 5000);

  // Any plot downloads as a PNG: the drawn canvas with its title above and its legend below.
  const [pngFile] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=png-return]')]);
  assert.equal(pngFile.suggestedFilename(), 'Return.png');
  const bytes = fs.readFileSync(await pngFile.path());
  assert.deepEqual([...bytes.subarray(0, 8)], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], 'a PNG file');
  const canvas = await page.locator('[data-plot="return"] canvas').evaluate((c) => ({ w: c.width, h: c.height }));
  assert.equal(bytes.readUInt32BE(16), canvas.w, 'as wide as the drawn plot');
  assert.ok(bytes.readUInt32BE(20) > canvas.h, 'taller than the plot: title and legend added');

  // Log scale on the loss: a log-distributed y, zero losses (no learning step yet) left out.
  await page.check('[data-testid=log-y]');
  await waitUntil('the log loss', async () => (await drawn('loss')).yDistr === 3, 10000);
  d = await drawn('loss');
  assert.match(d.title, /log scale/);
  assert.ok(d.data[1].every((v) => v === null || v > 0), 'only positive losses on a log scale');
  await shot('train-prefs');

  // The choice is the reader's: it holds across a reload and in the compare view.
  await page.reload();
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
  assert.equal(await page.inputValue('[data-testid=x-axis]'), 'wall');
  assert.ok(await page.isChecked('[data-testid=log-y]'));
  await goto(`#/compare?runs=${state.trainRun}`);
  await page.locator('[data-plot="compare-return"]').waitFor();
  assert.equal(await page.textContent('[data-testid=smoothing-value]'), '0.60');
  const before = (await drawn('compare-return')).data[1];
  await setSmoothing(0);
  const raw = await drawn('compare-return');
  assert.deepEqual(raw.data[1], raw.data[2], 'smoothing 0 draws the raw curve');
  assert.notDeepEqual(before, raw.data[1]);
  await page.evaluate(() => localStorage.removeItem('artiqn.plots'));
  assertNoConsoleErrors();
});

step('a training stopped by its episode cap says so beside its frames', async () => {
  const page = state.page;
  const { status, body } = await api('/jobs', { method: 'POST', body: { kind: 'train', name: 'web-capped',
    config: { preset: 'paper', frames: 5000, max_episodes: 2, threads: 1, heldout_every_frames: 0 } } });
  assert.equal(status, 201, JSON.stringify(body));
  await waitUntil('the capped run to end', async () => (await api(`/runs/${body.run_id}`)).body.status === 'succeeded', 90000);
  await goto(`#/runs/${body.run_id}`);
  await page.locator('[data-testid=fig-capped]', { hasText: 'ended at max_episodes (2)' }).waitFor();
  const frames = Number((await page.textContent('[data-testid=fig-frames]')).split('/')[0].replace(/,/g, ''));
  assert.ok(frames > 0 && frames < 5000, `frames ${frames}`);
  // A run that spent its whole budget says nothing of the kind.
  await goto(`#/runs/${state.trainRun}`);
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
  await waitUntil('the figures', async () => /\d/.test(await page.textContent('[data-testid=fig-frames]')), 10000);
  assert.equal(await page.textContent('[data-testid=fig-capped]'), '');
  assertNoConsoleErrors();
});

// Fills pass rule `i` of the evaluation form (adding its row first).
async function fillRule(i, { agent, nObs, metric, bound, value }) {
  const page = state.page;
  if ((await page.locator(`[data-rule="${i}"]`).count()) === 0) await page.click('[data-testid=add-threshold]');
  const row = page.locator(`[data-rule="${i}"]`);
  await row.locator('select[aria-label=agent]').selectOption(agent);
  await row.locator('input[aria-label=n_obs]').fill(String(nObs));
  await row.locator('select[aria-label=metric]').selectOption(metric);
  await row.locator('select[aria-label=bound]').selectOption(bound);
  await row.locator('input[aria-label=value]').fill(String(value));
}

async function launchEvalFromForm(seed, name, { quantiles = false, rules = false } = {}) {
  const page = state.page;
  await goto('#/launch?kind=eval');
  await page.waitForSelector(`select[name="config.iqn-run"] option[value="${state.trainRun}"]`, { state: 'attached' });
  await page.fill('input[name=name]', name);
  await page.selectOption('select[name="config.iqn-run"]', String(state.trainRun));
  await page.fill('input[name=n_obs]', '2, 6');
  await page.fill('input[name=episodes]', '4');
  await page.fill('input[name=seed]', String(seed));
  if (quantiles) await page.check('input[name=trace_quantiles]');
  if (rules) {
    // A rule on an n_obs the evaluation does not fly is refused at launch, beside that rule.
    await fillRule(0, { agent: 'ART-IQN', nObs: 12, metric: 'collision_rate', bound: 'max', value: 1 });
    await page.click('[data-testid=submit]');
    await page.locator('[data-error-for="config.thresholds[0].n_obs"]', { hasText: '12 is not evaluated here' }).waitFor();
    await fillRule(0, { agent: 'ART-IQN', nObs: 6, metric: 'collision_rate', bound: 'max', value: 1 });
    // 4 of 4 would still leave the interval's lower end near 0.5: this one cannot pass.
    await fillRule(1, { agent: 'ART-IQN', nObs: 2, metric: 'success_rate', bound: 'min', value: 0.99 });
  }
  // Counts the running (live, provisional) Table II cells the page shows while the run goes on.
  await page.evaluate(() => {
    window.__runningSeen = 0;
    if (window.__runningObserver) window.__runningObserver.disconnect();
    window.__runningObserver = new MutationObserver(() => {
      window.__runningSeen = Math.max(window.__runningSeen, document.querySelectorAll('[data-testid=table2] td.running').length);
    });
    window.__runningObserver.observe(document.body, { subtree: true, childList: true });
  });
  await page.click('[data-testid=submit]');
  await page.waitForURL(/#\/runs\/\d+$/);
  const run = Number(page.url().match(/#\/runs\/(\d+)$/)[1]);
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor({ timeout: 90000 });
  // 8 agents (IQN at 5 alphas, ART-IQN, Oracle and Reactive) x 2 n_obs.
  await waitUntil('Table II on the eval page', async () => (await page.locator('[data-testid=table2] tbody tr').count()) === 8, 20000);
  // The table filled in live, cell by cell, before the evaluator's rows replaced every cell.
  await waitUntil('the evaluator\'s rows in every cell', async () => (await page.locator('[data-testid=table2] td.running').count()) === 0, 20000);
  assert.ok(await page.evaluate(() => window.__runningSeen) > 0, 'running cells were shown while episodes arrived');
  if (rules) {
    // A running cell, once complete, is what the evaluator reports: the same rates, Wilson
    // intervals, return mean and sd, navigation time and splits, from the stored episodes.
    const report = (await api(`/runs/${run}/report`)).body;
    const { body: eps } = await api(`/runs/${run}/episodes?limit=1000`);
    const mine = await page.evaluate(async ({ rows, episodes }) => {
      const { runningRow } = await import('/js/table2.js');
      return rows.map((r) => runningRow(r.agent, r.n_obs, episodes, r.episodes));
    }, { rows: report.eval, episodes: eps.episodes });
    const close = (a, b, what) => assert.ok(Math.abs(a - b) <= 1e-6 * Math.max(1, Math.abs(b)), `${what}: ${a} vs ${b}`);
    report.eval.forEach((r, i) => {
      const m = mine[i];
      const what = `${r.agent} n_obs ${r.n_obs}`;
      for (const k of ['episodes', 'successes', 'detours', 'unseen_collisions']) assert.equal(m[k], r[k], `${what} ${k}`);
      for (const k of ['success', 'collision', 'timeout']) {
        close(m[`${k}_rate`], r[`${k}_rate`], `${what} ${k}_rate`);
        close(m[`${k}_ci`][0], r[`${k}_ci`][0], `${what} ${k}_ci lo`);
        close(m[`${k}_ci`][1], r[`${k}_ci`][1], `${what} ${k}_ci hi`);
      }
      close(m.return_mean, r.return_mean, `${what} return_mean`);
      close(m.return_sd, r.return_sd, `${what} return_sd`);
      if (r.successes > 0) close(m.nav_time_s, r.nav_time_s, `${what} nav_time_s`);
      assert.equal(m.line_blocked.successes, r.line_blocked.successes, `${what} blocked successes`);
      assert.equal(m.line_blocked.episodes, r.line_blocked.episodes, `${what} blocked episodes`);
    });
  }
  if (rules) {
    // The verdict: a FAIL banner and each rule with its status, as the report judged them.
    const verdict = page.locator('[data-testid=verdict]');
    await verdict.locator('strong', { hasText: 'FAIL: 1 of 2 rules fails' }).waitFor();
    assert.deepEqual(await verdict.locator('li').evaluateAll((lis) => lis.map((li) => li.dataset.rulePass)), ['true', 'false']);
    const report = (await api(`/runs/${run}/report`)).body;
    assert.equal(report.pass, false);
    assert.deepEqual(report.thresholds.map((r) => r.pass), [true, false]);
  } else {
    assert.ok(await page.locator('[data-testid=verdict]').evaluate((el) => el.classList.contains('hidden')), 'no rules, no verdict');
  }
  // Every live row redrew the success plot: it is still one card.
  assert.equal(await page.locator('[data-plot=success-vs-nobs]').count(), 1, 'one success-vs-n_obs card');
  // The run was opened while queued: its episodes were drawn as they finished, the last one stays.
  await waitUntil('the latest episode drawn', async () =>
    /n_obs \d+ · episode \d+ · \d+ steps/.test(await page.locator('[data-testid=live-episode]').textContent()), 10000);
  assert.ok(Number(await page.locator('[data-testid=live-episode-box] [data-testid=arena]').getAttribute('data-trail')) > 1,
    'the live arena has a trail');
  // With the distributions traced, the live episode shows its return distribution too, unless
  // it is one of the agents that do not learn (they have none).
  // Read in one go, and waited for: episodes still streaming in replace the label and the
  // panel one after the other, so two separate reads can straddle an update.
  const liveShown = () => page.evaluate(() => ({
    agent: document.querySelector('[data-testid=live-episode]').textContent.split(' · ')[0],
    hidden: document.querySelector('[data-testid=live-episode-box] [data-plot=dist]').classList.contains('hidden'),
  }));
  const isLearnt = (agent) => !['Oracle', 'Reactive'].includes(agent);
  let shown;
  const holds = async () => {
    shown = await liveShown();
    return shown.hidden === !(quantiles && isLearnt(shown.agent));
  };
  for (const end = Date.now() + 10000; !(await holds()) && Date.now() < end;) await sleep(250);
  assert.equal(shown.hidden, !(quantiles && isLearnt(shown.agent)),
    `distribution shown iff traced and learnt (${shown.agent})`);
  const learnt = isLearnt(shown.agent);
  if (quantiles && !learnt) {
    // A learnt agent's episode of the same run shows it in its replay.
    const { body: eps } = await api(`/runs/${run}/episodes?limit=100`);
    const iqn = eps.episodes.find((e) => e.agent === 'ART-IQN');
    await goto(`#/runs/${run}/replay?episode=${iqn.idx}`);
    await waitUntil('the replayed return distribution', async () => (await points('dist')) === 8, 10000);
  }
  return run;
}

step('two evaluations of the trained model compare in Table II, with a CSV', async () => {
  assert.ok(state.trainRun, 'needs the training run of the previous test');
  const page = state.page;
  const a = await launchEvalFromForm(11, 'web-eval-a', { rules: true });
  await waitUntil('the episode list', async () => /^64 \/ 64 episodes/.test(await page.textContent('[data-testid=episode-count]')), 20000);
  // The page's CSV and the API's export are the same table, byte for byte.
  const [pageCsv] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=csv]')]);
  const apiCsv = await (await fetch(`${state.base}/api/v1/runs/${a}/export?format=csv`)).text();
  assert.equal(fs.readFileSync(await pageCsv.path(), 'utf8'), apiCsv);
  await shot('eval-run');
  const b = await launchEvalFromForm(12, 'web-eval-b', { quantiles: true });
  state.evalRuns = [a, b];

  await goto(`#/compare?runs=${a},${b}`);
  const table = page.locator('[data-testid=table2]');
  await table.waitFor();
  const groups = await table.locator('thead th.group').allTextContents();
  assert.deepEqual(groups, ['n_obs = 2', 'n_obs = 6']);
  const sub = await table.locator('thead tr').nth(1).locator('th').allTextContents();
  assert.deepEqual(sub.slice(0, 7), ['Return', 'Success', 'Collision', 'Timeout', 'Nav. time (s)', 'Detour', 'Success, line blocked']);
  assert.equal(await table.locator('tbody tr').count(), 16, '8 agents x 2 runs');
  const labels = await table.locator('tbody td.agent').allTextContents();
  assert.ok(labels.includes(`run ${a} · ART-IQN`) && labels.includes(`run ${b} · IQN(0.1)`), labels.join(', '));
  // The marked cells are exactly the separated bests of their column, computed here from the
  // API's rows: the one top value (highest return, success, blocked-line success; lowest
  // collision, timeout, navigation time) whose 95% interval is clear of every other cell's.
  const { body: cmp } = await api(`/compare?runs=${a},${b}`);
  const expected = [];
  const se = (mean, sd, n) => (Number.isFinite(mean) && Number.isFinite(sd) && n > 0 ? [mean - 1.96 * sd / Math.sqrt(n), mean + 1.96 * sd / Math.sqrt(n)] : null);
  // The detour share is a diagnostic: never marked.
  const metrics = {
    return: [(x) => x.return_mean, 1, (x) => se(x.return_mean, x.return_sd, x.episodes)],
    success: [(x) => x.success_rate, 1, (x) => x.success_ci],
    collision: [(x) => x.collision_rate, -1, (x) => x.collision_ci],
    timeout: [(x) => x.timeout_rate, -1, (x) => x.timeout_ci],
    nav: [(x) => x.nav_time_s, -1, (x) => (x.successes > 1 ? se(x.nav_time_s, x.nav_time_sd, x.successes) : null)],
    blocked: [(x) => (x.line_blocked ? x.line_blocked.success_rate : null), 1, (x) => (x.line_blocked ? x.line_blocked.success_ci : null)],
  };
  let separated = 0;
  for (const n of [2, 6]) {
    for (const [col, [value, sign, ci]] of Object.entries(metrics)) {
      const cells = cmp.runs.flatMap((r) => r.eval.filter((x) => x.n_obs === n && Number.isFinite(value(x)))
        .map((x) => ({ label: `run ${r.id} · ${x.agent}`, v: sign * value(x), ci: ci(x) })));
      if (cells.length < 2) continue;
      const top = Math.max(...cells.map((c) => c.v));
      const tops = cells.filter((c) => Math.abs(c.v - top) < 1e-12);
      if (tops.length !== 1 || !tops[0].ci) continue;
      const w = tops[0];
      const clear = cells.every((c) => c === w || (c.ci && (sign > 0 ? w.ci[0] > c.ci[1] : w.ci[1] < c.ci[0])));
      if (clear) { expected.push(`${w.label}|${n}:${col}`); separated++; }
    }
  }
  const marked = await table.locator('td.best').evaluateAll((tds) => tds.map((td) => `${td.closest('tr').querySelector('td.agent').textContent}|${td.dataset.col}`));
  assert.deepEqual(marked.sort(), expected.sort(), 'best-in-column marks');
  // 16 lines of 4 episodes: most tops are inside the others' noise and go unmarked.
  const tops = 2 * Object.keys(metrics).length;
  assert.ok(separated < tops, `${separated} of ${tops} columns have a separated best`);
  // Each rate cell carries its confidence interval.
  assert.match(await table.locator('tbody tr').first().locator('td[data-col="2:success"]').textContent(), /\d+%\[\d+%, \d+%\]/);
  // The Oracle knows the map: it solves every environment; its detour cell counts successes, and
  // a blocked-line cell (where the suite has such maps) its maps with their interval.
  const oracle = table.locator(`tbody tr[data-agent="Oracle"][data-run="${a}"]`);
  assert.match(await oracle.locator('td[data-col="6:success"]').textContent(), /^100%/);
  assert.match(await oracle.locator('td[data-col="6:detour"]').textContent(), /^(\d+%\d+\/4|–)$/);
  assert.match(await oracle.locator('td[data-col="6:blocked"]').textContent(), /^(\d+%\d+\/\d+ \[\d+%, \d+%\]|–)$/);
  await page.locator('[data-plot=success-vs-nobs]').waitFor();

  const [download] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=csv]')]);
  const csv = fs.readFileSync(await download.path(), 'utf8').trim().split('\n');
  assert.match(csv[0], /^run_id,run_name,agent,n_obs,episodes,return_mean,return_sd,return_ci_lo,return_ci_hi,success_rate/);
  assert.equal(csv.length, 1 + 32, 'a header and 2 runs x 8 agents x 2 n_obs rows');
  assert.match(csv[0], /,detour_share,unseen_collisions,line_blocked_episodes,/);
  await shot('compare');
  assertNoConsoleErrors([LAUNCH_REFUSED]);  // the rule on n_obs 12, refused on purpose

  // The configs side by side: the two differ in seed, pass rules and traced distributions, not
  // in their model or their episodes.
  const config = page.locator('[data-testid=config-table]');
  const differs = await config.locator('thead th.differs').evaluateAll((ths) => ths.map((th) => th.dataset.key));
  assert.ok(differs.includes('seed') && differs.includes('trace_quantiles'), differs.join(', '));
  assert.ok(!differs.includes('episodes') && !differs.includes('iqn.run'), differs.join(', '));
  assert.equal(await config.locator(`tbody tr[data-run="${b}"] td[data-key=seed]`).textContent(), '12');
  // The model is shown though it is the same, and a rule list reads as its JSON.
  assert.ok(await config.locator('thead th[data-key=iqn]').count() === 1, 'the model column');
  assert.match(await config.locator(`tbody tr[data-run="${a}"] td[data-key=thresholds]`).textContent(), /^\[\{"agent":"ART-IQN"/);
  assert.equal(await page.locator('[data-testid=seed-group]').count(), 0, 'different settings are not seeds of one evaluation');
});

step('evaluations of the same models on different seeds are grouped with t intervals', async () => {
  const page = state.page;
  const [a, b] = state.evalRuns;
  // b again on suite seed 13, through the API with b's own stored config.
  const { body: run } = await api(`/runs/${b}`);
  const config = { ...run.config, seed: 13 };
  const { status, body } = await api('/jobs', { method: 'POST', body: { kind: 'eval', name: 'web-eval-c', config } });
  assert.equal(status, 201, JSON.stringify(body));
  const c = body.run_id;
  await waitUntil('the third evaluation', async () => (await api(`/runs/${c}`)).body.status === 'succeeded', 90000);
  await goto(`#/compare?runs=${a},${b},${c}`);
  const group = page.locator('[data-testid=seed-group]');
  await group.waitFor();
  assert.equal(await page.locator('[data-testid=seed-group]').count(), 1);
  assert.equal(await group.getAttribute('data-runs'), `${b},${c}`, 'a (with pass rules) is not part of it');
  // Each figure is the mean of the two runs' rows with the t interval (t = 12.706, 1 degree of freedom).
  const { body: cmp } = await api(`/compare?runs=${b},${c}`);
  for (const [agent, n, key] of [['ART-IQN', 6, 'success_rate'], ['IQN(1.0)', 2, 'collision_rate'], ['Oracle', 6, 'return_mean']]) {
    const v = cmp.runs.map((r) => r.eval.find((x) => x.agent === agent && x.n_obs === n)[key]);
    const mean = (v[0] + v[1]) / 2;
    const half = 12.706 * Math.abs(v[0] - v[1]) / Math.sqrt(2) / Math.sqrt(2);
    const td = group.locator(`tr[data-agent="${agent}"] td[data-col="${n}:${key}"]`);
    assert.ok(Math.abs(Number(await td.getAttribute('data-mean')) - mean) < 1e-9, `${agent} ${n} ${key} mean`);
    assert.ok(Math.abs(Number(await td.getAttribute('data-half')) - half) < 1e-6 * Math.max(1, half), `${agent} ${n} ${key} half`);
    assert.match(await td.textContent(), /\(2 seeds\)$/);
  }
  await shot('compare-seeds');
  // The runs list test counts evaluations: this one goes again.
  assert.equal((await api(`/runs/${c}`, { method: 'DELETE' })).status, 200);
  assertNoConsoleErrors();
});

step('a replay scrubs the arena, lasers and plots in step', async () => {
  assert.ok(state.evalRuns.length, 'needs the evaluation runs of the previous test');
  const page = state.page;
  const run = state.evalRuns[0];
  const episode = 7;
  // The stored steps, to check the page against: an untrained policy may dither around its
  // start, so the check goes to the step farthest from it, not to the last one.
  const { body: traj } = await api(`/runs/${run}/trajectory?episode=${episode}`);
  const steps = traj.steps;
  let far = 1;
  const from0 = (s) => Math.hypot(s.x - steps[0].x, s.y - steps[0].y);
  steps.forEach((s, i) => { if (i > 0 && from0(s) > from0(steps[far])) far = i; });
  assert.ok(from0(steps[far]) > 0.01, 'the episode moves the drone');

  await goto(`#/runs/${run}/replay?episode=${episode}`);
  const arena = page.locator('canvas[data-testid=arena]');
  await page.waitForSelector('canvas[data-testid=arena][data-drone-x]');
  assert.equal(await arena.getAttribute('data-obstacles'), '2', 'n_obs 2: two obstacles drawn');
  assert.ok((await points('risk-time')) === steps.length, 'the RTV / alpha plot has every step');
  const slider = page.locator('[data-testid=slider]');
  const max = Number(await slider.getAttribute('max'));
  assert.equal(max, steps.length - 1);
  const droneAt = async (i) => {
    const x = Number(await arena.getAttribute('data-drone-x'));
    const y = Number(await arena.getAttribute('data-drone-y'));
    return Math.abs(x - steps[i].x) < 2e-3 && Math.abs(y - steps[i].y) < 2e-3;
  };
  assert.ok(await droneAt(0), 'the replay opens at the first step');
  for (const i of [far, max]) {
    await slider.fill(String(i));
    await waitUntil(`the drone at step ${i}`, () => droneAt(i), 5000);
    assert.equal(await page.textContent('[data-testid=position]'), `${i + 1} / ${max + 1}`);
    // The canvas redraws on the next animation frame: the trail follows the slider there.
    await waitUntil(`the trail drawn up to step ${i}`, async () => Number(await arena.getAttribute('data-trail')) === i + 1, 5000);
    if (i === far) await shot('replay');
  }
  assert.match(await page.textContent('[data-testid=readout]'), /x -?\d+\.\d\d m · y -?\d+\.\d\d m/);
  // The keyboard steps back one frame.
  await page.locator('body').press('ArrowLeft');
  await waitUntil('one step back', () => droneAt(max - 1), 5000);
  await shot('replay-end');
  assertNoConsoleErrors();
});

step('a flight in the simulator streams risk live and STOP lands it', async (t) => {
  assert.ok(state.trainRun, 'needs the training run');
  const page = state.page;
  await goto(`#/launch?kind=flight&model=${state.trainRun}`);
  await page.waitForSelector('[data-testid=flight-form]');
  await page.fill('input[name=name]', 'web-flight');
  await page.selectOption('select[name=drone]', 'sim');
  await page.selectOption('select[name=scenario]', 'representative');
  await page.fill('input[name=alpha]', '0.5');
  // Bounded even if STOP were ignored: 600 steps at 10 Hz.
  await page.fill('textarea[name=advanced]', '{"max_steps": 600}');
  await page.click('[data-testid=submit]');
  // Whichever comes first: the run's page, or the form's verdict (the loser times out quietly).
  const outcome = await Promise.race([
    page.waitForURL(/#\/runs\/\d+$/, { timeout: 20000 }).then(() => 'launched', () => null),
    page.locator('[data-testid=form-error], .field.invalid').first().waitFor({ timeout: 20000 }).then(() => 'refused', () => null),
  ]);
  if (!outcome) fail('the flight form neither launched nor showed an error within 20 s');
  if (outcome === 'refused') {
    const status = await page.locator('[data-testid=form-error]').getAttribute('data-status').catch(() => null);
    const text = (await page.locator('[data-testid=form-error], .field-error').allTextContents()).join(' ').trim();
    if (status === '422') {
      await shot('flight-unavailable');
      assertNoConsoleErrors([LAUNCH_REFUSED]);
      t.skip(`SKIPPED: this server answered 422 to a flight job (${text}); the flight view is untested here`);
      return;
    }
    fail(`the flight form was refused: ${text}`);
  }
  const run = Number(page.url().match(/#\/runs\/(\d+)$/)[1]);
  state.flightRun = run;
  const arena = page.locator('canvas[data-testid=arena]');
  // The first frames, or the server's reason why the flight ended without any.
  await waitUntil('the first flight frames', async () => {
    if ((await arena.getAttribute('data-drone-x')) !== null) return true;
    const r = (await api(`/runs/${run}`)).body;
    if (['succeeded', 'failed', 'cancelled'].includes(r.status)) {
      await shot('flight-failed');
      fail(`the flight ended before streaming a frame: ${r.status}, outcome ${r.outcome}: ${r.error}`);
    }
    return false;
  }, 60000);
  const x0 = Number(await arena.getAttribute('data-drone-x'));
  const y0 = Number(await arena.getAttribute('data-drone-y'));
  const rtv0 = await points('risk-time');
  await waitUntil('the drone to move and RTV/alpha to update', async () => {
    const x = Number(await arena.getAttribute('data-drone-x'));
    const y = Number(await arena.getAttribute('data-drone-y'));
    const frames = Number(await page.textContent('[data-testid=frame-count]'));
    return Math.hypot(x - x0, y - y0) > 0.05 && frames >= 15 && (await points('risk-time')) > rtv0 + 3;
  }, 30000, 100);
  assert.ok(Number(await arena.getAttribute('data-obstacles')) > 0, 'the world arrived and is drawn');
  assert.equal(await points('dist'), 8, 'the return distribution at the 8 RTV taus');
  // Only the chosen action's own cells (its name and its CVaR) are marked, not its row-mate.
  const marked = await page.locator('.actions-table td.chosen-cell').evaluateAll((tds) => tds.map((td) => [td.parentElement.rowIndex, td.cellIndex]));
  assert.equal(marked.length, 2, 'the chosen action and its CVaR value');
  assert.equal(marked[0][0], marked[1][0], 'in one row');
  assert.equal(marked[1][1] - marked[0][1], 1, 'side by side');
  assert.match(await page.textContent('[data-plot=dist] h3'), /τ = i\/16, i = 1…8/, 'the τ levels drawn are named');
  const stop = page.locator('[data-testid=stop-land]');
  assert.ok(await stop.isVisible(), 'STOP / LAND is on screen');
  assert.equal(await page.textContent('#conn'), '● live', 'a streaming page says live');
  // A running flight's progress follows its steps (it used to sit at 0 % until the end).
  await waitUntil('the flight progress above 0 %', async () => !/^0(\.0)?\s?%$/.test((await page.textContent('[data-testid=run-progress]')).trim()), 10000, 100);
  const pillColour = async () => page.locator('[data-testid=flight-state]').evaluate((el) => getComputedStyle(el).backgroundColor);
  const flyingColour = await pillColour();
  await shot('flight-live');

  const status = (await api(`/runs/${run}`)).body;
  if (status.status !== 'running') fail(`the flight ended before STOP was pressed: ${status.status} ${status.outcome} ${status.error}`);
  // At take-off STOP / LAND took the focus, and it is the page's first flight control in tab
  // order: Enter lands.
  assert.equal(await page.evaluate(() => document.activeElement && document.activeElement.dataset.testid), 'stop-land');
  assert.ok(await page.evaluate(() => {
    const s = document.querySelector('[data-testid=stop-land]');
    return ['alpha-input', 'set-alpha', 'estop'].every((id) => s.compareDocumentPosition(document.querySelector(`[data-testid=${id}]`)) & Node.DOCUMENT_POSITION_FOLLOWING);
  }), 'STOP / LAND comes before the other flight controls');
  await page.keyboard.press('Enter');
  await page.locator('[data-testid=run-outcome]', { hasText: 'outcome: landed' }).waitFor({ timeout: 45000 });
  await page.locator('[data-testid=flight-state]', { hasText: 'landed' }).waitFor();
  assert.ok(await stop.isDisabled(), 'the session is over');
  const final = (await api(`/runs/${run}`)).body;
  assert.equal(final.outcome, 'landed');
  assert.notEqual(await pillColour(), flyingColour, 'an outcome is not coloured like FLYING');
  // Every outcome pill has its own colour; a collision is never coloured like flying.
  const colours = await page.evaluate(() => Object.fromEntries(['flying', 'collision', 'aborted', 'timeout', 'reached', 'landed'].map((s) => {
    const el = document.createElement('span');
    el.className = `state-pill ${s}`;
    document.body.appendChild(el);
    const c = getComputedStyle(el).backgroundColor;
    el.remove();
    return [s, c];
  })));
  assert.notEqual(colours.collision, colours.flying);
  assert.notEqual(colours.aborted, colours.flying);
  assert.notEqual(colours.timeout, colours.flying);
  assert.equal(colours.reached, colours.landed);
  await shot('flight-landed');

  // The stored flight replays like an episode; nothing streams there, and the page says so.
  await goto(`#/runs/${run}/replay?episode=1`);
  await page.waitForSelector('canvas[data-testid=arena][data-drone-x]');
  assert.equal(await page.textContent('#conn'), '● stored data');
  assert.ok(Number(await page.getAttribute('[data-testid=slider]', 'max')) >= 3);
  await shot('flight-replay');
  assertNoConsoleErrors();
});

// A page in a browser context of its own (no localStorage of the main page, its own colour
// scheme), its console errors counted with the main page's.
async function freshPage(options = {}) {
  const context = await state.browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true, ...options });
  const page = await context.newPage();
  page.setDefaultTimeout(30000);
  page.on('console', (m) => {
    if (m.type() === 'error') state.errors.push(`${m.text()} @ ${m.location().url}`);
  });
  page.on('pageerror', (e) => state.errors.push(`uncaught: ${e.message}`));
  return { context, page };
}

// A downloaded SVG read by the browser's own XML parser (strict: a single error and the
// document is a <parsererror>), summarised for the checks. Path vertices are the M/L pairs.
async function readSvg(page, download) {
  const source = fs.readFileSync(await download.path(), 'utf8');
  return page.evaluate((src) => {
    const doc = new DOMParser().parseFromString(src, 'image/svg+xml');
    const root = doc.documentElement;
    const pairs = (d) => [...(d || '').matchAll(/[ML](-?[\d.]+),(-?[\d.]+)/g)].map((m) => [Number(m[1]), Number(m[2])]);
    const num = (e, a) => (e ? Number(e.getAttribute(a)) : null);
    const walls = doc.querySelector('rect.walls');
    const trail = doc.querySelector('polyline.trail');
    const bar = doc.querySelector('g.scale-bar');
    const start = doc.querySelector('g.start rect');
    return {
      parsed: doc.getElementsByTagName('parsererror').length === 0,
      root: root.localName,
      ns: root.namespaceURI,
      title: (doc.querySelector('text.title') || {}).textContent,
      series: [...doc.querySelectorAll('path.series')].map((p) => ({ label: p.getAttribute('data-series'), stroke: p.getAttribute('stroke'), points: pairs(p.getAttribute('d')) })),
      legend: [...doc.querySelectorAll('g.legend-item')].map((g) => ({ label: g.getAttribute('data-series'), fill: g.querySelector('rect').getAttribute('fill'), text: g.querySelector('text').textContent })),
      axisLabels: [...doc.querySelectorAll('text.axis-label')].map((t) => t.textContent),
      tickLabels: [...doc.querySelectorAll('g.axis')].map((g) => g.querySelectorAll('.tick-labels text').length),
      walls: walls && { x: num(walls, 'x'), y: num(walls, 'y'), width: num(walls, 'width') },
      obstacles: doc.querySelectorAll('.obstacles .obstacle').length,
      start: start && [num(start, 'x') + num(start, 'width') / 2, num(start, 'y') + num(start, 'height') / 2],
      goal: doc.querySelectorAll('g.goal circle').length,
      trail: trail && trail.getAttribute('points').trim().split(/\s+/).map((p) => p.split(',').map(Number)),
      scaleBar: bar && { metres: Number(bar.getAttribute('data-metres')), px: Number(bar.getAttribute('data-length-px')), text: bar.textContent },
      pxPerM: Number(root.getAttribute('data-px-per-m')),
    };
  }, source);
}

// What a plot shows: per shown series its label, colour and the positions uPlot gives its points
// inside the x window (CSS pixels of the plot area).
async function shownSeries(testId) {
  return state.page.locator(`[data-plot="${testId}"]`).evaluate((el) => {
    const u = el.uplot;
    const { min, max } = u.scales.x;
    return u.series.map((s, i) => ({ s, i })).filter(({ s, i }) => i > 0 && s.show).map(({ s, i }) => ({
      label: s.label,
      stroke: s.stroke(u, i),
      points: u.data[0].map((x, k) => [x, u.data[i][k]])
        .filter(([x, y]) => x >= min && x <= max && Number.isFinite(y) && (u.scales[s.scale].distr !== 3 || y > 0))
        .map(([x, y]) => [u.valToPos(x, 'x'), u.valToPos(y, s.scale)]),
    }));
  });
}

// A drag across the middle of a plot, from fraction a to b of its width: the reader's x zoom.
async function dragZoom(page, testId, a, b) {
  const over = await page.locator(`[data-plot="${testId}"] .u-over`).boundingBox();
  await page.mouse.move(over.x + over.width * a, over.y + over.height / 2);
  await page.mouse.down();
  await page.mouse.move(over.x + over.width * b, over.y + over.height / 2 + 3, { steps: 5 });
  await page.mouse.up();
}

step('a plot and the arena download as SVG drawings of what is shown', async () => {
  assert.ok(state.trainRun && state.evalRuns.length, 'needs the training and evaluation runs');
  const page = state.page;
  await goto(`#/runs/${state.trainRun}`);
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
  const total = await waitUntil('the stored curve', async () => points('return'), 15000);
  assert.equal(await page.locator('[data-testid=svg-return]').count(), 1, 'the return card has an SVG button beside its PNG one');

  // The reader zooms into the middle and hides the raw return: the drawing holds that view.
  await dragZoom(page, 'return', 0.15, 0.8);
  assert.equal(await page.getAttribute('[data-plot="return"]', 'data-view'), 'user');
  await page.locator('[data-plot="return"] .u-legend .u-series').nth(1).click();  // "raw" off
  const [file] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=svg-return]')]);
  assert.equal(file.suggestedFilename(), 'Return.svg');
  const svg = await readSvg(page, file);
  assert.ok(svg.parsed, 'well-formed XML');
  assert.equal(svg.root, 'svg');
  assert.equal(svg.ns, 'http://www.w3.org/2000/svg');
  assert.equal(svg.title, 'Return');
  const want = await shownSeries('return');
  assert.deepEqual(want.map((s) => s.label), ['smoothed']);
  assert.deepEqual(svg.series.map((s) => s.label), ['smoothed'], 'one path per shown series: the hidden raw return is left out');
  assert.deepEqual(svg.legend.map((l) => l.text), ['smoothed'], 'the legend names the shown series only');
  assert.equal(svg.legend[0].fill, want[0].stroke, 'in the series colour');
  assert.equal(svg.series[0].stroke, want[0].stroke);
  const pts = want[0].points;
  assert.ok(pts.length >= 1 && pts.length < total, `the zoom shows ${pts.length} of ${total} episodes`);
  assert.equal(svg.series[0].points.length, pts.length, 'the points inside the x window');
  svg.series[0].points.forEach(([x, y], k) => assert.ok(Math.abs(x - pts[k][0]) < 0.01 && Math.abs(y - pts[k][1]) < 0.01,
    `point ${k}: ${x},${y} vs ${pts[k]}`));
  assert.deepEqual(svg.axisLabels, ['episode']);
  assert.equal(svg.tickLabels.length, 2, 'two axes');
  assert.ok(svg.tickLabels.every((n) => n >= 2), `tick labels per axis: ${svg.tickLabels}`);

  // A log scale: the loss drawn at uPlot's log positions (a linear drawing would miss them).
  await page.check('[data-testid=log-y]');
  await waitUntil('the log loss', async () => (await drawn('loss')).yDistr === 3, 10000);
  const [lossFile] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=svg-loss]')]);
  const loss = await readSvg(page, lossFile);
  const lossWant = await shownSeries('loss');
  assert.deepEqual(loss.series.map((s) => s.label), lossWant.map((s) => s.label));
  loss.series.forEach((s, j) => {
    assert.ok(s.points.length >= 1, `${s.label} has points`);
    assert.equal(s.points.length, lossWant[j].points.length, `${s.label}: every positive loss`);
    s.points.forEach(([x, y], k) => assert.ok(Math.abs(x - lossWant[j].points[k][0]) < 0.01 && Math.abs(y - lossWant[j].points[k][1]) < 0.01,
      `${s.label} point ${k}: ${x},${y} vs ${lossWant[j].points[k]}`));
  });
  await page.uncheck('[data-testid=log-y]');

  // The arena of a replay at step k: walls, the obstacles, start, goal, the trail so far, 1 m bar.
  const run = state.evalRuns[0];
  const { body: traj } = await api(`/runs/${run}/trajectory?episode=7`);
  await goto(`#/runs/${run}/replay?episode=7`);
  const arena = page.locator('canvas[data-testid=arena]');
  await page.waitForSelector('canvas[data-testid=arena][data-drone-x]');
  const k = Math.min(traj.steps.length - 1, 12);
  await page.locator('[data-testid=slider]').fill(String(k));
  await waitUntil(`the trail drawn up to step ${k}`, async () => Number(await arena.getAttribute('data-trail')) === k + 1, 5000);
  const [arenaFile] = await Promise.all([page.waitForEvent('download'), page.click('[data-testid=svg-arena]')]);
  assert.match(arenaFile.suggestedFilename(), /episode-7\.svg$/);
  const map = await readSvg(page, arenaFile);
  assert.ok(map.parsed, 'well-formed XML');
  assert.equal(map.root, 'svg');
  assert.equal(map.obstacles, Number(await arena.getAttribute('data-obstacles')), 'every obstacle drawn');
  assert.equal(map.goal >= 1, true, 'the goal');
  const half = (traj.world && traj.world.arena_half_width_m) || 4;
  const scale = map.walls.width / (2 * half);
  assert.ok(Math.abs(scale - map.pxPerM) < 0.01, `walls ${map.walls.width} px for ${2 * half} m, scale ${map.pxPerM}`);
  assert.deepEqual([map.scaleBar.metres, map.scaleBar.text], [1, '1 m']);
  assert.ok(Math.abs(map.scaleBar.px - scale) < 0.01, 'the bar is one metre long at the drawing\'s scale');
  const at = ([x, y]) => [map.walls.x + (x + half) * scale, map.walls.y + (half - y) * scale];
  const near = (p, q) => Math.abs(p[0] - q[0]) < 0.02 && Math.abs(p[1] - q[1]) < 0.02;
  assert.ok(near(map.start, at(traj.world.start)), `start at ${map.start} vs ${at(traj.world.start)}`);
  assert.equal(map.trail.length, k + 1, 'the trail up to the replay\'s step');
  map.trail.forEach((p, j) => assert.ok(near(p, at([traj.steps[j].x, traj.steps[j].y])), `trail point ${j}`));
  assertNoConsoleErrors();
});

// WCAG contrast of text against what it is drawn on, the page background's luminance, the plot
// axis colour, the arena's background pixel, in the page as it is. `kind` picks what to look at.
function themeReport(kind) {
  const rgb = (c) => {
    const v = (c.match(/rgba?\(([^)]*)\)/) || [null, '0 0 0 0'])[1].split(/[\s,/]+/).filter(Boolean).map(Number);
    return v.length === 3 ? [...v, 1] : v;
  };
  const lum = ([r, g, b]) => {
    const f = (v) => { const c = v / 255; return c <= 0.03928 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4; };
    return 0.2126 * f(r) + 0.7152 * f(g) + 0.0722 * f(b);
  };
  const contrast = (a, b) => { const [x, y] = [lum(a), lum(b)].sort((p, q) => q - p); return (x + 0.05) / (y + 0.05); };
  const bgOf = (el) => {
    for (let e = el; e; e = e.parentElement) { const c = rgb(getComputedStyle(e).backgroundColor); if (c[3] > 0.5) return c; }
    return [255, 255, 255, 1];  // the canvas of the window
  };
  const text = (el) => (el ? contrast(rgb(getComputedStyle(el).color), bgOf(el)) : null);
  const out = { pageBg: lum(rgb(getComputedStyle(document.documentElement).backgroundColor)), text: {} };
  const pick = {
    run: { 'body text': 'main#view', 'run name': '[data-testid=run-name]', 'muted text': '.panel .small.muted', 'status badge': '[data-testid=run-status] .badge',
      'figure label': '.figure .label', 'plot title': '.plot h3', legend: '.plot .u-legend .u-label', button: '[data-testid=full-range]', 'smoothing value': '[data-testid=smoothing-value]' },
    launch: { label: '.field > label', input: 'input[name=frames]', hint: '.field .hint', select: 'select[name=preset]', tab: '.tabs a.active' },
    compare: { 'table head': 'table.grid th', 'table cell': 'table.grid td', 'interval': 'table.table2 .ci', link: 'table.grid td a' },
  }[kind] || {};
  for (const [name, sel] of Object.entries(pick)) out.text[name] = text(document.querySelector(sel));
  if (kind === 'run') {
    // Every badge and pill colour, on a card.
    const card = document.createElement('div');
    card.className = 'panel';
    document.querySelector('main#view').appendChild(card);
    for (const cls of ['badge queued', 'badge running', 'badge succeeded', 'badge failed', 'badge cancelled', 'state-pill', 'state-pill landed', 'state-pill collision', 'state-pill timeout', 'state-pill connecting']) {
      const el = document.createElement('span');
      el.className = cls;
      el.textContent = 'x';
      card.appendChild(el);
      out.text[cls] = text(el);
    }
    card.remove();
    const box = document.querySelector('[data-plot=return]');
    const u = box.uplot;
    out.axis = u.axes[0].stroke(u, 0);
    // Every series line against its card (3:1, WCAG's contrast for graphics).
    const cardBg = bgOf(box);
    const parse = (c) => {
      const probe = document.createElement('span');
      probe.style.color = c;
      document.body.appendChild(probe);
      const v = rgb(getComputedStyle(probe).color);
      probe.remove();
      return v;
    };
    out.axisOnCard = contrast(parse(out.axis), cardBg);
    out.lines = [...document.querySelectorAll('[data-plot]')].flatMap((el) => el.uplot.series.slice(1).map((s, i) => [`${el.dataset.plot} ${s.label}`, contrast(parse(s.stroke(el.uplot, i + 1)), cardBg)]));
  }
  if (kind === 'replay') {
    const c = document.querySelector('canvas[data-testid=arena]');
    const [r, g, b] = c.getContext('2d').getImageData(2, 2, 1, 1).data;
    out.arenaBg = lum([r, g, b]);
  }
  return out;
}

step('the dashboard follows a dark system theme: dark page, readable text, plots and arena drawn to match', async () => {
  assert.ok(state.trainRun && state.evalRuns.length, 'needs the training and evaluation runs');
  const pages = { run: `#/runs/${state.trainRun}`, launch: '#/launch?kind=train', compare: `#/compare?runs=${state.evalRuns[0]}`, replay: `#/runs/${state.evalRuns[0]}/replay?episode=7` };
  const ready = { run: '[data-plot=return][data-points]:not([data-points="0"])', launch: 'input[name=frames]', compare: 'table.table2', replay: 'canvas[data-testid=arena][data-drone-x]' };
  const look = async (page) => {
    const out = {};
    for (const [kind, hash] of Object.entries(pages)) {
      await page.goto(`${state.base}/${hash}`);
      await page.waitForSelector(ready[kind]);
      await sleep(150);  // the arena draws on the next animation frame
      out[kind] = await page.evaluate(themeReport, kind);
    }
    return out;
  };
  const light = await look(state.page);
  const { context, page } = await freshPage({ colorScheme: 'dark' });
  try {
    const dark = await look(page);
    assert.ok(light.run.pageBg > 0.8, `light page background, luminance ${light.run.pageBg}`);
    assert.ok(dark.run.pageBg < 0.05, `a dark page background under prefers-color-scheme: dark, luminance ${dark.run.pageBg}`);
    for (const [theme, report] of [['light', light], ['dark', dark]]) {
      for (const kind of ['run', 'launch', 'compare']) {
        for (const [name, ratio] of Object.entries(report[kind].text)) {
          assert.ok(ratio !== null, `${theme} ${kind}: no element for ${name}`);
          assert.ok(ratio >= 4.5, `${theme} ${kind}: ${name} contrast ${ratio.toFixed(2)} < 4.5`);
        }
      }
      assert.ok(report.run.axisOnCard >= 4.5, `${theme}: the axis (its tick labels) contrast ${report.run.axisOnCard.toFixed(2)}`);
    }
    assert.notEqual(dark.run.axis, light.run.axis, 'the plot axes are drawn in the dark theme\'s colour');
    for (const [name, ratio] of dark.run.lines) assert.ok(ratio >= 3, `dark: the line ${name} stands out ${ratio.toFixed(2)}:1 from its card`);
    assert.ok(light.replay.arenaBg > 0.8 && dark.replay.arenaBg < 0.05, `arena background ${light.replay.arenaBg} / ${dark.replay.arenaBg}`);
    await page.screenshot({ path: path.join(outDir, 'dark-replay.png'), fullPage: true });

    // The system switches back to light while the page is open: canvases redraw in light colours.
    await page.emulateMedia({ colorScheme: 'light' });
    await waitUntil('the arena redrawn light', async () => (await page.evaluate(themeReport, 'replay')).arenaBg > 0.8, 5000);
    await page.goto(`${state.base}/${pages.run}`);
    await page.waitForSelector(ready.run);
    await page.emulateMedia({ colorScheme: 'dark' });
    await waitUntil('the axes in dark colours', async () => (await page.evaluate(themeReport, 'run')).axis === dark.run.axis, 5000);
    await page.emulateMedia({ colorScheme: 'light' });
    await waitUntil('the axes in light colours', async () => (await page.evaluate(themeReport, 'run')).axis === light.run.axis, 5000);
  } finally {
    await context.close();
  }
  assertNoConsoleErrors();
});

// A plot's view as uPlot has it: x window and hidden series (indices, 1 = first after x).
async function plotViews(page) {
  return page.evaluate(() => Object.fromEntries([...document.querySelectorAll('[data-plot]')].map((el) => [el.dataset.plot, {
    min: el.uplot.scales.x.min, max: el.uplot.scales.x.max, view: el.dataset.view,
    hidden: el.uplot.series.map((s, i) => (i > 0 && !s.show ? i : 0)).filter(Boolean),
  }])));
}
const hashQuery = (url) => new URLSearchParams(new URL(url).hash.split('?')[1] || '');
const closeTo = (a, b) => Math.abs(a - b) <= 1e-5 * Math.max(1, Math.abs(b));

step('a training page\'s address keeps its zoom, hidden series and plot settings for a shared link', async () => {
  const page = state.page;
  await goto(`#/runs/${state.trainRun}`);
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
  await waitUntil('the stored curve', async () => points('return'), 15000);
  const historyLength = await page.evaluate(() => history.length);
  await setSmoothing(0.35);
  await page.selectOption('[data-testid=x-axis]', 'frames');
  await waitUntil('the frames axis', async () => (await drawn('return')).xLabel === 'frames', 10000);
  // The cards from here on must stay the same elements: the address changes, the page does not.
  await page.locator('[data-plot=return]').evaluate((el) => { el.dataset.kept = 'yes'; });
  await dragZoom(page, 'return', 0.25, 0.75);
  await page.locator('[data-plot="return"] .u-legend .u-series').nth(1).click();  // "raw" off
  await page.locator('[data-plot="rates"] .u-legend .u-series').nth(2).click();   // "collision" off
  const q = await waitUntil('the view in the address', async () => {
    const p = hashQuery(page.url());
    return p.get('smooth') === '0.35' && p.get('xaxis') === 'frames' && /(^|[~,])return[~:]/.test(p.get('zoom') || '') &&
      /(^|,)return:1(,|$)/.test(p.get('off') || '') && /(^|,)rates:2(,|$)/.test(p.get('off') || '') && p;
  }, 5000);
  assert.equal(q.get('logy'), '0');
  assert.equal(await page.evaluate(() => history.length), historyLength, 'the address is replaced, not pushed');
  assert.equal(await page.locator('[data-plot=return][data-kept=yes]').count(), 1, 'no re-render on the address change');
  const mine = await plotViews(page);
  const mineReturn = (await drawn('return')).data;
  assert.equal(mine.return.view, 'user');
  const href = page.url();

  // The link in a new browser (nothing stored): the same window on every plot, the same hidden
  // series, the same settings, the same smoothed curve.
  const { context, page: other } = await freshPage();
  try {
    await other.goto(href);
    await other.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
    await waitUntil('the linked zoom', async () => (await other.getAttribute('[data-plot=return]', 'data-view')) === 'user', 15000);
    const theirs = await plotViews(other);
    for (const id of ['return', 'rates', 'loss', 'explore', 'heldout']) {
      assert.ok(closeTo(theirs[id].min, mine[id].min) && closeTo(theirs[id].max, mine[id].max), `${id}: x ${theirs[id].min}..${theirs[id].max} vs ${mine[id].min}..${mine[id].max}`);
      assert.deepEqual(theirs[id].hidden, mine[id].hidden, `${id}: hidden series`);
    }
    assert.deepEqual(theirs.return.hidden, [1]);
    assert.deepEqual(theirs.rates.hidden, [2]);
    assert.equal(await other.inputValue('[data-testid=smoothing]'), '0.35');
    assert.equal(await other.inputValue('[data-testid=x-axis]'), 'frames');
    assert.ok(await other.locator('[data-plot="return"] .u-legend .u-series').nth(1).evaluate((el) => el.classList.contains('u-off')), 'the legend shows raw off');
    const theirReturn = await other.locator('[data-plot="return"]').evaluate((el) => el.uplot.data.map((c) => Array.from(c)));
    assert.deepEqual(theirReturn, mineReturn, 'the same smoothed curve');
    assert.equal(await other.evaluate(() => localStorage.getItem('artiqn.plots')), null, 'a link does not overwrite the reader\'s own settings');
    // The reader's own stored settings lose to the link's.
    await other.evaluate(() => localStorage.setItem('artiqn.plots', JSON.stringify({ smoothing: 0.8, xAxis: 'wall', logY: true })));
    await other.reload();
    await other.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
    assert.equal(await other.inputValue('[data-testid=smoothing]'), '0.35');
    assert.equal(await other.inputValue('[data-testid=x-axis]'), 'frames');
    assert.equal(await other.isChecked('[data-testid=log-y]'), false);
  } finally {
    await context.close();
  }
  await page.evaluate(() => localStorage.removeItem('artiqn.plots'));
  assertNoConsoleErrors();
});

step('a replay\'s address keeps its step, zoom and hidden series for a shared link', async () => {
  const page = state.page;
  const run = state.evalRuns[0];
  await goto(`#/runs/${run}/replay?episode=7`);
  const arena = page.locator('canvas[data-testid=arena]');
  await page.waitForSelector('canvas[data-testid=arena][data-drone-x]');
  const max = Number(await page.getAttribute('[data-testid=slider]', 'max'));
  const historyLength = await page.evaluate(() => history.length);
  // Zoom and toggle first: a click on the time plot seeks, the slider then sets the step.
  await dragZoom(page, 'risk-time', 0.2, 0.7);
  await page.locator('[data-plot="risk-time"] .u-legend .u-series').nth(2).click();  // "alpha" off
  const k = Math.max(1, Math.round(max * 0.6));
  await page.locator('[data-testid=slider]').fill(String(k));
  await waitUntil(`the trail drawn up to step ${k}`, async () => Number(await arena.getAttribute('data-trail')) === k + 1, 5000);
  await waitUntil('the replay view in the address', async () => {
    const p = hashQuery(page.url());
    return p.get('episode') === '7' && p.get('step') === String(k) && /(^|[~,])risk-time[~:]/.test(p.get('zoom') || '') && p.get('off') === 'risk-time:2';
  }, 5000);
  assert.equal(await page.evaluate(() => history.length), historyLength, 'scrubbing replaces the address, it adds no history');
  const mine = await plotViews(page);
  const drone = [await arena.getAttribute('data-drone-x'), await arena.getAttribute('data-drone-y')];
  const href = page.url();

  const { context, page: other } = await freshPage();
  try {
    await other.goto(href);
    await other.waitForSelector('canvas[data-testid=arena][data-drone-x]');
    assert.equal(await other.inputValue('[data-testid=slider]'), String(k));
    assert.equal(await other.textContent('[data-testid=position]'), `${k + 1} / ${max + 1}`);
    const otherArena = other.locator('canvas[data-testid=arena]');
    assert.deepEqual([await otherArena.getAttribute('data-drone-x'), await otherArena.getAttribute('data-drone-y')], drone, 'the drone where the link left it');
    await waitUntil('the trail up to the linked step', async () => Number(await otherArena.getAttribute('data-trail')) === k + 1, 5000);
    const theirs = await plotViews(other);
    const [a, b] = [theirs['risk-time'], mine['risk-time']];
    assert.equal(a.view, 'user');
    assert.ok(closeTo(a.min, b.min) && closeTo(a.max, b.max), `risk-time x ${a.min}..${a.max} vs ${b.min}..${b.max}`);
    assert.deepEqual(a.hidden, [2], 'alpha hidden');
  } finally {
    await context.close();
  }
  assertNoConsoleErrors();
});

// Every page at a laptop and a phone size: no sideways scroll, and the fixed STOP / LAND button
// covers no other control.
step('every page fits 1366x768 and 390x844 without sideways scroll or covered controls', async () => {
  assert.ok(state.trainRun && state.evalRuns.length && state.flightRun, 'needs the runs of the previous tests');
  const page = state.page;
  const pages = ['#/runs', '#/launch?kind=train', '#/launch?kind=eval', '#/launch?kind=flight',
    `#/runs/${state.trainRun}`, `#/runs/${state.evalRuns[0]}`, `#/compare?runs=${state.evalRuns.join(',')}`,
    `#/runs/${state.flightRun}`, `#/runs/${state.evalRuns[0]}/replay?episode=1`, '#/scenarios'];
  const problems = [];
  for (const [width, height] of [[1366, 768], [390, 844]]) {
    await page.setViewportSize({ width, height });
    for (const hash of pages) {
      await goto(hash);
      await page.waitForSelector('main#view > :not(p.muted)');
      await sleep(400);  // plots size themselves to their cards
      const m = await page.evaluate(() => {
        const over = (a, b) => a.left < b.right - 1 && b.left < a.right - 1 && a.top < b.bottom - 1 && b.top < a.bottom - 1;
        const stop = document.querySelector('.stop-button');
        const covered = [];
        if (stop && stop.offsetParent) {
          const r = stop.getBoundingClientRect();
          for (const el of document.querySelectorAll('a, button, input, select, textarea, .u-legend, canvas')) {
            if (el === stop || stop.contains(el) || !el.offsetParent) continue;
            if (over(r, el.getBoundingClientRect())) covered.push(el.outerHTML.slice(0, 60));
          }
        }
        // The runs list must show every column on a laptop: its table may not hide any behind
        // its own sideways scroll there (a phone may scroll it).
        const runsTable = document.querySelector('[data-testid=runs-table]');
        const wrap = runsTable ? runsTable.closest('.table-wrap') : null;
        const hidden = wrap && window.innerWidth >= 1000 ? wrap.scrollWidth - wrap.clientWidth : 0;
        return { scroll: document.documentElement.scrollWidth, inner: window.innerWidth, covered, hidden };
      });
      if (m.hidden > 1) problems.push(`${width}x${height} ${hash}: the runs table hides ${m.hidden} px of its columns`);
      if (m.scroll > m.inner) problems.push(`${width}x${height} ${hash}: scrollWidth ${m.scroll} > ${m.inner}`);
      for (const c of m.covered) problems.push(`${width}x${height} ${hash}: STOP covers ${c}`);
    }
    await shot(`layout-${width}x${height}-flight`);
  }
  await page.setViewportSize({ width: 1280, height: 800 });
  assert.deepEqual(problems, []);
  assertNoConsoleErrors();
});

// The scenario editor: shapes drawn with the mouse become the engine's map JSON, the engine's
// check names and marks what cannot be flown, and the library saves, renames and deletes.
async function scenarioCanvasTools(page) {
  const canvas = page.locator('[data-testid=scenario-canvas]');
  await canvas.waitFor();
  const toPx = async (x, y) => {
    const box = await canvas.boundingBox();
    const [m, s, half] = await canvas.evaluate((c) => [c.dataset.marginPx, c.dataset.scalePxPerM, c.dataset.halfWidthM].map(Number));
    return [box.x + m + (x + half) * s, box.y + m + (half - y) * s];
  };
  const drag = async (a, b) => {
    const [x0, y0] = await toPx(...a);
    const [x1, y1] = await toPx(...b);
    await page.mouse.move(x0, y0);
    await page.mouse.down();
    await page.mouse.move((x0 + x1) / 2, (y0 + y1) / 2);
    await page.mouse.move(x1, y1);
    await page.mouse.up();
  };
  const click = async (p) => page.mouse.click(...(await toPx(...p)));
  const dblclick = async (p) => page.mouse.dblclick(...(await toPx(...p)));
  const mapJson = async () => JSON.parse(await page.inputValue('[data-testid=scenario-json]'));
  const verdict = async (state) => {
    await page.locator(`[data-testid=scenario-check][data-state=${state}]`).waitFor();
    return page.textContent('[data-testid=scenario-check]');
  };
  return { drag, click, dblclick, mapJson, verdict };
}

step('the scenario editor draws shapes into the engine\'s map JSON and names what cannot be flown', async () => {
  const page = state.page;
  await goto('#/scenarios');
  const t = await scenarioCanvasTools(page);
  assert.match(await t.verdict('ok'), /Flyable/, 'a new map (start and goal, no obstacles) is flyable');
  // A wall across the middle with a gap on the right, a box at 45°, an open three-point line.
  await page.click('[data-testid=tool-rect]');
  await t.drag([-3.5, -0.2], [1.5, 0.2]);
  await page.fill('[data-testid=scenario-angle]', '45');
  await page.dispatchEvent('[data-testid=scenario-angle]', 'change');
  await page.click('[data-testid=tool-rotated_rect]');
  await t.drag([2, 1.5], [2.6, 2.1]);
  await page.click('[data-testid=tool-polyline]');
  await t.click([-3, 1.5]);
  await t.click([-2, 2]);
  await t.dblclick([-1, 1.5]);
  await page.click('[data-testid=tool-goal]');
  await t.click([1, 3]);
  assert.match(await t.verdict('ok'), /3 obstacles/);
  let map = await t.mapJson();
  assert.deepEqual(map.obstacles, [
    { type: 'rect', center: [-1, 0], size: [5, 0.4] },
    { type: 'rotated_rect', center: [2.3, 1.8], size: [0.6, 0.6], angle_deg: 45 },
    { type: 'polyline', points: [[-3, 1.5], [-2, 2], [-1, 1.5]], closed: false },
  ], 'the drawn shapes, on the 5 cm grid');
  assert.deepEqual(map.goal, [1, 3]);
  // Select and drag the wall 0.5 m to the right.
  await page.click('[data-testid=tool-select]');
  await t.drag([-1, 0], [-0.5, 0]);
  assert.match(await page.textContent('[data-testid=scenario-selection]'), /obstacles\[0\]: rect/);
  map = await t.mapJson();
  assert.deepEqual(map.obstacles[0].center, [-0.5, 0]);
  // A start on the wall: the engine's check names it, the canvas marks it, saving is refused.
  await page.click('[data-testid=tool-start]');
  await t.click([0, 0]);
  assert.match(await t.verdict('bad'), /map\.start: lies inside obstacles\[0\]/);
  assert.equal(await page.getAttribute('[data-testid=scenario-check]', 'data-field'), 'map.start');
  await page.fill('[data-testid=scenario-name]', 'web-corridor');
  await page.click('[data-testid=scenario-save]');
  await page.locator('[data-testid=scenario-check]', { hasText: 'Not saved: map.start' }).waitFor();
  assert.equal((await api('/scenarios')).body.scenarios.length, 0, 'nothing stored');
  // Back to a clear start; saved, it is the same JSON the editor shows.
  await t.click([0, -3]);
  await t.verdict('ok');
  await page.click('[data-testid=scenario-save]');
  await page.waitForSelector('tr[data-scenario="web-corridor"]');
  const stored = (await api('/scenarios/web-corridor')).body;
  assert.deepEqual(stored.map, await t.mapJson());
  assert.match(page.url(), /#\/scenarios\?open=web-corridor$/, 'the address opens it again');
  // Deleting an obstacle from the keyboard, then saving again, replaces the stored map.
  await page.click('[data-testid=tool-select]');
  await t.click([-2, 2]);  // on the polyline
  assert.match(await page.textContent('[data-testid=scenario-selection]'), /obstacles\[2\]: polyline/);
  await page.keyboard.press('Delete');
  await page.click('[data-testid=scenario-save]');
  await waitUntil('the saved map without the line', async () => (await api('/scenarios/web-corridor')).body.obstacles === 2, 10000);
  await t.verdict('ok');
  // Every library action is on screen, none cut off by the table's edge.
  const cut = await page.evaluate(() => [...document.querySelectorAll('.scenario-library button')]
    .filter((b) => b.getBoundingClientRect().right > b.closest('.panel').getBoundingClientRect().right + 1).map((b) => b.textContent));
  assert.deepEqual(cut, []);
  await shot('scenarios-editor');
  assertNoConsoleErrors([/status of 400 .*\/api\/v1\/scenarios(\/check)?$/]);
});

step('the scenario library renames and deletes, and evaluates or flies a scenario in one click', async () => {
  const page = state.page;
  await goto('#/scenarios');
  await page.click('[data-testid=scenario-new]');
  await page.fill('[data-testid=scenario-name]', 'web-spare');
  await page.click('[data-testid=scenario-save]');
  await page.waitForSelector('tr[data-scenario="web-spare"]');
  // A taken name is refused beside the name; another one renames.
  const spare = page.locator('tr[data-scenario="web-spare"]');
  await spare.locator('[data-testid=scenario-rename]').click();
  await page.fill('[data-testid=scenario-rename-input]', 'web-corridor');
  await page.click('[data-testid=scenario-rename-ok]');
  await spare.locator('.field-error', { hasText: 'name: a scenario named "web-corridor" already exists' }).waitFor();
  await page.fill('[data-testid=scenario-rename-input]', 'web-spare-2');
  await page.click('[data-testid=scenario-rename-ok]');
  await page.waitForSelector('tr[data-scenario="web-spare-2"]');
  assert.equal((await api('/scenarios/web-spare')).status, 404);
  const renamed = page.locator('tr[data-scenario="web-spare-2"]');
  await renamed.locator('[data-testid=scenario-delete]').click();
  await renamed.locator('[data-testid=scenario-delete]').click();  // the second click confirms
  await page.waitForSelector('tr[data-scenario="web-spare-2"]', { state: 'detached' });
  assert.equal((await api('/scenarios/web-spare-2')).status, 404);

  // One click evaluates the shipped model on the saved corridor.
  await page.fill('[data-testid=scenario-episodes]', '4');
  await page.locator('tr[data-scenario="web-corridor"] [data-testid=scenario-eval]').click();
  await page.waitForURL(/#\/runs\/\d+$/);
  const evalRun = Number(page.url().match(/#\/runs\/(\d+)$/)[1]);
  const evalJob = (await api('/jobs')).body.jobs.find((j) => j.run_id === evalRun);
  assert.equal((await api(`/jobs/${evalJob.id}?wait=120`)).body.status, 'succeeded');
  const evalConfig = (await api(`/runs/${evalRun}`)).body.config;
  assert.equal(evalConfig.scenario, 'web-corridor');
  assert.deepEqual(evalConfig.n_obs, [2], 'one row per agent at the map\'s obstacle count');
  await page.locator('[data-testid=table2] td', { hasText: '%' }).first().waitFor();
  await shot('scenario-eval');
  // And one click flies it in the simulator.
  await goto('#/scenarios');
  await page.locator('tr[data-scenario="web-corridor"] [data-testid=scenario-fly]').click();
  await page.waitForURL(/#\/runs\/\d+$/);
  const flightRun = Number(page.url().match(/#\/runs\/(\d+)$/)[1]);
  const flown = (await api(`/runs/${flightRun}`)).body;
  assert.equal(flown.config.scenario_name, 'web-corridor');
  assert.equal(flown.config.map.obstacles.length, 2);
  const arena = page.locator('canvas[data-testid=arena]');
  await waitUntil('the corridor on the flight page', async () => (await arena.getAttribute('data-obstacles')) === '2', 20000);
  // Land it if it is still flying.
  if ((await api(`/runs/${flightRun}`)).body.status === 'running') await page.click('[data-testid=stop-land]').catch(() => {});
  await waitUntil('the flight over', async () => ['succeeded', 'failed', 'cancelled', 'interrupted'].includes((await api(`/runs/${flightRun}`)).body.status), 45000);
  // The launch forms offer the saved scenario too.
  await goto('#/launch?kind=flight');
  await page.waitForSelector('[data-testid=flight-form]');
  assert.ok(await page.locator('select[name=scenario] optgroup[label="saved scenarios"] option[value="web-corridor"]').count());
  await goto('#/launch?kind=eval');
  await page.waitForSelector('[data-testid=eval-form]');
  await page.selectOption('select[name=scenario]', 'web-corridor');
  assert.ok(await page.locator('input[name=n_obs]').isDisabled(), 'a fixed world has no n_obs to give');
  assertNoConsoleErrors([/status of 409 .*\/api\/v1\/scenarios\/web-spare$/]);
});

step('runs carry tags and a note; the list filters by tag and groups by tag, kind, model and seed', async () => {
  const page = state.page;
  const [first, second] = state.evalRuns;
  await goto(`#/runs/${first}`);
  await page.waitForSelector('[data-testid=tag-input]');
  for (const tag of ['paper-rerun', 'seed-2022']) {
    await page.fill('[data-testid=tag-input]', tag);
    await page.press('[data-testid=tag-input]', 'Enter');
    await page.locator(`[data-testid=run-tags] [data-tag="${tag}"]`).waitFor();
  }
  await page.fill('[data-testid=tag-input]', 'two words');
  await page.press('[data-testid=tag-input]', 'Enter');
  await page.locator('[data-testid=tag-error]', { hasText: 'tags[2]' }).waitFor();
  await page.fill('[data-testid=note-input]', 'rerun of Table II on the paper preset\nfine');
  await page.click('[data-testid=note-save]');
  await waitUntil('the note stored', async () => (await api(`/runs/${first}`)).body.note === 'rerun of Table II on the paper preset\nfine', 10000);
  assert.deepEqual((await api(`/runs/${first}`)).body.tags, ['paper-rerun', 'seed-2022']);
  // Removing a chip removes the tag.
  await page.click('[data-testid=run-tags] [data-tag="seed-2022"]');
  await waitUntil('the tag removed', async () => (await api(`/runs/${first}`)).body.tags.length === 1, 10000);
  // The note and tags are there after a reload.
  await page.reload();
  await page.waitForSelector('[data-testid=run-tags] [data-tag="paper-rerun"]');
  assert.equal(await page.inputValue('[data-testid=note-input]'), 'rerun of Table II on the paper preset\nfine');

  await goto('#/runs');
  await page.waitForSelector('tr[data-run]');
  await page.selectOption('[data-testid=filter-tag]', 'paper-rerun');
  await waitUntil('only the tagged run', async () => {
    const ids = await page.locator('tr[data-run]').evaluateAll((rows) => rows.map((r) => Number(r.dataset.run)));
    return ids.length === 1 && ids[0] === first;
  }, 10000);
  assert.match(page.url(), /tag=paper-rerun/);
  await page.selectOption('[data-testid=filter-tag]', '');
  // Filters by the model a run uses and by its seed, from the server.
  await page.selectOption('[data-testid=filter-model]', String(state.trainRun));
  await waitUntil('only the runs of the trained model', async () => {
    const ids = await page.locator('tr[data-run]').evaluateAll((rows) => rows.map((r) => Number(r.dataset.run)));
    return ids.length > 0 && ids.includes(first) && !ids.includes(state.trainRun);
  }, 10000);
  assert.match(page.url(), new RegExp(`model=${state.trainRun}`));
  const firstSeed = (await api(`/runs/${first}`)).body.config.seed;
  await page.selectOption('[data-testid=filter-seed]', String(firstSeed));
  await waitUntil('only that seed', async () => {
    const ids = await page.locator('tr[data-run]').evaluateAll((rows) => rows.map((r) => Number(r.dataset.run)));
    return ids.length >= 1 && ids.includes(first) && !ids.includes(second);
  }, 10000);
  await page.selectOption('[data-testid=filter-model]', '');
  await page.selectOption('[data-testid=filter-seed]', '');
  await page.selectOption('[data-testid=group-by]', 'kind');
  await waitUntil('groups by kind', async () => {
    const groups = await page.locator('tr.group-head').evaluateAll((rows) => rows.map((r) => r.dataset.group));
    return ['train', 'eval', 'flight'].every((k) => groups.includes(k));
  }, 10000);
  // Every run sits under the head of its kind.
  const misplaced = await page.evaluate(() => {
    let group = null;
    const wrong = [];
    for (const tr of document.querySelectorAll('[data-testid=runs-table] tbody tr')) {
      if (tr.classList.contains('group-head')) group = tr.dataset.group;
      else if (tr.dataset.kind !== group) wrong.push(tr.dataset.run);
    }
    return wrong;
  });
  assert.deepEqual(misplaced, []);
  await page.selectOption('[data-testid=group-by]', 'model');
  await waitUntil('groups by model', async () => {
    const groups = await page.locator('tr.group-head').evaluateAll((rows) => rows.map((r) => r.dataset.group));
    return groups.includes('(trains its own)') && groups.includes(`run ${state.trainRun}`);
  }, 10000);
  await page.selectOption('[data-testid=group-by]', 'seed');
  const seed = (await api(`/runs/${first}`)).body.config.seed;
  await page.locator(`tr.group-head[data-group="seed ${seed}"]`).waitFor();
  const seedGroup = await page.evaluate((key) => {
    const rows = [...document.querySelectorAll('[data-testid=runs-table] tbody tr')];
    const at = rows.findIndex((r) => r.dataset.group === key);
    const ids = [];
    for (const r of rows.slice(at + 1)) { if (r.classList.contains('group-head')) break; ids.push(Number(r.dataset.run)); }
    return ids;
  }, `seed ${seed}`);
  assert.ok(seedGroup.includes(first), `run ${first} is under seed ${seed}: ${seedGroup}`);
  await page.selectOption('[data-testid=group-by]', 'tag');
  await page.locator('tr.group-head[data-group="paper-rerun"]').waitFor();
  assert.match(page.url(), /group=tag/);
  await shot('runs-grouped');
  await page.selectOption('[data-testid=group-by]', '');
  assertNoConsoleErrors([/status of 400 .*\/api\/v1\/runs\/\d+$/]);
});

step('a flight that ends in a collision says so in a pilot\'s words, coloured as a collision', async () => {
  assert.ok(state.trainRun, 'needs the training run');
  const page = state.page;
  // A start in a 0.6 m cell: every action meets a wall within a few steps.
  const boxed = { arena_half_width_m: 4, start: [0, -3], goal: [0, 3], obstacles: [
    { type: 'polyline', closed: true, points: [[-0.3, -3.3], [0.3, -3.3], [0.3, -2.7], [-0.3, -2.7]] }] };
  const launched = await api('/jobs', { method: 'POST', body: { kind: 'flight', name: 'web-boxed', config: {
    model: state.trainRun, drone: 'sim', scenario: 'map', map: boxed, time_scale: 4 } } });
  assert.equal(launched.status, 201, JSON.stringify(launched.body));
  assert.equal((await api(`/jobs/${launched.body.id}?wait=60`)).body.status, 'failed');
  await goto(`#/runs/${launched.body.run_id}`);
  await page.locator('[data-testid=run-outcome]', { hasText: 'outcome: collision' }).waitFor();
  const error = await page.locator('.run-head').innerText();
  assert.match(error, /the flight ended in a collision: the drone hit an obstacle/);
  assert.doesNotMatch(error, /exit code|run-job|internal/);
  // Once the stored events are replayed, the pill ends on the outcome, in the collision colour.
  await page.locator('[data-testid=flight-state].collision').waitFor({ timeout: 10000 });
  assertNoConsoleErrors();
});

step('the runs list filters, searches and deletes', async () => {
  const page = state.page;
  await goto('#/runs');
  await page.waitForSelector('tr[data-run]');
  await page.selectOption('[data-testid=filter-kind]', 'eval');
  const evaluations = (await api('/runs?kind=eval')).body.total;  // this file's, the scenario one's
  assert.ok(evaluations >= state.evalRuns.length);
  await waitUntil('only evaluations listed', async () => {
    const kinds = await page.locator('tr[data-run]').evaluateAll((rows) => rows.map((r) => r.dataset.kind));
    return kinds.length === evaluations && kinds.every((k) => k === 'eval');
  }, 10000);
  assert.match(page.url(), /#\/runs\?kind=eval$/, 'the filter is in the address');
  // The evaluation with pass rules shows its verdict in the list; the one without shows none.
  await page.locator(`[data-testid=verdict-${state.evalRuns[0]}]`, { hasText: 'FAIL 1/2' }).waitFor();
  assert.equal(await page.locator(`[data-testid=verdict-${state.evalRuns[1]}]`).count(), 0);
  await page.selectOption('[data-testid=filter-kind]', '');
  await page.fill('[data-testid=search]', 'web-train');
  await waitUntil('the search result', async () => {
    const ids = await page.locator('tr[data-run]').evaluateAll((rows) => rows.map((r) => Number(r.dataset.run)));
    return ids.length === 1 && ids[0] === state.trainRun;
  }, 10000);
  await page.fill('[data-testid=search]', '');
  // Ticking a row redraws the list; the keyboard's focus stays on the ticked box.
  const tick = page.locator(`[data-testid=select-${state.trainRun}]`);
  await tick.focus();
  await page.keyboard.press(' ');
  await waitUntil('the redrawn, ticked row', async () => page.locator(`[data-testid=select-${state.trainRun}]`).isChecked(), 5000);
  assert.equal(await page.evaluate(() => document.activeElement && document.activeElement.dataset.testid), `select-${state.trainRun}`);
  await page.keyboard.press(' ');  // and off again, from the keyboard
  await waitUntil('the row unticked', async () => !(await page.locator(`[data-testid=select-${state.trainRun}]`).isChecked()), 5000);
  const victim = state.evalRuns[1];
  await page.waitForSelector(`tr[data-run="${victim}"]`);
  await page.click(`[data-testid=delete-${victim}]`);
  await page.click(`[data-testid=delete-${victim}]`);  // the second click confirms
  await page.waitForSelector(`tr[data-run="${victim}"]`, { state: 'detached' });
  assert.equal((await api(`/runs/${victim}`)).status, 404);
  await shot('runs');
  assertNoConsoleErrors();
});

// The numbers of a "mean [lo, hi]" cell as the page writes them; [mean] alone for one run.
function statNumbers(text) {
  return (text.match(/-?\d+(\.\d+)?(e[-+]?\d+)?/g) || []).map(Number);
}
// Four significant digits, as the page writes them.
function near4(shown, exact) {
  return Math.abs(shown - exact) <= 5e-4 * Math.abs(exact) + 1e-12;
}

// Last, so its runs do not change what the steps above count in the runs list.
step('a sweep shows its runs live, its aggregate over seeds and a heat map over the axes the reader picks', async () => {
  const page = state.page;
  // Eight one-episode trainings: two seeds in each of four cells (far_start x n_step).
  const launched = await api('/sweeps', { method: 'POST', body: { kind: 'train', name: 'web-sweep',
    base: { preset: 'paper', frames: 1000, max_episodes: 1, threads: 1, heldout_every_frames: 0, learn_every_steps: 4 },
    grid: { seed: [1, 2], far_start: [true, false], n_step: [1, 3] } } });
  assert.equal(launched.status, 201, JSON.stringify(launched.body));
  const id = launched.body.id;
  const runIds = launched.body.points.map((p) => p.run_id);
  assert.equal(runIds.length, 8);

  await goto('#/sweeps');
  const row = page.locator(`[data-testid=sweeps-table] tr[data-sweep="${id}"]`);
  await row.waitFor();
  const columns = await row.locator('td').evaluateAll((tds) => tds.map((td) => td.textContent));
  assert.deepEqual(columns.slice(0, 5), [String(id), 'web-sweep', 'train', 'local', '8']);
  assert.equal(await page.getAttribute('[data-nav=sweeps]', 'class'), 'active');
  await page.click(`[data-testid=sweep-link-${id}]`);
  assert.match(page.url(), new RegExp(`#/sweeps/${id}$`));

  // The runs reach succeeded on the open page, without a reload.
  const succeeded = () => page.locator('[data-testid=sweep-runs] tbody tr[data-status=succeeded]').count();
  await page.locator('[data-testid=sweep-runs] tbody tr').first().waitFor();
  const first = await succeeded();
  assert.ok(first < 8, `all ${first} runs had succeeded before the page opened: nothing seen live`);
  await page.evaluate(() => { window.sweepPageMark = true; });
  await shot('sweep-running');
  await page.locator('[data-testid=sweep-page][data-status=succeeded]').waitFor({ timeout: 90000 });
  assert.equal(await succeeded(), 8);
  assert.equal(await page.evaluate(() => window.sweepPageMark), true, 'the page was reloaded');
  assert.match(await page.textContent(`[data-testid=sweep-status-${id}]`), /succeeded\s*8 succeeded/);

  // The aggregate is the mean over each cell's two seeds with t_{0.975, 1} sd / sqrt(2), from
  // the runs' own summaries; the page shows the API's numbers.
  const { body: sweep } = await api(`/sweeps/${id}`);
  const agg = sweep.aggregate;
  assert.deepEqual(agg.axes, ['far_start', 'n_step']);
  assert.equal(agg.cells.length, 4);
  for (const [i, cell] of agg.cells.entries()) {
    assert.equal(cell.n, 2);
    const summaries = await Promise.all(cell.run_ids.map(async (r) => (await api(`/runs/${r}`)).body.summary));
    const tr = page.locator(`[data-testid=aggregate-table] tbody tr[data-cell="${i}"]`);
    assert.equal(await tr.locator('td[data-axis=far_start]').textContent(), String(cell.values.far_start));
    assert.equal(await tr.locator('td[data-axis=n_step]').textContent(), String(cell.values.n_step));
    assert.equal(await tr.locator('td[data-col=n]').textContent(), '2');
    const links = await tr.locator('.run-links a').evaluateAll((as) => as.map((a) => a.getAttribute('href')));
    assert.deepEqual(links, cell.run_ids.map((r) => `#/runs/${r}`));
    for (const metric of ['success_rate', 'return', 'frames_per_s']) {
      const [a, b] = summaries.map((s) => s[metric]);
      const stat = cell.metrics[metric];
      assert.ok(Math.abs(stat.mean - (a + b) / 2) < 1e-9, `${metric} mean ${stat.mean} of ${a}, ${b}`);
      assert.ok(Math.abs(stat.hi - stat.mean - 12.7062 * Math.abs(a - b) / 2) < 1e-6 * (1 + Math.abs(a - b)), `${metric} interval`);
      const shown = statNumbers(await tr.locator(`td[data-metric=${metric}]`).textContent());
      assert.equal(shown.length, 3, `${metric}: mean [lo, hi]`);
      [stat.mean, stat.lo, stat.hi].forEach((v, k) => assert.ok(near4(shown[k], v), `${metric}: shown ${shown[k]} for ${v}`));
    }
  }
  await shot('sweep');

  // The heat map: far_start across, n_step down, by default; each square one cell's mean.
  const squares = () => page.locator('[data-testid=heatmap] td.heat-square').evaluateAll((tds) =>
    tds.map((td) => ({ x: td.dataset.x, y: td.dataset.y, text: td.textContent })));
  const cellOf = (values) => agg.cells.find((c) => Object.entries(values).every(([k, v]) => String(c.values[k]) === v));
  const checkSquares = async (x, y, metric) => {
    const got = await squares();
    assert.equal(got.length, 4);
    for (const sq of got) {
      const mean = cellOf({ [x]: sq.x, [y]: sq.y }).metrics[metric].mean;
      assert.ok(near4(Number(sq.text), mean), `${x}=${sq.x} ${y}=${sq.y}: ${sq.text} for ${metric} ${mean}`);
    }
    return got;
  };
  assert.equal(await page.inputValue('[data-testid=heat-x]'), 'far_start');
  assert.equal(await page.inputValue('[data-testid=heat-y]'), 'n_step');
  await checkSquares('far_start', 'n_step', 'success_rate');
  // Swapped, on another metric: the same cells, transposed.
  await page.selectOption('[data-testid=heat-metric]', 'frames_per_s');
  await page.selectOption('[data-testid=heat-x]', 'n_step');
  await page.selectOption('[data-testid=heat-y]', 'far_start');
  const swapped = await checkSquares('n_step', 'far_start', 'frames_per_s');
  assert.deepEqual(swapped.slice(0, 2).map((s) => s.y), ['true', 'true'], 'far_start down the side now');
  assert.match(page.url(), /x=n_step&y=far_start&metric=frames_per_s/);
  // Without a second axis a square is the mean of the cells' means over far_start.
  await page.selectOption('[data-testid=heat-y]', '');
  const marginal = await squares();
  assert.equal(marginal.length, 2);
  for (const sq of marginal) {
    const cells = agg.cells.filter((c) => String(c.values.n_step) === sq.x);
    const mean = cells.reduce((s, c) => s + c.metrics.frames_per_s.mean, 0) / cells.length;
    assert.ok(near4(Number(sq.text), mean), `n_step=${sq.x}: ${sq.text} for ${mean}`);
  }
  await page.selectOption('[data-testid=heat-y]', 'far_start');
  await shot('sweep-heatmap');

  // A run of a cell, and back to the sweep as the reader left it (the address keeps the choice).
  const cell0 = agg.cells[0];
  await page.click(`[data-testid=cell-run-${cell0.run_ids[0]}]`);
  assert.match(page.url(), new RegExp(`#/runs/${cell0.run_ids[0]}$`));
  await page.locator('[data-testid=run-status] [data-status=succeeded]').waitFor();
  await page.goBack();
  await page.locator('[data-testid=heatmap]').waitFor();
  assert.equal(await page.inputValue('[data-testid=heat-x]'), 'n_step');
  assert.equal(await page.inputValue('[data-testid=heat-metric]'), 'frames_per_s');
  // The sweep's compare link names all its runs; a cell's, its own.
  assert.equal(await page.getAttribute('[data-testid=sweep-compare]', 'href'), `#/compare?runs=${runIds.join(',')}`);
  await page.click('[data-testid=cell-compare-0]');
  assert.match(page.url(), new RegExp(`#/compare\\?runs=${cell0.run_ids.join(',')}$`));
  await page.locator('[data-plot="compare-return"]').waitFor();
  const compared = await page.locator('table.grid:not(.config-table) tbody tr td:first-child a').evaluateAll((as) => as.map((a) => Number(a.textContent)));
  assert.deepEqual(compared, cell0.run_ids);

  // Both pages fit a phone without sideways scroll.
  await page.setViewportSize({ width: 390, height: 844 });
  for (const hash of ['#/sweeps', `#/sweeps/${id}`]) {
    await goto(hash);
    await page.waitForSelector('main#view > :not(p.muted)');
    const m = await page.evaluate(() => ({ scroll: document.documentElement.scrollWidth, inner: window.innerWidth }));
    assert.ok(m.scroll <= m.inner, `390x844 ${hash}: scrollWidth ${m.scroll} > ${m.inner}`);
  }
  await page.setViewportSize({ width: 1280, height: 800 });
  assertNoConsoleErrors();
});
