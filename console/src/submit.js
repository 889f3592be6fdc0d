// Submit a run. The fields, their types, bounds and help come from the
// daemon's OpenAPI document (RunRequest, TrajectoryRequest) and the chosen
// profile (GET /profiles/{name}: the longest run); nothing is restated here.
// The browser does not validate (novalidate): the daemon does, and a 422
// is shown at the field it names.

import { get, post, openApi, ApiError } from './api.js';
import { h } from './dom.js';

function resolve(doc, schema) {
  let s = schema;
  for (let i = 0; s && s.$ref && i < 10; i++) s = doc.components.schemas[s.$ref.split('/').pop()];
  if (s && Array.isArray(s.allOf)) {
    return s.allOf.map((x) => resolve(doc, x)).reduce((a, b) => ({
      ...a, ...b, properties: { ...(a.properties || {}), ...(b.properties || {}) },
      required: [...(a.required || []), ...(b.required || [])] }), {});
  }
  return s || {};
}

function types(s) {
  const t = s.type;
  return Array.isArray(t) ? t : [t];
}

/** The trajectory kinds of the OpenAPI document: {kind → object schema}. */
function trajectoryKinds(doc) {
  const tr = resolve(doc, doc.components.schemas.TrajectoryRequest);
  const kinds = {};
  for (const v of tr.oneOf || []) {
    const s = resolve(doc, v);
    const kind = s.properties && s.properties.kind && (s.properties.kind.enum || [])[0];
    if (!kind) continue;
    const scalar = Object.entries(s.properties).every(([k, p]) => k === 'kind' || types(resolve(doc, p)).some((t) => t === 'number' || t === 'integer'));
    if (scalar) kinds[kind] = s;
  }
  return kinds;
}

function fieldId(path) { return `field-${path.replace(/[^a-z0-9]+/gi, '-')}`; }

/** An input for the schema `prop` at `path` (its bounds as attributes, its description as help). */
function input(path, prop, required, override = {}) {
  const ts = types(prop);
  const isNum = ts.includes('number') || ts.includes('integer');
  const id = fieldId(path);
  const max = override.maximum ?? prop.maximum;
  const min = prop.minimum ?? prop.exclusiveMinimum;
  const help = [prop.description || '', isNum && (min !== undefined || max !== undefined)
    ? `(${min ?? '−∞'} … ${max ?? '∞'})` : ''].filter(Boolean).join(' ');
  let control;
  if (Array.isArray(prop.enum)) {
    control = h('select', { id, name: path },
      required ? null : h('option', { value: '' }, 'default'),
      prop.enum.map((v) => h('option', { value: v }, v)));
  } else {
    control = h('input', { id, name: path, type: isNum ? 'number' : 'text', step: isNum ? 'any' : null,
      min: isNum ? min : null, max: isNum ? max : null, required,
      minlength: prop.minLength, maxlength: prop.maxLength,
      placeholder: prop.example !== undefined ? String(prop.example) : (required ? '' : 'default'),
      'aria-describedby': `${id}-help ${id}-error` });
  }
  control.dataset.kind = ts.includes('integer') ? 'integer' : (isNum ? 'number' : 'string');
  return h('div.field', { dataset: { field: path } },
    h('label', { for: id }, path.split('.').pop(), required ? ' *' : ''),
    control,
    h('small.help', { id: `${id}-help` }, help),
    h('p.field-error', { id: `${id}-error`, role: 'alert', hidden: true }));
}

function value(control) {
  const v = control.value.trim();
  if (v === '') return undefined;
  if (control.dataset.kind === 'integer' || control.dataset.kind === 'number') {
    const n = Number(v);
    return Number.isFinite(n) ? n : v;
  }
  return v;
}

