// The dcr design portal: edit a job (form + JSON), submit it, follow it, show its result.
// Plain JavaScript modules, no build step; it talks only to this server's API.
import { ApiError, TOKEN_KEY, call, callJson, jobPath, token } from './api.js';
import { fmt, renderPlots, resultSections } from './results.js';

const FINISHED = new Set(['succeeded', 'failed', 'cancelled']);
const ANALYSES = ['modal', 'frf', 'critical_speeds', 'response', 'verification'];
const CW_FIELDS = [
  { key: 'name', label: 'name', kind: 'text' },
  { key: 'mechanism', label: 'mechanism', kind: 'int-enum', options: [1, 2] },
  { key: 'link', label: 'link', kind: 'enum', options: ['crank', 'coupler', 'rocker'] },
  { key: 'radius_mm', label: 'radius (mm)', kind: 'number' },
  { key: 'angle_deg', label: 'angle (°)', kind: 'number' },
  { key: 'min_kg', label: 'min (kg)', kind: 'number' },
  { key: 'initial_kg', label: 'initial (kg)', kind: 'number' },
  { key: 'max_kg', label: 'max (kg)', kind: 'number' },
  { key: 'mass_kg', label: 'mass for analyze (kg)', kind: 'number', optional: true },
];

/** The settings `dcr` applies when a field is absent (src/model/wire.rs), written out so
 *  the form shows them; the preset supplies the model itself. */
const DEFAULTS = {
  kind: 'balance',
  balance: {
    mode: 'vs',
    solver: 'nelder_mead',
    objective: { metric: 'rms', normalize: 'unbalanced', force_weight: 0.5, moment_weight: 0.5 },
    compare: false,
    seed: 0,
  },
  speeds: {
    vs: { from_rpm: 0, to_rpm: 5000, ramp_s: 1, hold_s: 0 },
    cs: { rpm: 2000, revolutions: 10 },
  },
  analysis: Object.fromEntries(ANALYSES.map((a) => [a, true])),
  max_points: 500,
};

const $ = (id) => document.getElementById(id);
const form = $('job-form');
const jsonBox = $('json');

const state = {
  preset: null,
  doc: null,
  /** Stops following the job shown in the run card. */
  stopWatching: () => {},
  shownId: null,
  /** The last record shown in the run card. */
  shownRecord: null,
};

// ---------------------------------------------------------------- banner

function showBanner(text) {
  $('banner-text').textContent = text;
  $('banner').hidden = false;
}

function hideBanner() {
  $('banner').hidden = true;
}

/** Everything but a 422 on submit goes to the banner, worded by status. */
function bannerFor(error, what) {
  if (!(error instanceof ApiError)) {
    showBanner(`${what}: ${error.message}`);
    return;
  }
  const p = error.problem;
  const detail = p.detail || p.title || '';
  let text;
  if (error.status === 0) text = `${what}: network error, ${detail}`;
  else if (error.status === 429) {
    const wait = error.retryAfter ? ` Retry in ${error.retryAfter} s.` : '';
    text = `${what}: the server's queue is full (429).${wait}`;
  } else if (error.status === 413) text = `${what}: the job document is too large for this server (413).`;
  else if (error.status === 401) text = `${what}: a valid API token is required (401). Enter it at the top right.`;
  else if (error.status >= 500) text = `${what}: server error ${error.status}, ${p.title || ''}. ${detail}`;
  else text = `${what}: ${error.status} ${p.title || ''}: ${detail}`;
  showBanner(text);
}

// ---------------------------------------------------------------- JSON pointers

function pointerTokens(pointer) {
  if (pointer === '') return [];
  return pointer.slice(1).split('/').map((t) => t.replace(/~1/g, '/').replace(/~0/g, '~'));
}

function getAt(doc, pointer) {
  let node = doc;
  for (const key of pointerTokens(pointer)) {
    if (node === null || typeof node !== 'object') return undefined;
    node = node[key];
  }
  return node;
}

