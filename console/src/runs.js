// Runs: the queue (queued and running) and the history, paged and filtered
// by the server (GET /runs?page&per_page&bench&profile&state&verdict).

import { get, post } from './api.js';
import { h, table, badge, progressBar } from './dom.js';

const PER_PAGE = 20;
const FILTERS = ['bench', 'profile', 'state', 'verdict'];

function limitsSummary(run) {
  const ms = run.measurements || [];
  if (!ms.length) return '–';
  const failed = ms.filter((m) => m.outcome === 'fail').map((m) => m.name);
  return failed.length ? `failed: ${failed.join(', ')}` : `passed all ${ms.length}`;
}

export function abortButton(run, after) {
  if (run.state !== 'queued' && run.state !== 'running') return null;
  return h('button.small', { type: 'button', 'aria-label': `Abort run ${run.id}`, onclick: async (e) => {
    e.target.disabled = true;
    try { await post(`/runs/${run.id}/abort`); } catch (err) { e.target.title = err.message; }
    after();
  } }, 'Abort');
}

function runRow(run, ctx, after) {
  const here = ctx.live.bench && ctx.live.bench.runs;
  const progress = here && here.current_run === run.id ? here.progress : run.progress;
  return h('tr', { dataset: { run: run.id, state: run.state } },
    h('th', { scope: 'row' }, h('a', { href: `#/runs/${run.id}` }, `run ${run.id}`)),
    h('td', {}, badge(run.state)),
    h('td', { 'data-verdict': run.verdict || '' }, badge(run.verdict || '–', run.verdict || 'none')),
    h('td', {}, limitsSummary(run)),
    h('td', {}, run.request.profile),
    h('td', {}, run.request.trajectory.kind),
    h('td', {}, run.bench_id || 'any'),
    h('td', {}, run.submitted_by),
    h('td', {}, run.created_at.replace('T', ' ').replace(/\..*/, '')),
    h('td', {}, run.state === 'running' ? progressBar(progress, `progress of run ${run.id}`) : (run.reason || '')),
    h('td', {}, abortButton(run, after)));
}

const HEADERS = ['run', 'state', 'verdict', 'limits', 'profile', 'trajectory', 'bench', 'by', 'submitted', 'progress / reason', ''];

export function render(main, query, ctx) {
  const page = Math.max(1, Number(query.get('page')) || 1);
  const filters = Object.fromEntries(FILTERS.map((f) => [f, query.get(f) || '']));
  const form = h('form.filters', { 'aria-label': 'Filter runs' },
    h('label', { for: 'f-bench' }, 'bench'), h('input', { id: 'f-bench', name: 'bench', value: filters.bench }),
    h('label', { for: 'f-profile' }, 'profile'), h('input', { id: 'f-profile', name: 'profile', value: filters.profile }),
    h('label', { for: 'f-state' }, 'state'),
    h('select', { id: 'f-state', name: 'state' }, ['', 'queued', 'running', 'completed', 'failed', 'aborted', 'interrupted']
      .map((s) => h('option', { value: s, selected: s === filters.state }, s || 'any'))),
    h('label', { for: 'f-verdict' }, 'verdict'),
    h('select', { id: 'f-verdict', name: 'verdict' }, ['', 'pass', 'fail']
      .map((s) => h('option', { value: s, selected: s === filters.verdict }, s || 'any'))),
    h('button', { type: 'submit' }, 'Filter'));
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    const q = new URLSearchParams();
    for (const f of FILTERS) if (form.elements[f].value) q.set(f, form.elements[f].value);
    location.hash = `#/runs?${q}`;
  });
  const queue = h('section', { 'aria-labelledby': 'queue-title' });
  const history = h('section', { 'aria-labelledby': 'history-title' });
  main.append(h('h1', {}, 'Runs'), queue, h('h2#history-title', {}, 'History'), form, history);

  let alive = true;
  let pending = null;
  async function load() {
    const q = new URLSearchParams({ page: String(page), per_page: String(PER_PAGE) });
    for (const f of FILTERS) if (filters[f]) q.set(f, filters[f]);
    const [running, queued, list] = await Promise.all([
      get('/runs?state=running&per_page=50'), get('/runs?state=queued&per_page=50'), get(`/runs?${q}`)]);
    if (!alive) return;
    const again = () => load();
    queue.replaceChildren(h('h2#queue-title', {}, 'Queue'),
      running.total + queued.total
        ? table('Running and queued runs', HEADERS, [...running.runs, ...queued.runs.reverse()].map((r) => runRow(r, ctx, again)), 'runs queue')
        : h('p.muted', {}, 'Nothing running or queued.'));
    const pages = Math.max(1, Math.ceil(list.total / PER_PAGE));
    const link = (p, text) => {
      const pq = new URLSearchParams(query);
      pq.set('page', String(p));
      return h('a', { href: `#/runs?${pq}` }, text);
    };
    history.replaceChildren(
      table(`Runs ${list.total ? (page - 1) * PER_PAGE + 1 : 0}–${(page - 1) * PER_PAGE + list.runs.length} of ${list.total}`,
        HEADERS, list.runs.map((r) => runRow(r, ctx, again)), 'runs history'),
      h('nav.pager', { 'aria-label': 'Pages' },
        page > 1 ? link(page - 1, '← newer') : null, ` page ${page} of ${pages} `,
        page < pages ? link(page + 1, 'older →') : null));
  }
  function soon() {
    if (pending) return;
    pending = setTimeout(() => { pending = null; load().catch(() => {}); }, 100);
  }
  load().catch((e) => history.replaceChildren(h('p.field-error', {}, e.message)));
  return {
    update(kind) { if (kind === 'run') soon(); },
    destroy() { alive = false; clearTimeout(pending); },
  };
}
