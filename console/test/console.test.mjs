// Browser tests of the bench console: Debian's chromium (/usr/bin/chromium)
// driven by playwright-core over CDP, axe-core injected into the page.
// Daemons on the emulated bench (--emulate --emulate-speed max), each with
// its own data directory. Run by scripts/console-test.sh (from
// scripts/test.sh); `--figures` measures the report's figures instead.
//
//   node console/test/console.test.mjs [--figures]

import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync, mkdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import net from 'node:net';
import { chromium } from 'playwright-core';

const ROOT = join(dirname(fileURLToPath(import.meta.url)), '..', '..');
const TARGET = process.env.CARGO_TARGET_DIR || join(ROOT, 'target');
const DAEMON = join(TARGET, 'debug', 'ankle-daemon');
const EMULATOR = join(TARGET, 'debug', 'ankle-emulator');
const AXE = readFileSync(join(ROOT, 'console', 'node_modules', 'axe-core', 'axe.min.js'), 'utf8');
const FIGURES = process.argv.includes('--figures');
const LIVE_VIEWER = process.argv.includes('--live-viewer');
const ONLY_TOKEN = process.argv.includes('--token-only');
const TOKEN = 'console-test-token';

const daemons = [];
let failures = 0;

function log(...a) { console.log('[console-test]', ...a); }

async function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.listen(0, '127.0.0.1', () => { const { port } = s.address(); s.close(() => resolve(port)); });
    s.on('error', reject);
  });
}

async function sleep(ms) { return new Promise((r) => setTimeout(r, ms)); }

async function until(what, fn, timeoutMs = 30000, everyMs = 50) {
  const end = Date.now() + timeoutMs;
  let last;
  while (Date.now() < end) {
    try { last = await fn(); if (last) return last; } catch (e) { last = e; }
    await sleep(everyMs);
  }
  throw new Error(`timed out waiting for ${what} (last: ${last})`);
}

/**
 * Start a daemon on the emulated bench (at full speed; `realtime`: at the
 * bench's own pace, for a run that lasts); resolves when its bench is connected.
 */
async function startDaemon(extra = [], dataDir = null, { realtime = false } = {}) {
  const port = await freePort();
  const dir = dataDir || mkdtempSync(join(tmpdir(), 'ankle-console-'));
  const speed = realtime ? [] : ['--emulate-speed', 'max'];
  const args = ['--emulate', ...speed, '--emulator-bin', EMULATOR,
    '--listen', `127.0.0.1:${port}`, '--data-dir', dir, '--min-free-mb', '1', ...extra];
  const child = spawn(DAEMON, args, { cwd: ROOT, stdio: ['ignore', 'ignore', 'pipe'],
    env: { ...process.env, RUST_LOG: process.env.RUST_LOG || 'warn' } });
  let stderr = '';
  child.stderr.on('data', (d) => { stderr = (stderr + d).slice(-20000); });
  const d = { port, dir, child, url: `http://127.0.0.1:${port}`, stderr: () => stderr, ownDir: !dataDir };
  daemons.push(d);
  await until(`daemon on :${port}`, async () => {
    if (child.exitCode !== null) throw new Error(`daemon exited: ${stderr}`);
    const r = await fetch(`${d.url}/api/v1/health`);
    return r.ok && (await r.json()).bench_connected;
  }, 60000, 100);
  return d;
}

async function stopDaemon(d) {
  if (d.child.exitCode === null) {
    d.child.kill('SIGTERM');
    await Promise.race([new Promise((r) => d.child.once('exit', r)), sleep(8000)]);
    if (d.child.exitCode === null) d.child.kill('SIGKILL');
  }
  if (d.ownDir) rmSync(d.dir, { recursive: true, force: true });
}