export function render(main, query) {
  const form = h('form.submit', { novalidate: true, 'aria-labelledby': 'submit-title' });
  const status = h('p#submit-status', { role: 'status' });
  main.append(h('h1#submit-title', {}, 'Submit a run'), form, status);
  let alive = true;

  (async () => {
    const [doc, profiles] = await Promise.all([openApi(), get('/profiles')]);
    if (!alive) return;
    const req = resolve(doc, doc.components.schemas.RunRequest);
    const kinds = trajectoryKinds(doc);
    const profileField = input('profile', { ...resolve(doc, req.properties.profile),
      enum: profiles.map((p) => p.name) }, true);
    const kindField = input('trajectory.kind', { enum: Object.keys(kinds), type: 'string',
      description: resolve(doc, doc.components.schemas.TrajectoryRequest).description }, true);
    const trajectoryBox = h('fieldset', {}, h('legend', {}, 'Trajectory'));
    const optional = ['load_kg', 'seed', 'gains', 'controller', 'bench', 'submitted_by']
      .filter((k) => req.properties[k])
      .map((k) => input(k, resolve(doc, req.properties[k]), false));
    const profileInfo = h('p.muted#profile-info');
    form.append(profileField, profileInfo, kindField, trajectoryBox,
      h('fieldset', {}, h('legend', {}, 'Options'), optional),
      h('div.actions', {}, h('button.primary', { type: 'submit' }, 'Submit run')));

    let profile = null;
    async function onProfile() {
      const name = form.elements.profile.value;
      profile = name ? await get(`/profiles/${encodeURIComponent(name)}`) : null;
      const summary = profiles.find((p) => p.name === name);
      profileInfo.textContent = summary ? `${summary.description} · angle ${summary.angle_min_deg} … ${summary.angle_max_deg} deg · load ${summary.load_mass_kg} kg` : '';
      drawTrajectory();
    }
    function drawTrajectory() {
      const kind = form.elements['trajectory.kind'].value;
      const s = kinds[kind];
      // Values typed so far survive a redraw (another profile, another kind).
      const typed = new Map([...trajectoryBox.querySelectorAll('input')].map((el) => [el.name, el.value]));
      trajectoryBox.replaceChildren(h('legend', {}, `Trajectory: ${kind}`));
      if (!s) return;
      if (s.description) trajectoryBox.append(h('p.muted', {}, s.description));
      const maxDuration = profile && profile.limits && profile.limits.max_run_duration_s;
      for (const [k, p] of Object.entries(s.properties)) {
        if (k === 'kind') continue;
        const override = k === 'duration_s' && typeof maxDuration === 'number'
          ? { maximum: Math.min(maxDuration, resolve(doc, p).maximum ?? Infinity) } : {};
        trajectoryBox.append(input(`trajectory.${k}`, resolve(doc, p), (s.required || []).includes(k), override));
      }
      for (const el of trajectoryBox.querySelectorAll('input')) {
        if (typed.has(el.name)) el.value = typed.get(el.name);
      }
      form.dataset.profile = form.elements.profile.value;
      form.dataset.kind = kind;
    }
    form.elements.profile.addEventListener('change', onProfile);
    form.elements['trajectory.kind'].addEventListener('change', drawTrajectory);
    if (query.get('profile')) form.elements.profile.value = query.get('profile');
    await onProfile();

    form.addEventListener('submit', async (e) => {
      e.preventDefault();
      for (const el of form.querySelectorAll('.field-error')) { el.hidden = true; el.textContent = ''; }
      for (const el of form.querySelectorAll('[aria-invalid]')) el.removeAttribute('aria-invalid');
      const body = { profile: form.elements.profile.value, trajectory: { kind: form.elements['trajectory.kind'].value } };
      for (const el of form.querySelectorAll('input, select')) {
        const name = el.name;
        if (!name || name === 'profile' || name === 'trajectory.kind') continue;
        const v = value(el);
        if (v === undefined) continue;
        if (name.startsWith('trajectory.')) body.trajectory[name.slice(11)] = v; else body[name] = v;
      }
      status.textContent = 'Submitting…';
      try {
        const run = await post('/runs', body);
        status.textContent = `Run ${run.id} ${run.state}.`;
        location.hash = `#/runs/${run.id}`;
      } catch (err) {
        const field = err instanceof ApiError ? err.field : null;
        const box = field && form.querySelector(`[data-field="${CSS.escape(field)}"]`);
        if (box) {
          const msg = box.querySelector('.field-error');
          msg.textContent = err.message;
          msg.hidden = false;
          const control = box.querySelector('input, select');
          control.setAttribute('aria-invalid', 'true');
          control.focus();
          status.textContent = `Refused (${err.status}): see ${field}.`;
        } else {
          status.textContent = `Refused${err.status ? ` (${err.status})` : ''}: ${field ? `${field}: ` : ''}${err.message}`;
        }
      }
    });
  })().catch((e) => { status.textContent = `Cannot build the form: ${e.message}`; });
  return { destroy() { alive = false; } };
}
