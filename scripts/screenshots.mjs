// The dashboard's screenshots in docs/screenshots/, taken with the shipped models: a real
// `artiqn serve` on loopback with a fresh data folder, Debian's chromium through playwright-core.
// It evaluates the lab models (Table II, two seeds to compare), saves a scenario and evaluates
// it, flies lab-iqn-s1 in the simulator, tags the runs, then shoots every view at a laptop
// (1366x768) and a phone (390x844) size, and the evaluation in the dark theme.
//
//   node scripts/screenshots.mjs ARTIQN_BINARY SOURCE_DIR OUT_DIR     (scripts/screenshots)
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { pathToFileURL } from 'node:url';

const [binary, sourceDir, outDir] = process.argv.slice(2);
if (!binary || !sourceDir || !outDir) {
  console.error('usage: node scripts/screenshots.mjs ARTIQN_BINARY SOURCE_DIR OUT_DIR');
  process.exit(2);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const log = (m) => console.error(`screenshots: ${m}`);

const data = fs.mkdtempSync(path.join(os.tmpdir(), 'artiqn-shots-'));
const portFile = path.join(data, 'ports.json');
const server = spawn(binary, ['serve', '--port', '0', '--ws-port', '0', '--data', data,
  '--web', path.join(sourceDir, 'web'), '--migrations', path.join(sourceDir, 'migrations'),
  '--models', path.join(sourceDir, 'models'), '--port-file', portFile, '--max-jobs', '2'],
{ stdio: ['ignore', 'ignore', fs.openSync(path.join(data, 'server.log'), 'a')] });
let browser = null;

async function api(p, body) {
  const res = await fetch(`${base}/api/v1${p}`, body === undefined ? {} : {
    method: body.method || 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body.json ?? body),
  });
  const out = await res.json().catch(() => null);
  if (!res.ok) throw new Error(`${p}: ${res.status} ${JSON.stringify(out)}`);
  return out;
}
const launch = (kind, name, config) => api('/jobs', { kind, name, config });
const wait = async (job) => {
  const j = await api(`/jobs/${job.id}?wait=900`);
  if (j.status !== 'succeeded') throw new Error(`job ${job.id} (${j.name}): ${j.status} ${j.error}`);
  return j;
};

let base = null;
try {
  for (let i = 0; i < 300 && !fs.existsSync(portFile); i++) await sleep(100);
  await sleep(100);
  base = `http://127.0.0.1:${JSON.parse(fs.readFileSync(portFile, 'utf8')).http_port}`;

  log('evaluating the lab models (Table II, seeds 2022 and 2023, 30 episodes per cell)');
  const models = { iqn: 'models/lab-iqn-s1.model', dqn: 'models/lab-dqn-s1.model' };
  const evalA = await launch('eval', 'lab-s1 Table II (seed 2022)', { ...models, episodes: 30, thresholds: [
    { agent: 'ART-IQN', n_obs: 2, metric: 'success_rate', min: 0.6 },
    { agent: 'ART-IQN', n_obs: 12, metric: 'collision_rate', max: 0.4 }] });
  const evalB = await launch('eval', 'lab-s1 Table II (seed 2023)', { ...models, episodes: 30, seed: 2023 });
  await wait(evalA);
  await wait(evalB);
  await api(`/runs/${evalA.run_id}`, { method: 'PATCH', json: { tags: ['lab', 'table2'], note: 'lab preset, seed-1 models: the shipped Table II cells' } });
  await api(`/runs/${evalB.run_id}`, { method: 'PATCH', json: { tags: ['lab', 'table2'] } });

  log('saving a scenario and evaluating it');
  const corridor = { arena_half_width_m: 4, start: [0, -3], goal: [0.5, 3], obstacles: [
    { type: 'rect', center: [-1, 0], size: [5, 0.4] },
    { type: 'rotated_rect', center: [2.3, 1.8], size: [0.6, 0.6], angle_deg: 45 },
    { type: 'polyline', points: [[-3, 1.5], [-2, 2], [-1, 1.5]], closed: false }] };
  await api('/scenarios', { name: 'gap-right', map: corridor });
  const evalC = await launch('eval', 'lab-s1 on gap-right', { iqn: models.iqn, scenario: 'gap-right', episodes: 20 });
  await wait(evalC);
  await api(`/runs/${evalC.run_id}`, { method: 'PATCH', json: { tags: ['lab', 'scenario'] } });

  const { chromium } = await import(pathToFileURL(path.join(sourceDir, 'web/node_modules/playwright-core/index.mjs')).href);
  browser = await chromium.launch({ executablePath: process.env.ARTIQN_CHROMIUM || '/usr/bin/chromium', headless: true, args: ['--no-sandbox', '--disable-gpu'] });
  fs.mkdirSync(outDir, { recursive: true });
  const sizes = { laptop: { width: 1366, height: 768 }, phone: { width: 390, height: 844 } };
  const shoot = async (page, name) => {
    await sleep(600);  // plots size themselves to their cards
    await page.screenshot({ path: path.join(outDir, `${name}.png`) });
    log(`${name}.png`);
  };
  const views = [
    ['runs', '#/runs?group=tag', 'tr.group-head'],
    ['eval-table2', `#/runs/${evalA.run_id}`, '[data-testid=table2] td'],
    ['compare', `#/compare?runs=${evalA.run_id},${evalB.run_id}`, '[data-testid=table2] td'],
    ['scenarios', '#/scenarios?open=gap-right', '[data-testid=scenario-check][data-state=ok]'],
    ['scenario-eval', `#/runs/${evalC.run_id}`, '[data-testid=table2] td'],
    ['replay', `#/runs/${evalA.run_id}/replay?episode=25`, 'canvas[data-testid=arena]'],
  ];
  for (const [size, viewport] of Object.entries(sizes)) {
    const context = await browser.newContext({ viewport, colorScheme: 'light' });
    const page = await context.newPage();
    for (const [name, hash, ready] of views) {
      await page.goto(`${base}/${hash}`);
      await page.locator(ready).first().waitFor({ timeout: 30000 });
      await shoot(page, `${name}-${size}`);
    }
    // A live flight of the shipped model, mid-air.
    const flight = await launch('flight', `lab-iqn-s1 over room2 (${size})`, { model: models.iqn, drone: 'sim', scenario: 'room2', max_steps: 300 });
    await page.goto(`${base}/#/runs/${flight.run_id}`);
    await page.locator('[data-testid=flight-state]', { hasText: 'flying' }).waitFor({ timeout: 30000 });
    await sleep(4000);
    await shoot(page, `flight-live-${size}`);
    await page.click('[data-testid=stop-land]');
    await api(`/jobs/${flight.id}?wait=60`);
    await context.close();
  }
  const dark = await browser.newContext({ viewport: sizes.laptop, colorScheme: 'dark' });
  const page = await dark.newPage();
  await page.goto(`${base}/#/runs/${evalA.run_id}`);
  await page.locator('[data-testid=table2] td').first().waitFor();
  await shoot(page, 'eval-table2-laptop-dark');
  await dark.close();
} finally {
  if (browser) await browser.close();
  server.kill('SIGTERM');
  fs.rmSync(data, { recursive: true, force: true });
}