async function api(d, path, { method = 'GET', body, token } = {}) {
  const headers = {};
  if (body !== undefined) headers['Content-Type'] = 'application/json';
  if (token) headers.Authorization = `Bearer ${token}`;
  const r = await fetch(`${d.url}/api/v1${path}`, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await r.text();
  return { status: r.status, json: text ? JSON.parse(text) : null };
}

async function test(name, fn) {
  const t0 = Date.now();
  try {
    await fn();
    log(`ok   ${name} (${Date.now() - t0} ms)`);
  } catch (e) {
    failures += 1;
    log(`FAIL ${name}: ${e.stack || e}`);
  }
}

function assert(cond, msg) { if (!cond) throw new Error(msg); }

/** A page that records console errors, page errors and failed requests. */
async function openPage(browser) {
  const context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
  const page = await context.newPage();
  page.problems = [];
  page.blockedTelemetry = 0;
  page.foreign = [];
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    const text = m.text();
    // rerun's web viewer posts usage analytics to tel.rerun.io (its web
    // build has no opt-out); the viewer's CSP (connect-src 'self') blocks it,
    // so nothing leaves the machine. Those refusals are counted, not errors.
    if (/tel\.rerun\.io/.test(text) || (/^TypeError: Failed to fetch/.test(text) && /re_viewer\.js/.test(text))) {
      page.blockedTelemetry += 1;
      return;
    }
    page.problems.push(`console: ${text}`);
  });
  page.on('response', (r) => {
    const u = new URL(r.url());
    if (!['127.0.0.1', 'localhost'].includes(u.hostname) && u.protocol.startsWith('http')) page.foreign.push(r.url());
  });
  page.on('pageerror', (e) => page.problems.push(`pageerror: ${e.message}`));
  return page;
}

async function axe(page, what) {
  await page.evaluate(AXE);
  const result = await page.evaluate(async () => {
    const r = await window.axe.run(document, { resultTypes: ['violations'] });
    return r.violations.map((v) => ({ id: v.id, impact: v.impact, nodes: v.nodes.length, help: v.help,
      targets: v.nodes.slice(0, 3).map((n) => n.target.join(' ')) }));
  });
  const bad = result.filter((v) => v.impact === 'serious' || v.impact === 'critical');
  assert(!bad.length, `axe (${what}): ${JSON.stringify(bad)}`);
  return result;
}

function median(xs) { const s = [...xs].sort((a, b) => a - b); return s[Math.floor((s.length - 1) / 2)]; }

// ---------------------------------------------------------------------------