function setAt(doc, pointer, value) {
  const keys = pointerTokens(pointer);
  let node = doc;
  for (const key of keys.slice(0, -1)) {
    if (node[key] === null || typeof node[key] !== 'object') node[key] = {};
    node = node[key];
  }
  const last = keys[keys.length - 1];
  if (value === undefined) delete node[last];
  else node[last] = value;
}

/** JSON with arrays of numbers kept on one line: the document stays readable. */
function pretty(value, indent = '') {
  const inner = `${indent}  `;
  if (Array.isArray(value)) {
    if (value.every((v) => v === null || typeof v !== 'object')) return JSON.stringify(value).replace(/,/g, ', ');
    if (value.length === 0) return '[]';
    return `[\n${value.map((v) => inner + pretty(v, inner)).join(',\n')}\n${indent}]`;
  }
  if (value !== null && typeof value === 'object') {
    const entries = Object.entries(value);
    if (entries.length === 0) return '{}';
    return `{\n${entries.map(([k, v]) => `${inner}${JSON.stringify(k)}: ${pretty(v, inner)}`).join(',\n')}\n${indent}}`;
  }
  return JSON.stringify(value);
}

// ---------------------------------------------------------------- the form

/** Top-level members in reading order: what the form edits first, the model last. */
const ORDER = ['kind', 'balance', 'speeds', 'analysis', 'sample_rate_hz', 'max_points', 'counterweights', 'mechanism', 'engine'];

function ordered(object, keys) {
  const rank = (k) => (keys.includes(k) ? keys.indexOf(k) : keys.length);
  return Object.fromEntries(Object.entries(object).sort(([a], [b]) => rank(a) - rank(b)));
}

function withDefaults(preset) {
  const doc = structuredClone(preset);
  for (const [key, value] of Object.entries(DEFAULTS)) {
    if (doc[key] === undefined) doc[key] = structuredClone(value);
  }
  if (Array.isArray(doc.counterweights)) {
    doc.counterweights = doc.counterweights.map((cw) => ordered(cw, CW_FIELDS.map((f) => f.key)));
  }
  return ordered(doc, ORDER);
}

function writeJson() {
  jsonBox.value = pretty(state.doc);
}

function fieldValue(el) {
  switch (el.dataset.kind) {
    case 'boolean':
      return el.checked;
    case 'number':
    case 'integer':
      if (el.value.trim() === '') return 'optional' in el.dataset ? undefined : null;
      return Number(el.value);
    case 'int-enum':
      return Number(el.value);
    default:
      return el.value;
  }
}

function showField(el, value) {
  switch (el.dataset.kind) {
    case 'boolean':
      el.checked = value === true;
      break;
    case 'toggle':
      el.checked = value !== false && state.doc.analysis !== false;
      break;
    default:
      el.value = value === undefined || value === null ? '' : String(value);
  }
}

function renderForm() {
  renderCounterweights();
  for (const el of form.querySelectorAll('[data-pointer]')) {
    if (el === document.activeElement) continue;
    showField(el, getAt(state.doc, el.dataset.pointer));
  }
  $('balance-group').disabled = state.doc.kind === 'analyze';
}

function control(field, index, value) {
  const pointer = `/counterweights/${index}/${field.key}`;
  let el;
  if (field.options) {
    el = document.createElement('select');
    for (const option of field.options) el.add(new Option(String(option), String(option)));
  } else {
    el = document.createElement('input');
    el.type = field.kind === 'text' ? 'text' : 'number';
    if (field.kind === 'number') el.step = 'any';
    if (field.optional) el.placeholder = '= initial';
  }
  el.dataset.pointer = pointer;
  el.dataset.kind = field.kind;
  if (field.optional) el.dataset.optional = '';
  el.setAttribute('aria-label', `counterweight ${index + 1} ${field.label}`);
  showField(el, value);
  return el;
}

