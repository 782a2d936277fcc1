// The dcr design portal: edit a job (form + JSON), submit it, follow it, show its result.
// Plain JavaScript, no build step; it talks only to this server's API.
'use strict';

const TOKEN_KEY = 'dcr.token';
const FINISHED = new Set(['succeeded', 'failed', 'cancelled']);
const ANALYSES = ['modal', 'frf', 'critical_speeds', 'response', 'verification'];
const COMPONENTS = [
  ['Fx', 'N'], ['Fy', 'N'], ['Fz', 'N'], ['F', 'N'],
  ['Tx', 'N·mm'], ['Ty', 'N·mm'], ['Tz', 'N·mm'], ['T', 'N·mm'],
];
const DOF = ['δx', 'δy', 'δz', 'θx', 'θy', 'θz'];
const DOF_NAMES = { x: 'δx', y: 'δy', z: 'δz', rx: 'θx', ry: 'θy', rz: 'θz' };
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
  /** Blob URLs of the plots on show, revoked when they are replaced. */
  blobUrls: [],
  shownId: null,
  /** The last record shown in the run card. */
  shownRecord: null,
};

// ---------------------------------------------------------------- API access

class ApiError extends Error {
  constructor(status, problem, retryAfter) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
    this.retryAfter = retryAfter;
  }
}

function token() {
  return localStorage.getItem(TOKEN_KEY) || '';
}

function authHeaders(extra = {}) {
  const headers = { ...extra };
  if (token()) headers.Authorization = `Bearer ${token()}`;
  return headers;
}

/** fetch with the bearer token; a non-2xx answer throws an ApiError carrying its problem. */
async function call(path, options = {}) {
  let response;
  try {
    response = await fetch(path, { ...options, headers: authHeaders(options.headers) });
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, { title: 'Network error', detail: `the server did not answer (${e.message})` });
  }
  if (response.ok) return response;
  let problem;
  try {
    problem = await response.json();
  } catch {
    problem = { title: response.statusText || 'Error', detail: `HTTP ${response.status}` };
  }
  throw new ApiError(response.status, problem, response.headers.get('Retry-After'));
}

async function callJson(path, options) {
  return (await call(path, options)).json();
}

const jobPath = (id, rest = '') => `/v1/jobs/${encodeURIComponent(id)}${rest}`;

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

function fmt(x) {
  if (x === null || x === undefined) return '—';
  if (typeof x !== 'number') return String(x);
  const a = Math.abs(x);
  if (Number.isInteger(x) && a < 1e6) return String(x);
  if (a >= 1e6 || a < 1e-3) return x.toExponential(3);
  if (a >= 1000) return x.toFixed(0);
  return String(Number(x.toPrecision(4)));
}

function pct(x) {
  return x === null || x === undefined ? '—' : x.toFixed(2);
}

/** A table from header rows (arrays of strings or [text, colspan]) and body rows. */
function table(name, caption, headRows, bodyRows) {
  const t = document.createElement('table');
  t.className = 'data';
  t.dataset.table = name;
  const c = document.createElement('caption');
  c.textContent = caption;
  t.append(c);
  const thead = document.createElement('thead');
  for (const row of headRows) {
    const tr = document.createElement('tr');
    for (const cell of row) {
      const th = document.createElement('th');
      th.scope = 'col';
      const [text, span] = Array.isArray(cell) ? cell : [cell, 1];
      th.textContent = text;
      if (span > 1) {
        th.colSpan = span;
        th.scope = 'colgroup';
      }
      tr.append(th);
    }
    thead.append(tr);
  }
  const tbody = document.createElement('tbody');
  for (const row of bodyRows) {
    const tr = document.createElement('tr');
    row.forEach((cell, i) => {
      const td = document.createElement(i === 0 ? 'th' : 'td');
      if (i === 0) td.scope = 'row';
      td.textContent = cell;
      if (i > 0 && /^[-−0-9.e+]+$/i.test(cell)) td.className = 'num';
      tr.append(td);
    });
    tbody.append(tr);
  }
  t.append(thead, tbody);
  const wrap = document.createElement('div');
  wrap.className = 'table-wrap';
  wrap.append(t);
  return wrap;
}