async function mainTests(browser) {
  const d = await startDaemon();
  const page = await openPage(browser);
  let runId = null;

  await test('the page loads with no console error and shows the bench connected', async () => {
    await page.goto(`${d.url}/`);
    await page.waitForSelector('#link-state[data-link="connected"]', { timeout: 60000 });
    await page.waitForSelector('table.benches tbody tr td[data-link="connected"]', { timeout: 60000 });
    const csp = (await page.request.get(`${d.url}/`)).headers()['content-security-policy'];
    assert(csp && !csp.includes('unsafe-inline'), `CSP: ${csp}`);
    await page.screenshot({ path: join(ROOT, 'docs', 'console-lab.png'), timeout: 180000 });
    assert(!page.problems.length, page.problems.join('\n'));
  });

  await test('axe-core: no serious or critical violation (lab, runs, submit)', async () => {
    await axe(page, 'lab');
    await page.goto(`${d.url}/#/runs`);
    await page.waitForSelector('table.history');
    await axe(page, 'runs');
    await page.goto(`${d.url}/#/submit`);
    await page.waitForSelector('[data-field="trajectory.duration_s"] input');
    await axe(page, 'submit');
  });

  await test('a field out of range shows the 422 message at that field', async () => {
    await page.goto(`${d.url}/#/submit`);
    await page.waitForSelector('[data-field="trajectory.duration_s"] input');
    await page.selectOption('#field-profile', 'multi-pma-4');
    await page.selectOption('#field-trajectory-kind', 'sine');
    await page.waitForSelector('form.submit[data-profile="multi-pma-4"][data-kind="sine"]');
    await page.fill('#field-trajectory-amplitude-deg', '999');
    await page.fill('#field-trajectory-omega-rad-s', '1');
    await page.fill('#field-trajectory-duration-s', '2');
    const answer = page.waitForResponse((r) => r.url().endsWith('/api/v1/runs') && r.request().method() === 'POST');
    await page.click('button[type="submit"]');
    assert((await answer).status() === 422, 'the daemon answers 422');
    const msg = page.locator('[data-field="trajectory.amplitude_deg"] .field-error');
    await msg.waitFor({ state: 'visible' });
    const text = await msg.textContent();
    assert(/180/.test(text), `the message names the bound: ${text}`);
    assert(await page.getAttribute('#field-trajectory-amplitude-deg', 'aria-invalid') === 'true', 'aria-invalid');
    page.problems = page.problems.filter((p) => !p.includes('422'));
  });

  await test('a run submitted through the form completes and its verdict appears without a reload', async () => {
    await page.fill('#field-trajectory-amplitude-deg', '20');
    await page.click('button[type="submit"]');
    await page.waitForURL(/#\/runs\/\d+$/, { timeout: 30000 });
    runId = Number(page.url().split('/').pop());
    const navigations = await page.evaluate(() => performance.getEntriesByType('navigation').length);
    await page.waitForSelector('#verdict[data-verdict="pass"], #verdict[data-verdict="fail"]', { timeout: 60000 });
    const run = (await api(d, `/runs/${runId}`)).json;
    assert(run.state === 'completed', `run ${runId} is ${run.state}`);
    const shown = await page.getAttribute('#verdict', 'data-verdict');
    assert(shown === run.verdict, `page shows ${shown}, API says ${run.verdict}`);
    assert(navigations === await page.evaluate(() => performance.getEntriesByType('navigation').length), 'no reload');
  });

  await test('the rerun viewer starts in the page for the recorded run (canvas, no wasm error)', async () => {
    assert(runId, 'a run was made');
    const rrd = page.waitForResponse((r) => r.url().endsWith(`/api/v1/runs/${runId}/recording.rrd`), { timeout: 120000 });
    await page.goto(`${d.url}/#/runs/${runId}`);
    await page.waitForSelector('.viewer iframe');
    await page.waitForSelector('.viewer[data-viewer="ready"]', { timeout: 90000 });
    const frame = page.frames().find((f) => f.url().includes('/viewer/'));
    assert(frame, 'the viewer frame');
    // Waits for what a loaded machine delays (pages, the viewer's wasm)
    // are generous; the e-stop's are not (it must latch at once).
    const canvas = await frame.waitForSelector('#the_canvas_id', { state: 'attached', timeout: 60000 });
    const box = await canvas.boundingBox();
    assert(box && box.width > 100 && box.height > 100, `canvas size ${JSON.stringify(box)}`);
    const src = await page.getAttribute('.viewer iframe', 'src');
    assert(src.includes(encodeURIComponent(`/api/v1/runs/${runId}/recording.rrd`)), src);
    const answer = await rrd;
    assert(answer.status() === 200 && answer.frame() === frame, `the viewer fetched the .rrd: ${answer.status()}`);
    await sleep(4000);
    // A frame of the wasm viewer under a software renderer on a busy host
    // can take long: the screenshot waits for it, generously.
    await page.screenshot({ path: join(ROOT, 'docs', 'console-run.png'), fullPage: false, timeout: 180000 });
    const wasm = page.problems.filter((p) => /wasm|webassembly|panick|crash/i.test(p));
    assert(!wasm.length, wasm.join('\n'));
    assert(!page.foreign.length, `answers from other origins: ${page.foreign}`);
    log(`     (the viewer's analytics to tel.rerun.io refused by its CSP: ${page.blockedTelemetry} console lines)`);
    await axe(page, 'run page');
  });

  await test('the suites view lists the suites (server pages) and opens a suite with its table', async () => {
    const sine = (duration_s) => ({ profile: 'multi-pma-4',
      trajectory: { kind: 'sine', amplitude_deg: 20, omega_rad_s: 1, duration_s } });
    const made = await api(d, '/suites', { method: 'POST', body: { name: 'console-suite',
      runs: [{ name: 'short', request: sine(1) }, { name: 'longer', request: sine(2) }] } });
    assert(made.status === 201, `POST /suites: ${made.status} ${JSON.stringify(made.json)}`);
    const id = made.json.id;
    await page.goto(`${d.url}/#/suites`);
    const row = `table.suites tbody tr[data-suite="${id}"]`;
    await page.waitForSelector(row, { timeout: 60000 });
    assert((await page.textContent(row)).includes('console-suite'), 'the row names the suite');
    // It follows the runs live: finished without a reload.
    await page.waitForSelector(`${row}[data-state="finished"]`, { timeout: 90000 });
    const listed = (await api(d, '/suites?per_page=5')).json;
    assert(listed.total >= 1 && listed.suites[0].id === id, `GET /suites: ${JSON.stringify(listed)}`);
    assert(await page.getAttribute(row, 'data-verdict') === listed.suites[0].verdict, 'the verdict shown is the API\'s');
    await axe(page, 'suites');
    await page.click(`${row} a[href="#/suites/${id}"]`);
    await page.waitForSelector(`section[data-suite="${id}"] table.suite tbody tr`, { timeout: 60000 });
    const entries = await page.$$eval('table.suite tbody tr', (rows) => rows.map((r) => r.dataset.entry));
    assert(JSON.stringify(entries) === JSON.stringify(['short', 'longer']), `entries: ${entries}`);
    await axe(page, 'a suite');
  });

  await test('the e-stop pressed with the keyboard only latches the bench, the page shows it; reset returns it to Disarmed', async () => {
    await page.goto(`${d.url}/#/runs`);
    await page.waitForSelector('#estop-state[data-latched="false"]');
    await page.keyboard.press('Escape');
    await until('estop_latched in the API', async () => (await api(d, '/bench')).json.runs.estop_latched, 5000, 10);
    await page.waitForSelector('#estop-state[data-latched="true"]', { timeout: 2000 });
    // Reset: keyboard only too (Tab to the button, Enter, confirm in the dialog).
    await page.focus('#estop-reset');
    await page.keyboard.press('Enter');
    await page.waitForSelector('#reset-dialog[open]');
    await page.focus('#reset-confirm');
    await page.keyboard.press('Enter');
    await until('Disarmed in the API', async () => {
      const runs = (await api(d, '/bench')).json.runs;
      return !runs.estop_latched && runs.mcu_state === 'Disarmed';
    }, 5000, 20);
    await page.waitForSelector('#estop-state[data-latched="false"]', { timeout: 2000 });
    const shown = await page.textContent('#estop-state');
    assert(/disarmed/i.test(shown), `page shows ${shown}`);
  });

  await test('no console error on any view', async () => {
    const rest = page.problems.filter((p) => !/status of 422/.test(p));
    assert(!rest.length, rest.join('\n'));
  });

  await page.context().close();
  return d;
}

/** In the viewer frame: the active recording's active timeline and its range. */
async function viewerTimeline(frame) {
  return frame.evaluate(() => {
    const h = window._handle;
    if (!h) return null;
    const rid = h.get_active_recording_id();
    if (!rid) return null;
    const timeline = h.get_active_timeline(rid);
    if (!timeline) return { rid, timeline: null, range: null, max: null };
    const range = h.get_timeline_time_range(rid, timeline);
    // The range as rerun gives it ({min, max} or the like): its largest number.
    const text = JSON.stringify(range, (k, v) => (typeof v === 'bigint' ? Number(v) : v));
    const numbers = (text || '').match(/-?\d+(\.\d+)?(e[+-]?\d+)?/gi) || [];
    const max = numbers.length ? Math.max(...numbers.map(Number)) : null;
    return { rid, timeline, range: text, max };
  });
}

async function tokenTests(browser) {
  // At the bench's own pace: the live run lasts while the viewer starts.
  const d = await startDaemon(['--token', TOKEN, '--protect-reads'], null, { realtime: true });
  const page = await openPage(browser);
  // The live viewer redraws as data arrives, in the page's own renderer
  // (same origin): on a busy machine every call into the page waits for it.
  page.setDefaultTimeout(180000);
  const seen = [];
  page.on('response', (r) => { if (r.url().includes('/api/v1/')) seen.push(r.status()); });
  await test('with --token --protect-reads nothing loads until the token is given', async () => {
    await page.goto(`${d.url}/`);
    await page.waitForSelector('#token-dialog[open]', { timeout: 30000 });
    await sleep(300);
    assert(await page.locator('table.benches tbody tr').count() === 0, 'no bench shown before the token');
    assert(await page.getAttribute('body', 'data-ready') === null, 'no data drawn before the token');
    assert(seen.length && seen.every((s) => s === 401), `API answers before the token: ${seen}`);
    await page.fill('#token-input', 'wrong-token');
    await page.keyboard.press('Enter');
    await page.waitForSelector('#token-error:not([hidden])', { timeout: 30000 });
    await page.fill('#token-input', TOKEN);
    await page.keyboard.press('Enter');
    await page.waitForSelector('#link-state[data-link="connected"]', { timeout: 60000 });
    const cookies = await page.context().cookies();
    assert(!cookies.length, 'no cookie');
    const problems = page.problems.filter((p) => !/401/.test(p));
    assert(!problems.length, problems.join('\n'));
  });

  await test('with --token --protect-reads the viewer shows a recorded run: its .rrd read with the token, canvas, no wasm error', async () => {
    const sub = await api(d, '/runs', { method: 'POST', token: TOKEN, body: { profile: 'multi-pma-4',
      trajectory: { kind: 'sine', amplitude_deg: 20, omega_rad_s: 1, duration_s: 1 } } });
    assert(sub.status === 201, `POST /runs: ${sub.status} ${JSON.stringify(sub.json)}`);
    const id = sub.json.id;
    await until('the run ends', async () => (await api(d, `/runs/${id}`, { token: TOKEN })).json.finished_at, 60000, 100);
    const problemsBefore = page.problems.length;
    const rrd = page.waitForResponse((r) => r.url().endsWith(`/api/v1/runs/${id}/recording.rrd`), { timeout: 180000 });
    await page.evaluate((run) => { location.hash = `#/runs/${run}`; }, id);
    const answer = await rrd;
    const auth = (await answer.request().allHeaders()).authorization;
    assert(answer.status() === 200 && auth === `Bearer ${TOKEN}` && answer.frame().url().includes('/viewer/'),
      `the viewer's .rrd: ${answer.status()}, Authorization ${auth ? 'sent' : 'missing'}`);
    await page.waitForSelector('.viewer[data-viewer="ready"]', { timeout: 180000 });
    const frame = page.frames().find((f) => f.url().includes('/viewer/'));
    const canvas = await frame.waitForSelector('#the_canvas_id', { state: 'attached', timeout: 60000 });
    const box = await canvas.boundingBox();
    assert(box && box.width > 100 && box.height > 100, `canvas size ${JSON.stringify(box)}`);
    const bad = page.problems.slice(problemsBefore).filter((p) => /wasm|webassembly|panick|crash|401/i.test(p));
    assert(!bad.length, bad.join('\n'));
    assert(!(await page.context().cookies()).length, 'no cookie');
  });

  // The live viewer under load: opt-in (`--live-viewer`). On the busy
  // 2-core machine the live viewer's redraws (chromium's software
  // rasterizer, in the page's own renderer) starve every call into the page.
  if (LIVE_VIEWER) await test('with --token --protect-reads the viewer shows the LIVE run: canvas, no wasm error, data arriving, every read with the token', async () => {
    // A long run at the bench's pace, aborted once the viewer has shown it.
    const sub = await api(d, '/runs', { method: 'POST', token: TOKEN, body: { profile: 'multi-pma-4',
      trajectory: { kind: 'sine', amplitude_deg: 20, omega_rad_s: 1, duration_s: 400 } } });
    assert(sub.status === 201, `POST /runs: ${sub.status} ${JSON.stringify(sub.json)}`);
    const id = sub.json.id;
    await until('the run is running', async () => (await api(d, `/runs/${id}`, { token: TOKEN })).json.state === 'running', 30000, 100);
    const reads = [];
    page.on('response', (r) => {
      if (/MessageProxyService\/ReadMessages$/.test(r.url())) {
        reads.push(r.request().allHeaders().then((headers) => ({ status: r.status(),
          auth: headers.authorization || null, inViewer: r.frame().url().includes('/viewer/') })));
      }
    });
    const problemsBefore = page.problems.length;
    await page.evaluate((run) => { location.hash = `#/runs/${run}`; }, id);
    await page.waitForSelector('.viewer iframe');
    const src = await page.getAttribute('.viewer iframe', 'src');
    assert(src.includes(encodeURIComponent(`rerun+http://127.0.0.1:${d.port}/proxy`)), `the live stream: ${src}`);
    // rerun's 41 MB wasm on chromium's software rasterizer: slow on a busy machine.
    await page.waitForSelector('.viewer[data-viewer="ready"]', { timeout: 240000 });
    const frame = page.frames().find((f) => f.url().includes('/viewer/'));
    assert(frame, 'the viewer frame');
    const canvas = await frame.waitForSelector('#the_canvas_id', { state: 'attached', timeout: 60000 });
    const box = await canvas.boundingBox();
    assert(box && box.width > 100 && box.height > 100, `canvas size ${JSON.stringify(box)}`);
    // Data arriving while the run runs: the live recording's timeline grows.
    const first = await until('the live recording in the viewer', async () => {
      const t = await viewerTimeline(frame);
      return t && t.max !== null ? t : null;
    }, 120000, 500);
    log(`     (live recording ${first.rid}, timeline ${first.timeline}: ${first.range})`);
    const later = await until('more data of the live run', async () => {
      const t = await viewerTimeline(frame);
      return t && t.rid === first.rid && t.max > first.max ? t : null;
    }, 120000, 500);
    const run = (await api(d, `/runs/${id}`, { token: TOKEN })).json;
    assert(run.state === 'running', `the run was still running while data arrived: ${run.state}`);
    log(`     (the timeline grew from ${first.max} to ${later.max} while run ${id} ran)`);
    const answered = await Promise.all(reads);
    assert(answered.length && answered.every((r) => r.status === 200 && r.auth === `Bearer ${TOKEN}` && r.inViewer),
      `the viewer's gRPC-web reads: ${JSON.stringify(answered)}`);
    // A recorded run's .rrd goes through the same fetch in the viewer's page.
    const rrd = await frame.evaluate(async (run) => {
      const r = await fetch(`/api/v1/runs/${run}/recording.rrd`);
      await r.body.cancel();
      return r.status;
    }, id);
    assert(rrd === 200, `the .rrd from the viewer's page: ${rrd}`);
    assert(!(await frame.evaluate(() => window._handle.has_panicked())), 'the viewer has not panicked');
    const wasm = page.problems.slice(problemsBefore).filter((p) => /wasm|webassembly|panick|crash|401/i.test(p));
    assert(!wasm.length, wasm.join('\n'));
    assert(!page.foreign.length, `answers from other origins: ${page.foreign}`);
    assert(!(await page.context().cookies()).length, 'no cookie');
    await api(d, `/runs/${id}/abort`, { method: 'POST', token: TOKEN });
  });

  await test('the guards still refuse a cross-site request (Origin) and a foreign Host', async () => {
    const r = await fetch(`${d.url}/api/v1/estop`, { method: 'POST',
      headers: { Origin: 'http://evil.example', Authorization: `Bearer ${TOKEN}` } });
    assert(r.status === 403, `cross-site POST: ${r.status}`);
    const g = await fetch(`${d.url}/rerun.sdk_comms.v1alpha1.MessageProxyService/ReadMessages`, { method: 'POST',
      headers: { Origin: 'http://evil.example', 'Content-Type': 'application/grpc-web+proto' }, body: new Uint8Array(5) });
    assert(g.status === 403, `cross-site gRPC read: ${g.status}`);
    const n = await fetch(`${d.url}/rerun.sdk_comms.v1alpha1.MessageProxyService/ReadMessages`, { method: 'POST',
      headers: { 'Content-Type': 'application/grpc-web+proto' }, body: new Uint8Array(5) });
    assert(n.status === 401, `gRPC read without the token: ${n.status}`);
    const rrd = await fetch(`${d.url}/api/v1/runs/1/recording.rrd`);
    assert(rrd.status === 401, `.rrd without the token: ${rrd.status}`);
  });
  await page.context().close();
}

// ---------------------------------------------------------------------------
// Figures (--figures): page ready, e-stop latency, a history of 10 000 runs.

async function figures(browser) {
  const d = await startDaemon();
  const page = await openPage(browser);
  const ready = [];
  const dcl = [];
  for (let i = 0; i < 10; i++) {
    await page.goto(`${d.url}/?load=${i}`);
    await page.waitForSelector('#link-state[data-link="connected"]');
    const t = await page.evaluate(() => ({ ready: Number(document.body.dataset.readyMs),
      dcl: performance.getEntriesByType('navigation')[0].domContentLoadedEventEnd }));
    ready.push(t.ready);
    dcl.push(t.dcl);
  }
  log(`page ready (first data drawn), median of 10 loads: ${median(ready).toFixed(1)} ms (DOMContentLoaded ${median(dcl).toFixed(1)} ms)`);

  const toApi = [];
  const toPage = [];
  const viaSse = [];
  for (let i = 0; i < 20; i++) {
    await page.waitForSelector('#estop-state[data-latched="false"]');
    // Click in the page; the page time of the click and of the latched display.
    const shown = page.evaluate(() => new Promise((resolve) => {
      const el = document.getElementById('estop-state');
      const t0 = performance.timeOrigin + performance.now();
      const obs = new MutationObserver(() => {
        if (el.dataset.latched === 'true') { obs.disconnect(); resolve({ t0, t1: performance.timeOrigin + performance.now() }); }
      });
      obs.observe(el, { attributes: true });
      document.getElementById('estop').click();
    }));
    let apiAt = null;
    const t0node = Date.now();
    while (apiAt === null && Date.now() - t0node < 5000) {
      if ((await api(d, '/bench')).json.runs.estop_latched) apiAt = Date.now();
    }
    const { t0, t1 } = await shown;
    toApi.push(apiAt - t0);
    toPage.push(t1 - t0);
    await api(d, '/estop/reset', { method: 'POST' });
    await page.waitForSelector('#estop-state[data-latched="false"]');
    // Pressed by another client: the page learns it from the event stream.
    const seen = page.evaluate(() => new Promise((resolve) => {
      const el = document.getElementById('estop-state');
      const obs = new MutationObserver(() => {
        if (el.dataset.latched === 'true') { obs.disconnect(); resolve(performance.timeOrigin + performance.now()); }
      });
      obs.observe(el, { attributes: true });
    }));
    const tPost = Date.now();
    await api(d, '/estop', { method: 'POST' });
    viaSse.push((await seen) - tPost);
    await api(d, '/estop/reset', { method: 'POST' });
  }
  const fmt = (xs) => `median ${median(xs).toFixed(1)} ms, worst ${Math.max(...xs).toFixed(1)} ms`;
  log(`e-stop click → API estop_latched (polled): ${fmt(toApi)}`);
  log(`e-stop click → shown on the page: ${fmt(toPage)}`);
  log(`e-stop by another client (POST /estop) → shown on the page via SSE: ${fmt(viaSse)}`);

  // A history of 10 000 runs: copies of the finished run in the database.
  const sub = await api(d, '/runs', { method: 'POST', body: { profile: 'multi-pma-4',
    trajectory: { kind: 'sine', amplitude_deg: 20, omega_rad_s: 1, duration_s: 1 } } });
  await until('the run ends', async () => (await api(d, `/runs/${sub.json.id}`)).json.finished_at, 60000, 100);
  await stopDaemon({ ...d, ownDir: false });
  daemons.splice(daemons.indexOf(d), 1);
  const py = spawn('python3', ['-c', `
import sqlite3, sys
db = sqlite3.connect(sys.argv[1])
cols = [r[1] for r in db.execute("PRAGMA table_info(runs)") if r[1] != "id"]
row = db.execute("SELECT " + ",".join(cols) + " FROM runs ORDER BY id DESC LIMIT 1").fetchone()
db.executemany("INSERT INTO runs (" + ",".join(cols) + ") VALUES (" + ",".join("?" * len(cols)) + ")", [row] * 9999)
db.commit()
print(db.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
`, join(d.dir, 'ankle.sqlite3')], { stdio: ['ignore', 'pipe', 'inherit'] });
  let out = '';
  py.stdout.on('data', (x) => { out += x; });
  await new Promise((r) => py.on('exit', r));
  log(`runs in the database: ${out.trim()}`);
  const d2 = await startDaemon([], d.dir);
  d2.ownDir = true;
  const times = [];
  for (let i = 0; i < 20; i++) {
    const t0 = performance.now();
    const r = await fetch(`${d2.url}/api/v1/runs?page=${1 + (i * 37) % 500}&per_page=20&profile=multi-pma-4&state=completed`);
    await r.json();
    times.push(performance.now() - t0);
  }
  log(`GET /runs (10 000 runs, filtered, per_page 20): ${fmt(times)}`);
  const view = [];
  for (let i = 0; i < 10; i++) {
    await page.goto(`${d2.url}/?v=${i}#/runs?page=${100 + i}`);
    const t0 = await page.evaluate(() => performance.now());
    await page.waitForSelector('table.history tbody tr');
    view.push(await page.evaluate(() => performance.now()) - t0);
  }
  const loads = [];
  for (let i = 0; i < 10; i++) {
    await page.goto(`${d2.url}/#/lab`);
    await page.waitForSelector('#link-state');
    const t0 = Date.now();
    await page.evaluate((p) => { location.hash = `#/runs?page=${p}`; }, 200 + i);
    await page.waitForSelector(`table.history caption:has-text("of 10000")`);
    loads.push(Date.now() - t0);
  }
  log(`runs view (10 000 runs) from the lab to the page drawn: ${fmt(loads)}`);
  await page.context().close();
}

// ---------------------------------------------------------------------------

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--ignore-gpu-blocklist'],
});
const started = Date.now();
try {
  mkdirSync(join(ROOT, 'docs'), { recursive: true });
  if (FIGURES) {
    await figures(browser);
  } else {
    if (!ONLY_TOKEN) await mainTests(browser);
    await tokenTests(browser);
  }
} catch (e) {
  failures += 1;
  log(`FAIL: ${e.stack || e}`);
} finally {
  await browser.close();
  for (const d of daemons) {
    if (failures) log(`daemon :${d.port} stderr (tail):\n${d.stderr().slice(-3000)}`);
    await stopDaemon(d);
  }
}
log(`${failures ? 'FAILED' : 'passed'} in ${((Date.now() - started) / 1000).toFixed(1)} s`);
process.exit(failures ? 1 : 0);