function renderCounterweights() {
  const rows = $('cw-rows');
  const weights = Array.isArray(state.doc.counterweights) ? state.doc.counterweights : [];
  rows.replaceChildren(...weights.map((cw, i) => {
    const tr = document.createElement('tr');
    for (const field of CW_FIELDS) {
      const td = document.createElement('td');
      td.append(control(field, i, cw ? cw[field.key] : undefined));
      tr.append(td);
    }
    const td = document.createElement('td');
    const remove = document.createElement('button');
    remove.type = 'button';
    remove.className = 'link';
    remove.textContent = 'Remove';
    remove.setAttribute('aria-label', `remove counterweight ${i + 1}`);
    remove.addEventListener('click', () => {
      state.doc.counterweights.splice(i, 1);
      writeJson();
      renderForm();
    });
    td.append(remove);
    tr.append(td);
    return tr;
  }));
}

function onFieldInput(event) {
  const el = event.target;
  if (!el.dataset || !el.dataset.pointer) return;
  clearFieldError(el);
  if (el.dataset.kind === 'toggle') {
    setAnalysis(pointerTokens(el.dataset.pointer)[1], el.checked);
  } else {
    setAt(state.doc, el.dataset.pointer, fieldValue(el));
  }
  if (el.dataset.pointer === '/kind') $('balance-group').disabled = el.value === 'analyze';
  writeJson();
}

/** `analysis` may be `true`, `false` or an object of switches; a click makes it an object. */
function setAnalysis(name, on) {
  const current = state.doc.analysis;
  if (current === null || typeof current !== 'object') {
    const all = current !== false;
    state.doc.analysis = Object.fromEntries(ANALYSES.map((a) => [a, all]));
  }
  const previous = state.doc.analysis[name];
  if (!on) state.doc.analysis[name] = false;
  else if (previous === false || previous === undefined) state.doc.analysis[name] = true;
}

function onJsonInput() {
  clearErrors();
  let parsed;
  try {
    parsed = JSON.parse(jsonBox.value);
  } catch (e) {
    listError('JSON', e.message);
    return;
  }
  if (parsed === null || typeof parsed !== 'object' || Array.isArray(parsed)) {
    listError('JSON', 'the job document must be an object');
    return;
  }
  state.doc = parsed;
  renderForm();
}

// ---------------------------------------------------------------- validation errors

function clearFieldError(el) {
  el.removeAttribute('aria-invalid');
  el.removeAttribute('aria-describedby');
  const holder = el.closest('label, td');
  if (holder) for (const note of holder.querySelectorAll('.field-error')) note.remove();
}

function clearErrors() {
  for (const el of form.querySelectorAll('[aria-invalid]')) clearFieldError(el);
  $('json-errors').replaceChildren();
}

function listError(pointer, detail) {
  const li = document.createElement('li');
  const code = document.createElement('code');
  code.textContent = pointer || '(document)';
  li.append(code, ` ${detail}`);
  $('json-errors').append(li);
}

let errorCount = 0;

/** Each error goes next to the input its pointer names, the rest under the JSON editor. */
function showFieldErrors(errors) {
  clearErrors();
  let first = null;
  for (const { pointer, detail } of errors) {
    const el = form.querySelector(`[data-pointer="${CSS.escape(pointer)}"]`);
    if (!el) {
      listError(pointer, detail);
      continue;
    }
    const note = document.createElement('span');
    note.className = 'field-error';
    note.id = `field-error-${errorCount++}`;
    note.textContent = detail;
    (el.closest('label, td') || el.parentElement).append(note);
    el.setAttribute('aria-invalid', 'true');
    const described = el.getAttribute('aria-describedby');
    el.setAttribute('aria-describedby', described ? `${described} ${note.id}` : note.id);
    first = first || el;
  }
  (first || $('json-errors')).scrollIntoView({ block: 'center', behavior: 'smooth' });
}

// ---------------------------------------------------------------- submit and follow

