// The bench console: views by URL hash, live state from the event stream.
//   #/lab            benches of the lab, this bench's link and state
//   #/runs?…         queue and history (server-side pages and filters)
//   #/runs/ID        one run: metrics against limits, events, viewer, files
//   #/submit         a run from the profiles and the OpenAPI document
//   #/suites?page=N  suites (server-side pages); #/suites/ID a suite's table

import * as api from './api.js';
import { showEstop, setupEstop } from './estop.js';
import * as lab from './lab.js';
import * as runs from './runs.js';
import * as run from './run.js';
import * as submit from './submit.js';
import * as suites from './suites.js';

/** Live state shared by the views. */
export const live = {
  bench: null,        // GET /bench
  benches: null,      // GET /benches
  connected: false,   // the event stream
};

let current = null;   // the view shown: {update(kind, data), destroy()}

async function refreshBench() {
  try {
    const [bench, benches] = await Promise.all([api.get('/bench'), api.get('/benches')]);
    live.bench = bench;
    live.benches = benches;
    showEstop(bench);
  } catch (e) {
    showEstop(null);
    return;
  }
  if (current && current.update) current.update('bench', live);
  if (!document.body.dataset.ready) {
    // First data drawn (the figure "page ready" reads it).
    document.body.dataset.ready = 'true';
    document.body.dataset.readyMs = performance.now().toFixed(1);
  }
}

/** Coalesce bursts of events into one GET /bench (at most one in flight). */
let benchPending = null;
function benchSoon() {
  if (benchPending) return benchPending;
  benchPending = refreshBench().finally(() => { benchPending = null; });
  return benchPending;
}

let lastTick = 0;
function sampleTick() {
  const now = performance.now();
  if (now - lastTick < 500) return;
  lastTick = now;
  benchSoon();
}

function parseHash() {
  const hash = location.hash.replace(/^#/, '') || '/lab';
  const [path, query = ''] = hash.split('?');
  return { parts: path.split('/').filter(Boolean), query: new URLSearchParams(query) };
}

function route() {
  const { parts, query } = parseHash();
  const main = document.getElementById('view');
  if (current && current.destroy) current.destroy();
  main.replaceChildren();
  const name = parts[0] || 'lab';
  for (const a of document.querySelectorAll('nav a')) {
    if (a.dataset.view === name) a.setAttribute('aria-current', 'page');
    else a.removeAttribute('aria-current');
  }
  const ctx = { live, refreshBench: benchSoon };
  if (name === 'runs' && parts[1]) current = run.render(main, Number(parts[1]), ctx);
  else if (name === 'runs') current = runs.render(main, query, ctx);
  else if (name === 'submit') current = submit.render(main, query, ctx);
  else if (name === 'suites') current = suites.render(main, parts[1] ? Number(parts[1]) : null, query);
  else current = lab.render(main, ctx);
  document.title = `${name} · ankle-hil bench console`;
}

function onEvent(name, data) {
  // Live samples move the progress bars (GET /bench, twice a second at most).
  if (name === 'sample') sampleTick();
  if (name === 'bench' || name === 'link' || name === 'run' || name === 'lagged') benchSoon();
  if (current && current.update) current.update(name, data);
}

function setupToken() {
  const dialog = document.getElementById('token-dialog');
  const form = document.getElementById('token-form');
  const input = document.getElementById('token-input');
  const error = document.getElementById('token-error');
  api.onTokenNeeded((rejected) => {
    error.hidden = !rejected;
    error.textContent = rejected ? 'That token was refused (401).' : '';
    if (!dialog.open) dialog.showModal();
    input.focus();
  });
  form.addEventListener('submit', () => {
    api.setToken(input.value.trim());
    input.value = '';
  });
  // Escape is the e-stop: the token dialog stays until a token is given.
  dialog.addEventListener('cancel', (e) => e.preventDefault());
}

async function start() {
  setupToken();
  setupEstop(() => benchSoon());
  window.addEventListener('hashchange', route);
  route();
  benchSoon();
  api.events('decimate=50', onEvent, (up) => {
    live.connected = up;
    document.body.dataset.events = up ? 'live' : 'down';
    if (up) benchSoon();
  });
  // The lab's heartbeats (other benches) are not events: poll them slowly.
  setInterval(benchSoon, 5000);
}

start();
