// Suites: a suite's table (GET /suites/{id}); the suites known from the
// runs' suite_id (there is no list of suites in the API).

import { get } from './api.js';
import { h, num, table, badge } from './dom.js';

function suiteTable(s) {
  const c = s.counts;
  return h('section', { 'aria-labelledby': 'suite-title' },
    h('h1#suite-title', {}, `Suite ${s.id}: ${s.name}`),
    h('p', {}, badge(s.state), ' ', badge(`verdict ${s.verdict}`, s.verdict === 'passed' ? 'pass' : (s.verdict === 'failed' ? 'fail' : 'none')),
      ` · ${c.total} entries: ${c.passed} passed, ${c.failed} failed, ${c.running} running, ${c.queued} queued, ${c.aborted} aborted, ${c.interrupted} interrupted, ${c.requeued} re-queued · on interrupt: ${s.on_interrupt}`),
    table('Entries of the suite', ['entry', 'run', 'bench', 'state', 'verdict', 'rmse_deg', 'attempt', 'reason'],
      s.runs.map((e) => h('tr', {},
        h('th', { scope: 'row' }, e.name), h('td', {}, h('a', { href: `#/runs/${e.run_id}` }, `run ${e.run_id}`)),
        h('td', {}, e.bench_id || 'any'), h('td', {}, badge(e.state)), h('td', {}, badge(e.verdict || '–', e.verdict || 'none')),
        h('td', {}, num(e.rmse_deg, 3)), h('td', {}, String(e.attempt)), h('td', {}, e.reason || ''))), 'suite'));
}

export function render(main, id) {
  let alive = true;
  let pending = null;
  async function load() {
    if (id) {
      const s = await get(`/suites/${id}`);
      if (alive) main.replaceChildren(suiteTable(s));
      return;
    }
    const page = await get('/runs?per_page=200');
    const ids = [...new Set(page.runs.map((r) => r.suite_id).filter((x) => x != null))];
    const form = h('form.filters', { 'aria-label': 'Open a suite' },
      h('label', { for: 'suite-id' }, 'suite id'), h('input', { id: 'suite-id', name: 'id', type: 'number', min: '1' }),
      h('button', { type: 'submit' }, 'Open'));
    form.addEventListener('submit', (e) => { e.preventDefault(); location.hash = `#/suites/${form.elements.id.value}`; });
    if (!alive) return;
    main.replaceChildren(h('h1', {}, 'Suites'),
      h('p', {}, 'Suites are submitted with ', h('code', {}, 'ankle-daemon suite FILE'), ' or POST /api/v1/suites.'),
      form,
      ids.length ? h('ul', {}, ids.map((s) => h('li', {}, h('a', { href: `#/suites/${s}` }, `suite ${s}`))))
        : h('p.muted', {}, 'No suite among the latest 200 runs.'));
  }
  load().catch((e) => main.replaceChildren(h('h1', {}, 'Suites'), h('p.field-error', {}, e.message)));
  return {
    update(kind) {
      if (kind === 'run' && id && !pending) pending = setTimeout(() => { pending = null; load().catch(() => {}); }, 200);
    },
    destroy() { alive = false; clearTimeout(pending); },
  };
}