async function submit(event) {
  event.preventDefault();
  clearErrors();
  const text = jsonBox.value;
  try {
    JSON.parse(text);
  } catch (e) {
    listError('JSON', e.message);
    return;
  }
  const button = $('submit');
  button.disabled = true;
  $('submit-note').textContent = 'Submitting…';
  try {
    const record = await callJson('/v1/jobs', {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: text,
    });
    hideBanner();
    $('submit-note').textContent = `Accepted as ${record.id.slice(0, 8)}.`;
    follow(record);
    refreshJobs();
  } catch (e) {
    $('submit-note').textContent = '';
    if (e instanceof ApiError && e.status === 422 && Array.isArray(e.problem.errors)) {
      $('submit-note').textContent = 'The server rejected the job: see the marked fields.';
      showFieldErrors(e.problem.errors);
    } else {
      bannerFor(e, 'Submitting the job');
    }
  } finally {
    button.disabled = false;
  }
}

function fmtProgress(record) {
  const p = record.progress || {};
  const parts = [`phase ${p.phase || record.status}`];
  if (p.max_iters) parts.push(`iteration ${p.iteration} of at most ${p.max_iters}`);
  if (p.evaluations) parts.push(`${p.evaluations} evaluations`);
  if (p.best_objective !== null && p.best_objective !== undefined) parts.push(`best objective ${fmt(p.best_objective)}`);
  return parts.join(' · ');
}

/** Answers can arrive out of order (a cancel's 202 after the stream's final event):
 *  a record older than the one shown, or unfinished after a finished one, is stale. */
function isStale(record) {
  const shown = state.shownRecord;
  if (!shown || shown.id !== record.id) return false;
  return (FINISHED.has(shown.status) && !FINISHED.has(record.status)) || record.updated_at < shown.updated_at;
}

function showRun(record) {
  if (isStale(record)) return;
  state.shownRecord = record;
  $('run').hidden = false;
  $('run-id').textContent = record.id;
  const status = $('run-status');
  status.textContent = record.status;
  status.dataset.status = record.status;
  const fraction = record.progress ? record.progress.fraction : 0;
  $('run-progress').value = record.status === 'succeeded' ? 1 : fraction || 0;
  let detail = fmtProgress(record);
  if (record.error) detail += ` · ${record.error.code}: ${record.error.message}`;
  if (record.cancel_requested && !FINISHED.has(record.status)) detail += ' · cancel requested';
  $('run-detail').textContent = detail;
  const cancel = $('run-cancel');
  cancel.hidden = FINISHED.has(record.status);
  cancel.onclick = () => cancelJob(record.id);
}

/** Shows a job and follows it to its end: SSE without a token, long-polling with one
 *  (EventSource cannot send an Authorization header). */
function follow(record) {
  state.stopWatching();
  state.shownId = record.id;
  $('results').hidden = true;
  showRun(record);
  if (FINISHED.has(record.status)) {
    finished(record);
    return;
  }
  state.stopWatching = token() ? longPoll(record.id) : streamEvents(record.id);
}

function streamEvents(id) {
  const source = new EventSource(jobPath(id, '/events'));
  let done = false;
  let fallback = () => {};
  const onEvent = (event) => {
    const record = JSON.parse(event.data);
    showRun(record);
    if (FINISHED.has(record.status)) {
      done = true;
      source.close();
      finished(record);
    }
  };
  source.addEventListener('progress', onEvent);
  source.addEventListener('status', onEvent);
  source.onerror = () => {
    // The stream broke before the final event: carry on by long-polling.
    source.close();
    if (!done) fallback = longPoll(id);
  };
  return () => {
    done = true;
    source.close();
    fallback();
  };
}

function longPoll(id) {
  const abort = new AbortController();
  (async () => {
    let delay = 1000;
    while (!abort.signal.aborted) {
      try {
        const record = await callJson(jobPath(id, '?wait_s=10'), { signal: abort.signal });
        delay = 1000;
        showRun(record);
        if (FINISHED.has(record.status)) {
          finished(record);
          return;
        }
      } catch (e) {
        if (abort.signal.aborted) return;
        bannerFor(e, 'Following the job');
        if (e instanceof ApiError && [401, 404].includes(e.status)) return;
        await new Promise((resolve) => setTimeout(resolve, delay));
        delay = Math.min(delay * 2, 15000);
      }
    }
  })();
  return () => abort.abort();
}