function section(title, ...children) {
  const s = document.createElement('section');
  s.className = 'result-section';
  const h = document.createElement('h3');
  h.textContent = title;
  const tables = document.createElement('div');
  tables.className = 'tables';
  tables.append(...children.filter(Boolean));
  s.append(h, tables);
  return s;
}

/** The headline figures, above the tables. */
function summary(r) {
  const tiles = [];
  const o = r.balance && r.balance.objective;
  if (o) tiles.push(['Objective', `${fmt(o.optimized)}`, `from ${fmt(o.unbalanced)} unbalanced; gap ${fmt(o.gap)}`]);
  for (const [c, label] of [['F', 'Shaking force |F|'], ['T', 'Shaking moment |T|']]) {
    const v = r.rms && r.rms.vs && r.rms.vs[c];
    if (v) tiles.push([`${label}, VS ramp`, `${pct(v.reduction_pct)} %`, `RMS ${fmt(v.unbalanced)} → ${fmt(v.balanced)} ${c === 'F' ? 'N' : 'N·mm'}`]);
  }
  if (r.modal && r.modal.modes.length) {
    const f = r.modal.modes.map((m) => m.frequency_hz);
    tiles.push(['Natural frequencies', `${fmt(Math.min(...f))}–${fmt(Math.max(...f))} Hz`, `${f.length} rigid-body modes on the mounts`]);
  }
  const box = document.createElement('div');
  box.className = 'tiles';
  for (const [title, value, note] of tiles) {
    const tile = document.createElement('div');
    tile.className = 'tile';
    const t = document.createElement('span');
    t.className = 'tile-title';
    t.textContent = title;
    const v = document.createElement('strong');
    v.textContent = value;
    const n = document.createElement('span');
    n.className = 'hint';
    n.textContent = note;
    tile.append(t, v, n);
    box.append(tile);
  }
  return tiles.length ? box : null;
}

function balanceTables(r) {
  const b = r.balance;
  if (!b) {
    const rows = (r.counterweights || []).map((cw) => [cw.name, fmt(cw.mass_kg)]);
    return section('Counterweights', table('counterweights', 'Counterweight masses (analyze job)', [['Name', 'Mass (kg)']], rows));
  }
  const cmp = r.comparison && r.comparison.balance;
  const head = ['Counterweight', 'Min (kg)', 'Initial (kg)', 'Max (kg)'];
  if (cmp) head.push('VS-optimised (kg)', 'CS-optimised (kg)');
  else head.push(`Optimised, ${b.mode.toUpperCase()} (kg)`);
  head.push('Certified (kg)');
  const rows = b.counterweights.map((cw, i) => {
    const row = [cw.name, fmt(cw.min_kg), fmt(cw.initial_kg), fmt(cw.max_kg)];
    if (cmp) row.push(fmt(cmp.vs.counterweights[i].optimized_kg), fmt(cmp.cs.counterweights[i].optimized_kg));
    else row.push(fmt(cw.optimized_kg));
    row.push(fmt(cw.certified_kg));
    return row;
  });
  const o = b.objective;
  const s = b.solver;
  const objective = table('objective', `Objective (paper eq. 30): ${o.metric}, normalised by ${o.normalize}, σ₁ = ${o.force_weight}, σ₂ = ${o.moment_weight}`,
    [['Quantity', 'Value']], [
      ['Unbalanced (μ = 0)', fmt(o.unbalanced)],
      ['Initial masses', fmt(o.initial)],
      ['Optimised', fmt(o.optimized)],
      ['Certified optimum', fmt(o.certified_optimum)],
      ['Gap to the certified optimum', fmt(o.gap)],
      [`Solver ${s.method}: iterations`, fmt(s.iterations)],
      ['Objective evaluations', fmt(s.evaluations)],
      ['Termination', s.termination],
      ['Solver time (ms)', fmt(s.elapsed_ms)],
    ]);
  return section('Balancing',
    table('counterweights', 'Table 2: counterweight masses', [head], rows),
    objective);
}

