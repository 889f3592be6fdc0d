// The e-stop: the red button and the Escape key on every view; the latched
// state in the header, updated on every bench/link/run event; the reset
// behind a confirmation dialog.

import { post } from './api.js';

let onChange = () => {};
let busy = false;

/** Show the e-stop state of `bench` (GET /bench) in the header. */
export function showEstop(bench) {
  const el = document.getElementById('estop-state');
  const reset = document.getElementById('estop-reset');
  const runs = bench && bench.runs;
  if (!runs) {
    el.dataset.latched = 'unknown';
    el.textContent = 'bench state unknown';
    reset.hidden = true;
    return;
  }
  const latched = Boolean(runs.estop_latched);
  el.dataset.latched = String(latched);
  el.textContent = latched
    ? 'E-STOP LATCHED'
    : `bench ${(runs.mcu_state || 'unknown').toLowerCase()}`;
  document.body.dataset.estop = String(latched);
  reset.hidden = !latched;
}

function notice(text) {
  const n = document.getElementById('notice');
  n.textContent = text;
  n.hidden = !text;
}

async function press() {
  if (busy) return;
  busy = true;
  try {
    const bench = await post('/estop');
    showEstop(bench);
    notice('');
    onChange(bench);
  } catch (e) {
    notice(`E-stop refused: ${e.message}`);
  } finally {
    busy = false;
  }
}

async function reset() {
  try {
    const bench = await post('/estop/reset');
    showEstop(bench);
    notice('');
    onChange(bench);
  } catch (e) {
    notice(`Reset refused: ${e.message}`);
  }
}

/** Wire the button, the key and the reset dialog; `changed(bench)` after each. */
export function setupEstop(changed) {
  onChange = changed;
  document.getElementById('estop').addEventListener('click', press);
  // Escape anywhere, also inside a field or a dialog (capture phase, first).
  window.addEventListener('keydown', (e) => {
    if (e.key === 'Escape' && !e.repeat) {
      e.preventDefault();
      press();
    }
  }, true);
  const dialog = document.getElementById('reset-dialog');
  document.getElementById('estop-reset').addEventListener('click', () => dialog.showModal());
  dialog.addEventListener('close', () => {
    if (dialog.returnValue === 'reset') reset();
    dialog.returnValue = '';
  });
}