async function finished(record) {
  refreshJobs();
  if (record.status !== 'succeeded' || record.id !== state.shownId) return;
  try {
    const result = await callJson(jobPath(record.id, '/result'));
    if (record.id !== state.shownId) return;
    renderResult(result);
    await renderPlots(record.id);
  } catch (e) {
    bannerFor(e, 'Fetching the result');
  }
}

async function cancelJob(id) {
  try {
    const record = await callJson(jobPath(id, '/cancel'), { method: 'POST' });
    if (record.id === state.shownId) showRun(record);
  } catch (e) {
    bannerFor(e, 'Cancelling the job');
  }
  refreshJobs();
}

// ---------------------------------------------------------------- recent jobs

async function refreshJobs() {
  let list;
  try {
    list = await callJson('/v1/jobs?limit=20');
  } catch (e) {
    bannerFor(e, 'Listing jobs');
    return;
  }
  const items = list.jobs.map((job) => {
    const li = document.createElement('li');
    const show = document.createElement('button');
    show.type = 'button';
    show.className = 'job';
    show.setAttribute('aria-label', `show job ${job.id}, ${job.kind}, ${job.status}`);
    const id = document.createElement('code');
    id.textContent = job.id.slice(0, 8);
    const badge = document.createElement('span');
    badge.className = 'status';
    badge.dataset.status = job.status;
    badge.textContent = job.status;
    const when = document.createElement('span');
    when.className = 'hint';
    when.textContent = `${job.kind} · ${new Date(job.created_at).toLocaleTimeString()}`;
    show.append(id, badge, when);
    show.addEventListener('click', () => follow(job));
    li.append(show);
    if (!FINISHED.has(job.status)) {
      const cancel = document.createElement('button');
      cancel.type = 'button';
      cancel.className = 'danger small';
      cancel.textContent = 'Cancel';
      cancel.setAttribute('aria-label', `cancel job ${job.id}`);
      cancel.addEventListener('click', () => cancelJob(job.id));
      li.append(cancel);
    }
    if (job.id === state.shownId) li.classList.add('current');
    return li;
  });
  $('job-list').replaceChildren(...items);
  $('jobs-empty').hidden = items.length > 0;
}

// ---------------------------------------------------------------- results

function renderResult(r) {
  $('result-body').replaceChildren(...resultSections(r));
  $('results').hidden = false;
}

// ---------------------------------------------------------------- start-up

async function loadPreset() {
  try {
    state.preset = await callJson('/v1/presets/paper');
  } catch (e) {
    bannerFor(e, 'Loading the paper preset');
    state.preset = { preset: 'paper' };
  }
  state.doc = withDefaults(state.preset);
  writeJson();
  renderForm();
  form.dataset.ready = 'true';
}

function start() {
  $('token').value = token();
  $('token-form').addEventListener('submit', (event) => {
    event.preventDefault();
    const value = $('token').value.trim();
    if (value) localStorage.setItem(TOKEN_KEY, value);
    else localStorage.removeItem(TOKEN_KEY);
    refreshJobs();
  });
  $('banner-close').addEventListener('click', hideBanner);
  form.addEventListener('input', onFieldInput);
  form.addEventListener('change', onFieldInput);
  jsonBox.addEventListener('input', onJsonInput);
  form.addEventListener('submit', submit);
  $('reset').addEventListener('click', () => {
    state.doc = withDefaults(state.preset);
    clearErrors();
    writeJson();
    renderForm();
  });
  $('cw-add').addEventListener('click', () => {
    if (!Array.isArray(state.doc.counterweights)) state.doc.counterweights = [];
    const n = state.doc.counterweights.length + 1;
    state.doc.counterweights.push({
      name: `mu${n}`, mechanism: 1, link: 'crank', radius_mm: 100, angle_deg: 180,
      min_kg: 0.01, max_kg: 10, initial_kg: 2,
    });
    writeJson();
    renderForm();
  });
  $('jobs-refresh').addEventListener('click', refreshJobs);
  setInterval(() => {
    if (document.visibilityState === 'visible') refreshJobs();
  }, 10000);
  loadPreset();
  refreshJobs();
}

start();