function rmsTable(r) {
  if (!r.rms) return null;
  const profiles = [['cs', 'CS'], ['vs', 'VS']].filter(([p]) => r.rms[p]);
  const head1 = ['', ...profiles.map(([p, label]) => [`${label} (${profileNote(r, p)})`, 3])];
  const head2 = ['Component', ...profiles.flatMap(() => ['Unbalanced', 'Balanced', 'Reduction %'])];
  const rows = COMPONENTS.map(([c, unit]) => [
    `${c} (${unit})`,
    ...profiles.flatMap(([p]) => {
      const v = r.rms[p][c];
      return [fmt(v.unbalanced), fmt(v.balanced), pct(v.reduction_pct)];
    }),
  ]);
  return section('Shaking forces and moments',
    table('rms', 'Table 4: RMS of the shaking forces and moments, unbalanced and balanced', [head1, head2], rows));
}

function profileNote(r, profile) {
  const p = r.profiles && r.profiles[profile];
  const what = profile === 'vs' ? 'speed ramp' : 'constant speed';
  return p ? `${what}, ${fmt(p.duration_s)} s` : what;
}

function comparisonTable(r) {
  const c = r.comparison;
  if (!c || !c.vs) return null;
  const profiles = [['vs', 'evaluated on VS'], ['cs', 'evaluated on CS']].filter(([p]) => c[p]);
  const head1 = ['', ...profiles.map(([, label]) => [label, 3])];
  const head2 = ['Component', ...profiles.flatMap(() => ['CS balancing', 'VS balancing', 'Diff %'])];
  const rows = COMPONENTS.map(([k, unit]) => [
    `${k} (${unit})`,
    ...profiles.flatMap(([p]) => {
      const v = c[p][k];
      return [fmt(v.cs_optimized), fmt(v.vs_optimized), pct(v.diff_pct)];
    }),
  ]);
  return section('VS versus CS balancing',
    table('comparison', 'Table 3: RMS with CS- and VS-optimised masses; Diff % = (CS − VS)/CS · 100 (eq. 32)', [head1, head2], rows));
}

function modalTables(r) {
  const parts = [];
  if (r.modal) {
    const rows = r.modal.modes.map((m, i) => [
      String(m.number || i + 1), fmt(m.frequency_hz), fmt(m.damping_ratio),
      ...m.energy_pct.map((e) => e.toFixed(1)), DOF_NAMES[m.dominant] || m.dominant,
    ]);
    parts.push(table('modes', 'Natural frequencies and modal kinetic energy distribution over the six DOF (%)',
      [['Mode', 'Frequency (Hz)', 'Damping ratio', ...DOF, 'Dominant']], rows));
  }
  if (r.frf && r.frf.table) {
    const rows = r.frf.table.map((t) => [String(t.mode), fmt(t.modal_hz), fmt(t.frf_hz), pct(t.diff_pct)]);
    parts.push(table('frf', `Table 5: natural frequencies, modal vs FRF peaks (driving point ${r.frf.point_mm.join(', ')} mm)`,
      [['Mode', 'Modal (Hz)', 'FRF (Hz)', 'Difference %']], rows));
  }
  return parts.length ? section('Modes and frequency response', ...parts) : null;
}

function criticalTables(r) {
  const c = r.critical_speeds;
  if (!c) return null;
  // A mode × order grid of the crank speeds (rpm) where order · rpm / 60 = f_n.
  const orders = Array.from({ length: c.max_order }, (_, i) => i + 1);
  const modes = [...new Set(c.crossings.map((x) => x.mode))].sort((a, b) => a - b);
  const frequency = (mode) => {
    const m = r.modal && r.modal.modes.find((x) => (x.number || 0) === mode);
    return m ? fmt(m.frequency_hz) : '—';
  };
  const crossings = modes.map((mode) => [String(mode), frequency(mode), ...orders.map((order) => {
    const hit = c.crossings.find((x) => x.mode === mode && x.order === order);
    return hit ? fmt(hit.rpm) : '—';
  })]);
  const bands = c.safe_bands_rpm.map(([from, to], i) => [String(i + 1), fmt(from), fmt(to)]);
  const [lo, hi] = c.rpm_range || [];
  return section('Critical speeds',
    table('critical', `Crank speeds (rpm) where an excitation order meets a natural frequency, ${fmt(lo)}–${fmt(hi)} rpm`,
      [['Mode', 'f (Hz)', ...orders.map((o) => `Order ${o}`)]], crossings),
    table('safe-bands', `Safe speed bands: no order within ±${c.margin_pct} % of a natural frequency`,
      [['Band', 'From (rpm)', 'To (rpm)']], bands));
}

