// One run: state, verdict and reason, measurements against their limits,
// metrics, events, the twin comparison (when the daemon gives one), the
// CSV and .rrd downloads, and rerun's web viewer on the run.

import { get, download, ApiError } from './api.js';
import { h, num, table, badge, progressBar } from './dom.js';
import { abortButton } from './runs.js';

/** Leaves of a JSON object as [dotted key, value] pairs (arrays kept whole). */
function leaves(obj, prefix = '') {
  if (obj === null || typeof obj !== 'object' || Array.isArray(obj)) return [[prefix, obj]];
  return Object.entries(obj).flatMap(([k, v]) => leaves(v, prefix ? `${prefix}.${k}` : k));
}

function show(v) {
  if (typeof v === 'number') return Number.isInteger(v) ? String(v) : num(v, 4);
  if (Array.isArray(v)) return v.map((x) => (typeof x === 'number' ? show(x) : JSON.stringify(x))).join(', ');
  if (v === null || v === undefined) return '–';
  return typeof v === 'object' ? JSON.stringify(v) : String(v);
}

function kvTable(caption, obj, cls) {
  return table(caption, ['name', 'value'],
    leaves(obj).map(([k, v]) => h('tr', {}, h('th', { scope: 'row' }, k), h('td', {}, show(v)))), cls);
}

function measurements(run) {
  const ms = run.measurements || [];
  if (!ms.length) return h('p.muted', {}, 'No measurements yet (the run has not finished).');
  return table('Measurements against their limits', ['measurement', 'value', 'min', 'max', 'outcome'],
    ms.map((m) => h('tr', { dataset: { measurement: m.name, outcome: m.outcome } },
      h('th', { scope: 'row' }, m.name), h('td', {}, show(m.value)),
      h('td', {}, show(m.min)), h('td', {}, show(m.max)), h('td', {}, badge(m.outcome)))), 'measurements');
}

function twin(run) {
  if (run.twin === undefined || run.twin === null) return null;
  return h('section', { 'aria-labelledby': 'twin-title' },
    h('h2#twin-title', {}, 'Twin comparison'),
    kvTable('The run against its digital twin', run.twin, 'twin'));
}

async function eventsOf(run) {
  if (Array.isArray(run.events)) return run.events;
  try {
    const page = await get(`/runs/${run.id}/events?per_page=200`);
    return Array.isArray(page) ? page : (page.events || []);
  } catch (e) {
    return [];
  }
}

function eventsTable(events) {
  if (!events.length) return h('p.muted', {}, 'No events.');
  return table('Events', ['host time', 'bench time', 'kind', 'text'],
    events.map((e) => h('tr', {}, h('td', {}, e.at), h('td', {}, e.bench_time_us != null ? `${num(e.bench_time_us / 1e6, 3)} s` : '–'),
      h('td', {}, e.kind), h('td', {}, e.text))), 'events');
}

function viewerUrl(run) {
  const live = run.state === 'running' || run.state === 'queued';
  const source = live
    ? `rerun+${location.protocol}//${location.host}/proxy`
    : `${location.origin}/api/v1/runs/${run.id}/recording.rrd`;
  return `/viewer/?url=${encodeURIComponent(source)}&hide_welcome_screen&persist=0`;
}

// With --token the viewer's own requests (gRPC-web reads, the .rrd) carry
// the token from this tab's sessionStorage: its page loads /viewer/auth.js
// first (console/src/viewer-auth.js).
function viewer(run) {
  const box = h('section.viewer', { 'aria-labelledby': 'viewer-title', dataset: { viewer: 'loading' } },
    h('h2#viewer-title', {}, run.state === 'running' ? 'Live in rerun' : 'Recording in rerun'));
  const frame = h('iframe', { src: viewerUrl(run), title: `rerun viewer of run ${run.id}`, loading: 'eager' });
  const onMessage = (e) => {
    if (e.origin === location.origin && e.source === frame.contentWindow && e.data === 'READY') {
      box.dataset.viewer = 'ready';
    }
  };
  window.addEventListener('message', onMessage);
  box.cleanup = () => window.removeEventListener('message', onMessage);
  box.append(frame);
  return box;
}

export function render(main, id, ctx) {
  const head = h('div');
  const body = h('div');
  const viewerSlot = h('div');
  main.append(head, viewerSlot, body);
  let alive = true;
  let shownState = null;
  let pending = null;
  let viewerBox = null;

  async function load() {
    let run;
    try {
      run = await get(`/runs/${id}`);
    } catch (e) {
      head.replaceChildren(h('h1', {}, `Run ${id}`), h('p.field-error', {}, e instanceof ApiError ? e.message : String(e)));
      return;
    }
    if (!alive) return;
    const here = ctx.live.bench && ctx.live.bench.runs;
    const progress = here && here.current_run === run.id ? here.progress : run.progress;
    const r = run.request;
    const files = h('p.files', {},
      h('button', { type: 'button', onclick: () => download(`/runs/${id}/samples`, `run-${id}.csv`) }, 'Samples (CSV)'), ' ',
      h('button', { type: 'button', onclick: () => download(`/runs/${id}/recording.rrd`, `run-${id}.rrd`) }, 'Recording (.rrd)'));
    head.replaceChildren(...[
      h('h1', {}, `Run ${run.id}`),
      h('p.summary', {},
        badge(run.state), ' ', h('span#verdict', { dataset: { verdict: run.verdict || '' } },
          badge(run.verdict ? `verdict ${run.verdict}` : 'no verdict yet', run.verdict || 'none')),
        ' ', run.reason ? h('span.reason', {}, run.reason) : null, ' ', abortButton(run, load)),
      run.state === 'running' ? progressBar(progress, `progress of run ${run.id}`) : null,
      h('p', {}, `${r.profile} · ${r.trajectory.kind} ${JSON.stringify(r.trajectory)} · bench ${run.bench_id || 'any'} · by ${run.submitted_by}`
        + (run.suite_id ? ` · suite ${run.suite_id}` : '')),
      files].filter(Boolean));
    const events = await eventsOf(run);
    if (!alive) return;
    body.replaceChildren(...[
      h('h2', {}, 'Measurements'), measurements(run),
      twin(run),
      ...(run.metrics ? [h('h2', {}, 'Metrics'), kvTable('Metrics of the run', run.metrics, 'metrics')] : []),
      h('h2', {}, 'Events'), eventsTable(events)].filter(Boolean));
    // The viewer follows the run: live while it runs, its .rrd once ended.
    const phase = run.state === 'running' || run.state === 'queued' ? 'live' : 'recorded';
    if (phase !== shownState && (phase === 'live' || run.finished_at)) {
      shownState = phase;
      if (viewerBox && viewerBox.cleanup) viewerBox.cleanup();
      viewerBox = viewer(run);
      viewerSlot.replaceChildren(viewerBox);
    }
  }
  function soon() {
    if (pending) return;
    pending = setTimeout(() => { pending = null; load(); }, 100);
  }
  load();
  let lastProgress = 0;
  return {
    update(kind, data) {
      if (kind === 'run' && data && data.run_id === id) soon();
      if (kind === 'bench' && ctx.live.bench && ctx.live.bench.runs.current_run === id) {
        const now = performance.now();
        if (now - lastProgress > 500) { lastProgress = now; soon(); }
      }
    },
    destroy() {
      alive = false;
      clearTimeout(pending);
      if (viewerBox && viewerBox.cleanup) viewerBox.cleanup();
    },
  };
}
