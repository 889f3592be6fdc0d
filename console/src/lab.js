// The lab: every bench (GET /benches) and this daemon's bench in detail
// (GET /bench: link health, firmware, fingerprint, e-stop, current run).

import { h, num, table, badge, progressBar } from './dom.js';

function benchRows(live) {
  const list = (live.benches && live.benches.benches) || [];
  const here = live.bench && live.bench.runs;
  return list.map((b) => {
    const mine = here && b.current_run != null && here.current_run === b.current_run;
    const progress = mine ? here.progress : null;
    return h('tr', { dataset: { bench: b.id } },
      h('th', { scope: 'row' }, b.id),
      h('td', {}, b.profile.split(',').join(', ')),
      h('td', {}, badge(b.alive ? 'alive' : 'gone', b.alive ? 'pass' : 'fail')),
      h('td', { 'data-link': b.link }, badge(b.link, b.link === 'connected' ? 'pass' : 'warn')),
      h('td', { 'data-state': b.state }, b.state),
      h('td', {}, b.firmware || '–'),
      h('td', {}, b.lease ? `${b.lease.holder} until ${b.lease.until} (${b.lease.why})` : 'free'),
      h('td', {}, b.current_run != null
        ? [h('a', { href: `#/runs/${b.current_run}` }, `run ${b.current_run}`), ' ',
          progressBar(progress, `progress of run ${b.current_run}`)]
        : 'idle'));
  });
}

function benchDetail(live) {
  const bench = live.bench;
  if (!bench) return h('p.muted', {}, 'This bench has not answered yet.');
  const { link, runs } = bench;
  const fw = link.firmware;
  const c = link.counters || {};
  const dl = (pairs) => h('dl.grid', {}, pairs.flatMap(([k, v, attrs]) => [h('dt', {}, k), h('dd', attrs || {}, v)]));
  return h('section.card', { 'aria-labelledby': 'here-title' },
    h('h2#here-title', { id: 'here-title' }, 'This bench'),
    dl([
      ['link', badge(link.state, link.state === 'connected' ? 'pass' : 'warn'), { id: 'link-state', 'data-link': link.state }],
      ['target', link.target],
      ['bench state', runs.mcu_state || 'unknown', { id: 'mcu-state' }],
      ['e-stop', runs.estop_latched ? badge('latched', 'fail') : badge('released', 'pass')],
      ['firmware', fw ? `${fw.name} ${fw.version} (protocol ${fw.protocol_version}${fw.is_virtual ? ', virtual MCU' : ''})` : '–'],
      ['fingerprint', fw ? fw.schema_fingerprint : '–', { class: 'mono' }],
      ['host fingerprint', link.host_schema_fingerprint, { class: 'mono' }],
      ['round trip', link.rtt_us != null ? `${num(link.rtt_us / 1000, 2)} ms` : '–'],
      ['worst heartbeat gap', `${num(link.heartbeat_worst_gap_us / 1000, 1)} ms`],
      ['frames in / out', `${c.rx_frames ?? '–'} / ${c.tx_frames ?? '–'}`],
      ['CRC errors · seq gaps · missing', `${c.crc_errors ?? '–'} · ${c.seq_gaps ?? '–'} · ${c.frames_missing ?? '–'}`],
      ['last error', link.last_error || '–'],
      ['current run', runs.current_run != null
        ? [h('a', { href: `#/runs/${runs.current_run}` }, `run ${runs.current_run}`), ' ',
          progressBar(runs.progress, `progress of run ${runs.current_run}`)]
        : 'none'],
      ['queued', runs.queued.length ? runs.queued.map((id) => h('a', { href: `#/runs/${id}` }, `${id} `)) : 'none'],
    ]));
}

export function render(main, ctx) {
  const benches = h('section', { 'aria-labelledby': 'lab-title' });
  const here = h('div');
  main.append(h('h1#lab-title', { id: 'lab-title' }, 'Lab'), benches, here);
  function draw() {
    benches.replaceChildren(table('Benches of the lab',
      ['bench', 'profiles', 'alive', 'link', 'state', 'firmware', 'lease', 'run'],
      benchRows(ctx.live), 'benches'));
    here.replaceChildren(benchDetail(ctx.live));
  }
  draw();
  return { update(kind) { if (kind === 'bench') draw(); } };
}
