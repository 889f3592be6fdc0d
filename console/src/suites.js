// Suites: the list (GET /suites, paged by the server, newest first, each
// with its state, verdict and counts) and one suite's table of entries
// (GET /suites/{id}). Both follow the runs live (the `run` events).

import { get } from './api.js';
import { h, num, table, badge } from './dom.js';

const PER_PAGE = 20;

function verdictBadge(verdict) {
  const kind = verdict === 'passed' ? 'pass' : (verdict === 'failed' ? 'fail' : 'none');
  return badge(`verdict ${verdict}`, kind);
}

function countsText(c) {
  return `${c.total} entries: ${c.passed} passed, ${c.failed} failed, ${c.running} running, ${c.queued} queued, `
    + `${c.aborted} aborted, ${c.interrupted} interrupted, ${c.requeued} re-queued`;
}

function suiteTable(s) {
  return h('section', { 'aria-labelledby': 'suite-title', dataset: { suite: s.id, state: s.state, verdict: s.verdict } },
    h('h1#suite-title', {}, `Suite ${s.id}: ${s.name}`),
    h('p', {}, h('a', { href: '#/suites' }, '← all suites')),
    h('p', {}, badge(s.state), ' ', verdictBadge(s.verdict), ` · ${countsText(s.counts)} · on interrupt: ${s.on_interrupt}`),
    table('Entries of the suite', ['entry', 'run', 'bench', 'state', 'verdict', 'rmse_deg', 'attempt', 'reason'],
      s.runs.map((e) => h('tr', { dataset: { entry: e.name, state: e.state || '', verdict: e.verdict || '' } },
        h('th', { scope: 'row' }, e.name), h('td', {}, h('a', { href: `#/runs/${e.run_id}` }, `run ${e.run_id}`)),
        h('td', {}, e.bench_id || 'any'), h('td', {}, badge(e.state || 'deleted')), h('td', {}, badge(e.verdict || '–', e.verdict || 'none')),
        h('td', {}, num(e.rmse_deg, 3)), h('td', {}, String(e.attempt)), h('td', {}, e.reason || ''))), 'suite'));
}

function suiteList(list, page) {
  const pages = Math.max(1, Math.ceil(list.total / PER_PAGE));
  const link = (p, text) => h('a', { href: `#/suites?page=${p}` }, text);
  const first = list.total ? (page - 1) * PER_PAGE + 1 : 0;
  return [
    h('h1', {}, 'Suites'),
    h('p', {}, 'Suites are submitted with ', h('code', {}, 'ankle-daemon suite FILE'), ' or POST /api/v1/suites.'),
    list.total || page > 1
      ? table(`Suites ${first}–${first ? first + list.suites.length - 1 : 0} of ${list.total}`,
        ['suite', 'name', 'state', 'verdict', 'entries', 'passed', 'failed', 'running', 'queued', 'submitted'],
        list.suites.map((s) => h('tr', { dataset: { suite: s.id, state: s.state, verdict: s.verdict } },
          h('th', { scope: 'row' }, h('a', { href: `#/suites/${s.id}` }, `suite ${s.id}`)),
          h('td', {}, s.name), h('td', {}, badge(s.state)), h('td', {}, verdictBadge(s.verdict)),
          h('td', {}, String(s.counts.total)), h('td', {}, String(s.counts.passed)), h('td', {}, String(s.counts.failed)),
          h('td', {}, String(s.counts.running)), h('td', {}, String(s.counts.queued)),
          h('td', {}, s.created_at.replace('T', ' ').replace(/\..*/, '')))), 'suites')
      : h('p.muted', {}, 'No suite yet.'),
    h('nav.pager', { 'aria-label': 'Pages of suites' },
      page > 1 ? link(page - 1, '← newer') : null, ` page ${page} of ${pages} `,
      page < pages ? link(page + 1, 'older →') : null),
  ];
}

export function render(main, id, query) {
  const page = Math.max(1, Number(query && query.get('page')) || 1);
  let alive = true;
  let pending = null;
  async function load() {
    if (id) {
      const s = await get(`/suites/${id}`);
      if (alive) main.replaceChildren(suiteTable(s));
      return;
    }
    const list = await get(`/suites?page=${page}&per_page=${PER_PAGE}`);
    if (alive) main.replaceChildren(...suiteList(list, page));
  }
  const failed = (e) => main.replaceChildren(h('h1', {}, 'Suites'), h('p.field-error', {}, e.message));
  load().catch(failed);
  return {
    update(kind) {
      if (kind === 'run' && !pending) pending = setTimeout(() => { pending = null; load().catch(failed); }, 200);
    },
    destroy() { alive = false; clearTimeout(pending); },
  };
}
