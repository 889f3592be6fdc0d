// The daemon's public API under /api/v1, with the bearer token when the
// daemon has one (kept in sessionStorage: this tab only, never a cookie).

const BASE = '/api/v1';
const TOKEN_KEY = 'ankle-hil-token';

let tokenWaiters = [];
let askToken = null;

/** The console sets how to ask the operator for the token. */
export function onTokenNeeded(fn) { askToken = fn; }

export function token() { return sessionStorage.getItem(TOKEN_KEY); }

export function setToken(t) {
  if (t) sessionStorage.setItem(TOKEN_KEY, t); else sessionStorage.removeItem(TOKEN_KEY);
  const waiters = tokenWaiters;
  tokenWaiters = [];
  waiters.forEach((w) => w());
}

function headers(extra = {}) {
  const hs = { Accept: 'application/json', ...extra };
  const t = token();
  if (t) hs.Authorization = `Bearer ${t}`;
  return hs;
}

/** An error answer of the API: status and its JSON body {error, field?, message}. */
export class ApiError extends Error {
  constructor(status, body) {
    super(body && body.message ? body.message : `HTTP ${status}`);
    this.status = status;
    this.body = body || {};
    this.field = this.body.field;
  }
}

function waitForToken(rejected) {
  return new Promise((resolve) => {
    tokenWaiters.push(resolve);
    if (askToken) askToken(rejected);
  });
}

/** fetch `path` (under /api/v1); a 401 asks for the token and retries. */
export async function request(path, { method = 'GET', body, raw = false } = {}) {
  for (;;) {
    const init = { method, headers: headers(body !== undefined ? { 'Content-Type': 'application/json' } : {}),
      credentials: 'omit', cache: 'no-store' };
    if (body !== undefined) init.body = JSON.stringify(body);
    const res = await fetch(BASE + path, init);
    if (res.status === 401) {
      await waitForToken(Boolean(token()));
      continue;
    }
    if (raw) return res;
    const text = await res.text();
    let json = null;
    try { json = text ? JSON.parse(text) : null; } catch { json = null; }
    if (!res.ok) throw new ApiError(res.status, json);
    return json;
  }
}

export const get = (path) => request(path);
export const post = (path, body) => request(path, { method: 'POST', body });

/** A file of the API as a download (with the token, so no plain link). */
export async function download(path, filename) {
  const res = await request(path, { raw: true });
  if (!res.ok) {
    let body = null;
    try { body = await res.json(); } catch { body = null; }
    throw new ApiError(res.status, body);
  }
  const blob = await res.blob();
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

let openapi = null;
/** The daemon's OpenAPI document (the form's fields and bounds come from it). */
export async function openApi() {
  if (!openapi) openapi = await get('/openapi.json');
  return openapi;
}

/**
 * Server-sent events of GET /events, read with fetch (EventSource cannot
 * send the Authorization header). `onEvent(name, data)` per event;
 * reconnects after a drop. Returns a function that stops it.
 */
export function events(query, onEvent, onState = () => {}) {
  let stopped = false;
  let controller = null;
  async function loop() {
    let backoff = 250;
    while (!stopped) {
      controller = new AbortController();
      try {
        const res = await fetch(`${BASE}/events?${query}`, {
          headers: headers({ Accept: 'text/event-stream' }), signal: controller.signal,
          credentials: 'omit', cache: 'no-store',
        });
        if (res.status === 401) { await waitForToken(Boolean(token())); continue; }
        if (!res.ok || !res.body) throw new Error(`events: HTTP ${res.status}`);
        onState(true);
        backoff = 250;
        const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
        let buf = '';
        for (;;) {
          const { value, done } = await reader.read();
          if (done) break;
          buf += value;
          let end;
          while ((end = buf.indexOf('\n\n')) >= 0) {
            const block = buf.slice(0, end);
            buf = buf.slice(end + 2);
            let name = 'message';
            const data = [];
            for (const line of block.split('\n')) {
              if (line.startsWith('event:')) name = line.slice(6).trim();
              else if (line.startsWith('data:')) data.push(line.slice(5).replace(/^ /, ''));
            }
            if (!data.length) continue;
            let parsed = null;
            try { parsed = JSON.parse(data.join('\n')); } catch { parsed = null; }
            onEvent(name, parsed);
          }
        }
      } catch (e) {
        if (stopped) return;
      }
      onState(false);
      await new Promise((r) => setTimeout(r, backoff));
      backoff = Math.min(backoff * 2, 5000);
    }
  }
  loop();
  return () => { stopped = true; if (controller) controller.abort(); };
}
