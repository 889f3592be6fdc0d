// Small DOM helpers: elements are built with textContent (never innerHTML
// with data), so nothing the API returns is interpreted as markup.

/** h('tag.class', {attr: value}, ...children) → element. */
export function h(spec, attrs = {}, ...children) {
  const id = (spec.match(/#([\w-]+)/) || [])[1];
  const [tag, ...classes] = spec.replace(/#[\w-]+/, '').split('.');
  const el = document.createElement(tag || 'div');
  if (id) el.id = id;
  if (classes.length) el.className = classes.join(' ');
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (v === true) el.setAttribute(k, '');
    else el.setAttribute(k, String(v));
  }
  for (const c of children.flat()) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

/** A number with `digits` decimals, or an en dash. */
export function num(v, digits = 3) {
  return typeof v === 'number' && Number.isFinite(v) ? v.toFixed(digits) : '–';
}

/** A table with a caption, header cells and rows of cells. */
export function table(caption, headers, rows, cls = '') {
  return h('table' + (cls ? '.' + cls : ''), {},
    h('caption', {}, caption),
    h('thead', {}, h('tr', {}, headers.map((x) => h('th', { scope: 'col' }, x)))),
    h('tbody', {}, rows));
}

/** A verdict or state badge. */
export function badge(text, kind = text) {
  return h('span.badge', { dataset: { kind: String(kind ?? 'none') } }, text ?? '–');
}

/** A progress bar of a run (`progress` as the API gives it). */
export function progressBar(progress, label) {
  const value = progress && progress.duration_s > 0
    ? Math.min(1, progress.elapsed_s / progress.duration_s) : 0;
  return h('progress', { max: '1', value: value.toFixed(3), 'aria-label': label,
    title: progress ? `${num(progress.elapsed_s, 1)} / ${num(progress.duration_s, 1)} s` : '' });
}