function responseTables(r) {
  const parts = [];
  const resp = r.response;
  if (resp) {
    const cases = ['unbalanced', 'balanced', 'cs_balanced'].filter((k) => resp[k]);
    const rows = cases.map((k) => {
      const c = resp[k];
      const red = k === 'unbalanced' ? null : resp.reduction_pct && resp.reduction_pct[k];
      return [k.replace('_', ' '),
        fmt(c.rms_mm_s.x), fmt(c.rms_mm_s.y), fmt(c.rms_mm_s.z),
        fmt(c.peak_mm_s.x), fmt(c.peak_mm_s.y), fmt(c.peak_mm_s.z),
        red ? pct(red.velocity.x) : '—', red ? pct(red.velocity.y) : '—'];
    });
    const p = resp.profile;
    parts.push(table('response', `Velocity of the centre of gravity, ${fmt(p.from_rpm)} → ${fmt(p.to_rpm)} rpm in ${fmt(p.ramp_s)} s, hold ${fmt(p.hold_s)} s`,
      [['Excitation', 'RMS x (mm/s)', 'RMS y (mm/s)', 'RMS z (mm/s)', 'Peak x (mm/s)', 'Peak y (mm/s)', 'Peak z (mm/s)', 'Reduction x %', 'Reduction y %']], rows));
  }
  const v = r.verification;
  if (v) {
    const rows = ['x', 'y', 'z'].map((k) => [k, fmt(v.time_domain_rms_mm_s[k]), fmt(v.harmonic_rms_mm_s[k]), pct(v.diff_pct[k])]);
    parts.push(table('verification', `Verification at ${fmt(v.rpm)} rpm over ${fmt(v.window_s)} s: time integration vs harmonic solution`,
      [['Velocity', 'Time domain RMS (mm/s)', 'Harmonic RMS (mm/s)', 'Difference %']], rows));
  }
  return parts.length ? section('Response of the block', ...parts) : null;
}

function renderResult(r) {
  $('result-body').replaceChildren(...[
    summary(r), balanceTables(r), rmsTable(r), comparisonTable(r), modalTables(r), criticalTables(r), responseTables(r),
  ].filter(Boolean));
  $('results').hidden = false;
}

async function renderPlots(id) {
  for (const url of state.blobUrls) URL.revokeObjectURL(url);
  state.blobUrls = [];
  const box = $('plots');
  const note = $('plots-note');
  box.replaceChildren();
  box.dataset.state = 'loading';
  note.textContent = '';
  let listing;
  try {
    listing = await callJson(jobPath(id, '/plots'));
  } catch (e) {
    box.dataset.state = e instanceof ApiError && e.status === 404 ? 'unavailable' : 'error';
    note.textContent = box.dataset.state === 'unavailable'
      ? 'This server has no plots for the job (the plot endpoints are not available).'
      : `The plots could not be listed: ${e.message}`;
    return;
  }
  const figures = listing.plots.map(async (plot) => {
    const figure = document.createElement('figure');
    const img = document.createElement('img');
    img.alt = plot.title;
    img.dataset.plot = plot.name;
    const caption = document.createElement('figcaption');
    const link = document.createElement('a');
    link.textContent = plot.title;
    link.href = plot.url;
    link.target = '_blank';
    link.rel = 'noopener';
    caption.append(link);
    figure.append(img, caption);
    box.append(figure);
    const loaded = new Promise((resolve) => {
      img.onload = resolve;
      img.onerror = resolve;
    });
    if (token()) {
      try {
        const blob = await (await call(plot.url)).blob();
        const url = URL.createObjectURL(blob);
        state.blobUrls.push(url);
        img.src = url;
      } catch (e) {
        caption.append(` (not loaded: ${e.message})`);
        return;
      }
    } else {
      img.src = plot.url;
    }
    await loaded;
  });
  await Promise.all(figures);
  note.textContent = listing.plots.length ? '' : 'No plots for this job.';
  box.dataset.state = 'done';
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
