// The dcr design portal: edit a job (form + JSON), check it, submit it, follow it, show its
// result and its inputs; past jobs by URL, by name and side by side.
// Plain JavaScript modules, no build step; it talks only to this server's API.
import { ApiError, TOKEN_KEY, call, callJson, jobPath, token } from './api.js';
import { fmt } from './format.js';
import { renderPlots, resultSections } from './results.js';
import { compareSections } from './compare.js';

const FINISHED = new Set(['succeeded', 'failed', 'cancelled']);
const ANALYSES = ['modal', 'frf', 'critical_speeds', 'response', 'verification'];
const PAGE = 20;
const CW_FIELDS = [
  { key: 'name', label: 'name', kind: 'text' },
  { key: 'mechanism', label: 'mechanism', kind: 'int-enum', options: [1, 2] },
  { key: 'link', label: 'link', kind: 'enum', options: ['crank', 'coupler', 'rocker'] },
  { key: 'radius_mm', label: 'radius (mm)', kind: 'number', unit: 'mm' },
  { key: 'angle_deg', label: 'angle (°)', kind: 'number', unit: '°' },
  { key: 'min_kg', label: 'min (kg)', kind: 'number', unit: 'kg', min: 0 },
  { key: 'initial_kg', label: 'initial (kg)', kind: 'number', unit: 'kg', min: 0 },
  { key: 'max_kg', label: 'max (kg)', kind: 'number', unit: 'kg', min: 0 },
  { key: 'mass_kg', label: 'mass for analyze (kg)', kind: 'number', unit: 'kg', optional: true, min: 0 },
];
/** The mount fields the form edits: three components of three vectors. */
const MOUNT_FIELDS = [
  ['position_mm', 'x', 0], ['position_mm', 'y', 1], ['position_mm', 'z', 2],
  ['stiffness_n_per_mm', 'kx', 0, 0], ['stiffness_n_per_mm', 'ky', 1, 0], ['stiffness_n_per_mm', 'kz', 2, 0],
  ['damping_n_s_per_mm', 'cx', 0, 0], ['damping_n_s_per_mm', 'cy', 1, 0], ['damping_n_s_per_mm', 'cz', 2, 0],
  // The mount's local axes rotated by these angles (°) relative to the engine frame.
  ['orientation_deg', 'rx', 0], ['orientation_deg', 'ry', 1], ['orientation_deg', 'rz', 2],
];

/** The settings `dcr` applies when a field is absent, written out so the form shows them;
 *  the preset supplies the model itself. */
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
  traces: true,
  // The portal's own choice (dcr's default is false): the plots then draw every series
  // decimated by its extremes, so no peak is stepped over.
  trace_extrema: true,
};

/** What a kind needs beyond the common document, added when the kind is chosen. */
const KIND_SECTIONS = {
  tradeoff: () => ({ tradeoff: { mode: 'vs', metric: 'rms', points: 21 } }),
  mounts: () => ({
    mounts_design: {
      variables: [{
        pointer: '/engine/mounts/0/stiffness_n_per_mm/1',
        min: 20,
        max: 3000,
        tied: [1, 2, 3].map((m) => ({ pointer: `/engine/mounts/${m}/stiffness_n_per_mm/1`, scale: 1 })),
      }],
      objective: {
        frequency_windows: { windows: [{ dof: 'y', min_hz: 30, max_hz: 40 }] },
        transmitted_force: { weight: 0.01 },
      },
      solver: 'particle_swarm',
      max_iters: 30,
      swarm_size: 10,
      seed: 0,
    },
  }),
};

/** Sections the server refuses on another kind. */
const KIND_ONLY = { tradeoff: 'tradeoff', mounts_design: 'mounts' };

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
  /** The pointer of the field last edited: a rule between fields is marked there. */
  edited: null,
  /** The element last edited: of a field shown twice, the one marked. */
  editedEl: null,
  /** The window's width when the plots shown were drawn. */
  drawnWidth: window.innerWidth,
  /** The cursor of the next page of the job list, and the search it belongs to. */
  nextCursor: null,
  query: '',
  /** Jobs ticked for comparison, oldest tick first. */
  ticked: [],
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
  keys.slice(0, -1).forEach((key, i) => {
    // A missing list (a speed range, six frequencies) is made a list, not an object.
    if (node[key] === null || typeof node[key] !== 'object') node[key] = /^\d+$/.test(keys[i + 1]) ? [] : {};
    node = node[key];
  });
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
const ORDER = ['name', 'kind', 'balance', 'tradeoff', 'mounts_design', 'speeds', 'analysis', 'sample_rate_hz', 'max_points', 'traces', 'trace_extrema', 'counterweights', 'mechanism', 'engine'];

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
    case 'int-list':
      return el.value.split(/[\s,;]+/).filter((t) => t !== '').map(Number);
    case 'text':
      if (el.value.trim() === '' && 'optional' in el.dataset) return undefined;
      return el.value;
    default:
      if (el.value === '' && 'optional' in el.dataset) return undefined;
      return el.value;
  }
}

function showField(el, value) {
  switch (el.dataset.kind) {
    case 'boolean':
      // An absent member shows dcr's default for it (`data-default="true"` where that is on).
      el.checked = value === undefined ? el.dataset.default === 'true' : value === true;
      break;
    case 'toggle':
      el.checked = value !== false && state.doc.analysis !== false;
      break;
    case 'int-list':
      el.value = Array.isArray(value) ? value.join(', ') : '';
      break;
    default:
      el.value = value === undefined || value === null ? '' : String(value);
  }
}

function renderForm() {
  renderCounterweights();
  renderMounts();
  renderVariables();
  renderTerms();
  for (const el of form.querySelectorAll('[data-pointer]')) {
    if (el === document.activeElement) continue;
    showField(el, getAt(state.doc, el.dataset.pointer));
  }
  showKind();
}

/** Groups that belong to one kind are shown only for it; balancing settings are off
 *  for an analyze job, which uses the given masses. */
function showKind() {
  const kind = state.doc.kind || 'balance';
  for (const group of form.querySelectorAll('[data-for-kind]')) group.hidden = group.dataset.forKind !== kind;
  $('balance-group').disabled = kind === 'analyze' || kind === 'mounts';
}

/** Switching kind adds the section the new kind needs and drops those only another uses. */
function setKind(kind) {
  for (const [section, owner] of Object.entries(KIND_ONLY)) {
    if (owner !== kind) delete state.doc[section];
  }
  const add = KIND_SECTIONS[kind];
  if (add) {
    for (const [key, value] of Object.entries(add())) {
      if (state.doc[key] === undefined) state.doc[key] = value;
    }
  }
  state.doc.kind = kind;
  state.doc = ordered(state.doc, ORDER);
}

function input(pointer, kind, label, value, options = {}) {
  let el;
  if (options.options) {
    el = document.createElement('select');
    for (const option of options.options) {
      const [value, text] = Array.isArray(option) ? option : [option, option];
      el.add(new Option(String(text), String(value)));
    }
  } else {
    el = document.createElement('input');
    el.type = kind === 'text' || kind === 'int-list' ? 'text' : 'number';
    if (kind === 'number') el.step = 'any';
    if (kind === 'integer') el.step = '1';
    if (options.min !== undefined) el.min = String(options.min);
    if (options.max !== undefined) el.max = String(options.max);
    if (options.placeholder) el.placeholder = options.placeholder;
  }
  // Open ends of a range (a frequency above 0, a margin below 100 %).
  if (options.above !== undefined) el.dataset.above = String(options.above);
  if (options.below !== undefined) el.dataset.below = String(options.below);
  el.dataset.pointer = pointer;
  el.dataset.kind = kind;
  if (options.optional) el.dataset.optional = '';
  el.setAttribute('aria-label', label);
  showField(el, value);
  return el;
}

function removeButton(label, onClick) {
  const remove = document.createElement('button');
  remove.type = 'button';
  remove.className = 'link';
  remove.textContent = 'Remove';
  remove.setAttribute('aria-label', label);
  remove.addEventListener('click', onClick);
  return remove;
}

function renderCounterweights() {
  const weights = Array.isArray(state.doc.counterweights) ? state.doc.counterweights : [];
  $('cw-rows').replaceChildren(...weights.map((cw, i) => {
    const tr = document.createElement('tr');
    for (const field of CW_FIELDS) {
      const td = document.createElement('td');
      td.append(input(`/counterweights/${i}/${field.key}`, field.kind, `counterweight ${i + 1} ${field.label}`,
        cw ? cw[field.key] : undefined, { ...field, placeholder: field.optional ? '= initial' : undefined }));
      tr.append(td);
    }
    const td = document.createElement('td');
    td.append(removeButton(`remove counterweight ${i + 1}`, () => {
      state.doc.counterweights.splice(i, 1);
      writeJson();
      renderForm();
    }));
    tr.append(td);
    return tr;
  }));
}

function renderMounts() {
  const engine = state.doc.engine;
  const mounts = engine && Array.isArray(engine.mounts) ? engine.mounts : [];
  $('mount-rows').replaceChildren(...mounts.map((m, i) => {
    const tr = document.createElement('tr');
    const th = document.createElement('th');
    th.scope = 'row';
    th.textContent = String(i + 1);
    tr.append(th);
    for (const [field, label, axis, min] of MOUNT_FIELDS) {
      const td = document.createElement('td');
      const value = m && Array.isArray(m[field]) ? m[field][axis] : undefined;
      td.append(input(`/engine/mounts/${i}/${field}/${axis}`, 'number', `mount ${i + 1} ${label}`, value, { min }));
      tr.append(td);
    }
    return tr;
  }));
}

/** The mount fields a design variable may vary (the server's pointer pattern:
 *  `/engine/mounts/{i}/{field}/{0..2}`), named as the mount table names them, with their
 *  unit and the range the server admits. */
const VARIABLE_FIELDS = [
  { field: 'stiffness_n_per_mm', name: 'stiffness', axes: ['kx', 'ky', 'kz'], unit: 'N/mm', min: 0, max: 1e12 },
  { field: 'position_mm', name: 'position', axes: ['x', 'y', 'z'], unit: 'mm', min: -1e6, max: 1e6 },
  { field: 'damping_n_s_per_mm', name: 'damping', axes: ['cx', 'cy', 'cz'], unit: 'N·s/mm', min: 0, max: 1e12 },
  { field: 'orientation_deg', name: 'orientation', axes: ['rx', 'ry', 'rz'], unit: '°' },
];
const VARIABLES = '/mounts_design/variables';
/** Design variables of a job, and ties of one variable, at most; a tie's scale, at most
 *  this far from zero. */
const MAX_VARIABLES = 64;
const MAX_TIES = 64;
const TIE_SCALE = 1e6;
const FIELD_POINTER = /^\/engine\/mounts\/(0|[1-9][0-9]{0,5})\/(position_mm|stiffness_n_per_mm|damping_n_s_per_mm|orientation_deg)\/([012])$/;

function mountCount() {
  const engine = state.doc.engine;
  return engine && Array.isArray(engine.mounts) ? engine.mounts.length : 0;
}

/** The mount field a pointer addresses ({mount, kind, axis}), or null when the server
 *  would refuse it (not of the pattern, or a mount this engine does not have). */
function mountField(pointer) {
  const m = typeof pointer === 'string' ? FIELD_POINTER.exec(pointer) : null;
  if (!m || Number(m[1]) >= mountCount()) return null;
  return { mount: Number(m[1]), kind: VARIABLE_FIELDS.find((k) => k.field === m[2]), axis: Number(m[3]) };
}

function fieldPointer(f) {
  return `/engine/mounts/${f.mount}/${f.kind.field}/${f.axis}`;
}

/** A field as the page names it: “mount 1 ky (N/mm)”. */
function fieldText(f) {
  return `mount ${f.mount + 1} ${f.kind.axes[f.axis]} (${f.kind.unit})`;
}

/** A value with its unit: “1900 N/mm”, “15°”. */
function withUnit(value, kind) {
  return kind.unit === '°' ? `${fmt(value)}°` : `${fmt(value)} ${kind.unit}`;
}

/** The document's value of a field, the initial value of a variable on it (an absent
 *  orientation is 0, as the server reads it). */
function documentValue(f) {
  const value = getAt(state.doc, fieldPointer(f));
  return value === undefined && f.kind.field === 'orientation_deg' ? 0 : value;
}

/** Every field the variables and their ties set. */
function usedPointers(vars) {
  const used = new Set();
  for (const v of vars) {
    if (typeof pick(v, 'pointer') === 'string') used.add(v.pointer);
    for (const tie of Array.isArray(pick(v, 'tied')) ? v.tied : []) if (typeof pick(tie, 'pointer') === 'string') used.add(tie.pointer);
  }
  return used;
}

/** Every field of this engine's mounts of the given kinds, mount by mount. */
function allFields(kinds = VARIABLE_FIELDS) {
  const out = [];
  for (let mount = 0; mount < mountCount(); mount++) {
    for (const kind of kinds) kind.axes.forEach((_, axis) => out.push({ mount, kind, axis }));
  }
  return out;
}

/** Round to three significant digits. */
function round3(x) {
  return x === 0 ? 0 : Number(x.toPrecision(3));
}

/** A new variable: the first field nothing sets yet (stiffnesses first), its bounds
 *  around the document's value (half to twice a stiffness or damping, ±100 mm, ±15°). */
function freshVariable(vars) {
  const used = usedPointers(vars);
  const kinds = VARIABLE_FIELDS;
  const f = kinds.map((k) => allFields([k])).flat().find((g) => !used.has(fieldPointer(g)));
  if (!f) return null;
  const value = documentValue(f);
  const v = typeof value === 'number' && Number.isFinite(value) ? value : 0;
  let min;
  let max;
  if (f.kind.field === 'position_mm') [min, max] = [v - 100, v + 100];
  else if (f.kind.field === 'orientation_deg') [min, max] = [v - 15, v + 15];
  else [min, max] = v > 0 ? [Math.min(v, round3(v / 2)), Math.max(v, round3(v * 2))] : [0, 1000];
  if (f.kind.min !== undefined) [min, max] = [Math.max(min, f.kind.min), Math.min(max, f.kind.max)];
  return { pointer: fieldPointer(f), min, max };
}

/** A new tie of variable `i`: the same component of the next mount nothing sets yet (then
 *  any free field of the same kind), at scale 1, or −1 for a position of the opposite
 *  sign (a mirrored mount). */
function freshTie(vars, i) {
  const own = mountField(pick(vars[i], 'pointer'));
  if (!own) return null;
  const used = usedPointers(vars);
  const n = mountCount();
  const same = [];
  for (let k = 1; k < n; k++) same.push({ ...own, mount: (own.mount + k) % n });
  const f = [...same, ...allFields([own.kind])].find((g) => !used.has(fieldPointer(g)));
  if (!f) return null;
  let scale = 1;
  if (own.kind.field === 'position_mm') {
    const a = documentValue(own);
    const b = documentValue(f);
    if (typeof a === 'number' && typeof b === 'number' && a * b < 0) scale = -1;
  }
  return { pointer: fieldPointer(f), scale };
}

/** A select of the fields a pointer may name (of the given kinds), the current value kept
 *  as an option when it is none of them, so the form shows what the document says. */
function pointerSelect(pointer, label, current, kinds) {
  const el = document.createElement('select');
  el.dataset.pointer = pointer;
  el.dataset.kind = 'enum';
  el.setAttribute('aria-label', label);
  const listed = allFields(kinds);
  if (!listed.some((f) => fieldPointer(f) === current)) {
    const f = mountField(current);
    let text = '— choose a field —';
    if (f) text = `${fieldText(f)}: another kind of field`;
    else if (typeof current === 'string' && current !== '') text = `${current} (not a field of these mounts)`;
    el.add(new Option(text, typeof current === 'string' ? current : ''));
  }
  for (let mount = 0; mount < mountCount(); mount++) {
    const group = document.createElement('optgroup');
    group.label = `Mount ${mount + 1}`;
    for (const f of listed.filter((g) => g.mount === mount)) group.append(new Option(fieldText(f), fieldPointer(f)));
    el.append(group);
  }
  showField(el, current);
  return el;
}

/** A row per design variable: its field, min, initial value (the mount's own, edited here
 *  or in the mount table), max and the fields tied to it. */
function renderVariables() {
  const design = state.doc.mounts_design;
  const vars = design && Array.isArray(design.variables) ? design.variables : [];
  $('var-rows').replaceChildren(...vars.map((v, i) => {
    const at = `${VARIABLES}/${i}`;
    const own = mountField(pick(v, 'pointer'));
    const unit = own ? ` (${own.kind.unit})` : '';
    const range = own && own.kind.min !== undefined ? { min: own.kind.min, max: own.kind.max } : {};
    const tr = document.createElement('tr');
    tr.dataset.variable = String(i);
    const cell = (...children) => {
      const td = document.createElement('td');
      td.append(...children);
      tr.append(td);
      return td;
    };
    cell(pointerSelect(`${at}/pointer`, `design variable ${i + 1} field`, pick(v, 'pointer'), VARIABLE_FIELDS));
    cell(input(`${at}/min`, 'number', `design variable ${i + 1} min${unit}`, pick(v, 'min'), range));
    if (own) {
      cell(input(fieldPointer(own), 'number', `design variable ${i + 1} initial${unit}, the value of ${fieldText(own)}`,
        getAt(state.doc, fieldPointer(own)), { ...range, placeholder: own.kind.field === 'orientation_deg' ? '0' : undefined }));
    } else {
      const none = document.createElement('span');
      none.className = 'hint';
      none.textContent = '—';
      cell(none);
    }
    cell(input(`${at}/max`, 'number', `design variable ${i + 1} max${unit}`, pick(v, 'max'), range));
    cell(tiesEditor(vars, i, own));
    const td = cell();
    if (vars.length > 1) {
      td.append(removeButton(`remove design variable ${i + 1}`, () => {
        vars.splice(i, 1);
        writeJson();
        renderForm();
      }));
    }
    return tr;
  }));
  $('var-add').disabled = !design || vars.length >= MAX_VARIABLES || !freshVariable(vars);
}

/** The fields tied to variable `i`: each a field of the variable's kind and a scale (the
 *  tied field is the variable's value times it), with Add and Remove. */
function tiesEditor(vars, i, own) {
  const v = vars[i];
  const at = `${VARIABLES}/${i}/tied`;
  const ties = Array.isArray(pick(v, 'tied')) ? v.tied : [];
  const box = document.createElement('div');
  box.className = 'ties';
  ties.forEach((tie, t) => {
    const row = document.createElement('div');
    row.className = 'tie';
    const name = `design variable ${i + 1} tie ${t + 1}`;
    const field = document.createElement('label');
    field.append(pointerSelect(`${at}/${t}/pointer`, `${name} field`, pick(tie, 'pointer'), own ? [own.kind] : VARIABLE_FIELDS));
    const scale = labelled('×', input(`${at}/${t}/scale`, 'number', `${name} scale`, pick(tie, 'scale'),
      { min: -TIE_SCALE, max: TIE_SCALE, optional: true, placeholder: '1' }));
    scale.className = 'scale';
    const untie = removeButton(`remove tie ${t + 1} of design variable ${i + 1}`, () => {
      ties.splice(t, 1);
      if (ties.length === 0) delete v.tied;
      writeJson();
      renderForm();
    });
    untie.textContent = 'Untie';
    row.append(field, scale, untie);
    box.append(row);
  });
  const add = document.createElement('button');
  add.type = 'button';
  add.className = 'secondary small';
  add.textContent = 'Add tied field';
  add.setAttribute('aria-label', `add a field tied to design variable ${i + 1}`);
  add.disabled = ties.length >= MAX_TIES || !freshTie(vars, i);
  add.addEventListener('click', () => {
    const fresh = freshTie(vars, i);
    if (!fresh) return;
    if (Array.isArray(v.tied)) v.tied.push(fresh);
    else v.tied = [fresh];
    writeJson();
    renderForm();
  });
  box.append(add);
  return box;
}

/** The six degrees of freedom of the block, as the job document names them. */
const DOFS = ['x', 'y', 'z', 'rx', 'ry', 'rz'];
/** Gravity in the engine frame when a static-deflection term gives none (m/s², −y). */
const DEFAULT_GRAVITY = [0, -9.81, 0];
const OBJECTIVE = '/mounts_design/objective';

/** The objective's terms as the form shows them: what each means, the settings a newly
 *  ticked one starts from (the server has defaults only for the weight, 1, the
 *  transmitted-force speed, the CS speed, and gravity) and its fields. */
const TERMS = [
  {
    key: 'decoupling',
    label: 'Decoupling',
    hint: 'The mode with the largest share of a DOF’s kinetic energy keeps at least the target share of it.',
    start: () => ({ targets: [{ dof: 'y', min_energy_pct: 80 }] }),
    fields: (at, t) => [rowsTable({
      at: `${at}/targets`, items: t.targets, noun: 'decoupling target', add: 'Add target', max: 6,
      columns: [
        { key: 'dof', head: 'DOF', label: 'DOF', kind: 'enum', options: DOFS },
        { key: 'min_energy_pct', head: 'Min energy share (%)', label: 'min energy share (%)', kind: 'number', min: 0, max: 100 },
      ],
      fresh: (items) => ({ dof: DOFS.find((d) => !items.some((x) => x && x.dof === d)) || 'x', min_energy_pct: 80 }),
    })],
  },
  {
    key: 'frequency_windows',
    label: 'Frequency windows',
    hint: 'A mode’s frequency stays between min and max. Name the mode by a DOF (the mode with the largest energy share in it) or by its rank in ascending frequency, one of the two.',
    start: () => ({ windows: [{ dof: 'y', min_hz: 30, max_hz: 40 }] }),
    fields: (at, t) => [rowsTable({
      at: `${at}/windows`, items: t.windows, noun: 'frequency window', add: 'Add window', max: 64,
      columns: [
        { key: 'dof', head: 'Mode of DOF', label: 'mode of DOF', kind: 'enum', options: [['', '—'], ...DOFS], optional: true },
        { key: 'mode', head: 'or mode no. (1–6)', label: 'mode number', kind: 'integer', min: 1, max: 6, optional: true },
        { key: 'min_hz', head: 'Min (Hz)', label: 'min (Hz)', kind: 'number', above: 0 },
        { key: 'max_hz', head: 'Max (Hz)', label: 'max (Hz)', kind: 'number', above: 0 },
      ],
      fresh: (items) => {
        const last = items[items.length - 1];
        return last && typeof last === 'object' ? structuredClone(last) : { dof: 'z', min_hz: 10, max_hz: 20 };
      },
    })],
  },
  {
    key: 'order_margin',
    label: 'Order margin',
    hint: 'No mode within ±margin of an excitation order k·rpm/60 for a crank speed in the range.',
    start: () => ({ orders: [1, 2], rpm_range: [1000, 3000], margin_pct: 10 }),
    fields: (at, t) => [grid(
      labelled('Orders (whole numbers, comma separated)', input(`${at}/orders`, 'int-list', 'order margin orders', t.orders, { placeholder: 'e.g. 1, 2, 4' })),
      labelled('Speed range from (rpm)', input(`${at}/rpm_range/0`, 'number', 'order margin speed range from (rpm)', pick(t.rpm_range, 0), { min: 0, max: 1e6 })),
      labelled('Speed range to (rpm)', input(`${at}/rpm_range/1`, 'number', 'order margin speed range to (rpm)', pick(t.rpm_range, 1), { min: 0, max: 1e6 })),
      labelled('Margin (%)', input(`${at}/margin_pct`, 'number', 'order margin margin (%)', t.margin_pct, { min: 0, below: 100 })),
    )],
  },
  {
    key: 'transmitted_force',
    label: 'Transmitted force',
    hint: 'The RMS force the mounts put on the ground at one crank speed, relative to the initial design’s.',
    start: () => ({}),
    fields: (at, t) => [grid(
      labelled('Crank speed (rpm)', input(`${at}/rpm`, 'number', 'transmitted force crank speed (rpm)', t.rpm, {
        above: 0, max: 1e6, optional: true, placeholder: `CS speed (${pick(pick(state.doc.speeds, 'cs'), 'rpm') ?? 'default'} rpm)`,
      })),
    )],
  },
  {
    key: 'match',
    label: 'Frequency match',
    hint: 'The six modes’ frequencies, in ascending order, match measured ones.',
    start: () => ({ frequencies_hz: [5, 7, 9, 11, 13, 15] }),
    fields: (at, t) => [grid(...[0, 1, 2, 3, 4, 5].map((r) => labelled(`Measured mode ${r + 1} (Hz)`,
      input(`${at}/frequencies_hz/${r}`, 'number', `measured frequency of mode ${r + 1} (Hz)`, pick(t.frequencies_hz, r), { above: 0, max: 1e6 }))))],
  },
  {
    key: 'static_deflection',
    label: 'Static deflection',
    hint: 'No mount sags more than the limit under the block’s weight.',
    start: () => ({ max_mm: 5, gravity_m_s2: [...DEFAULT_GRAVITY] }),
    fields: (at, t) => [grid(
      labelled('Largest deflection (mm)', input(`${at}/max_mm`, 'number', 'largest static deflection (mm)', t.max_mm, { above: 0, max: 1e6 })),
      ...['x', 'y', 'z'].map((axis, i) => labelled(`Gravity ${axis} (m/s²)`,
        input(`${at}/gravity_m_s2/${i}`, 'number', `gravity ${axis} (m/s²)`, pick(t.gravity_m_s2, i), {
          min: -1000, max: 1000, placeholder: String(DEFAULT_GRAVITY[i]),
        }))),
    )],
  },
];

/** `value[key]` when value is an object or array, else undefined. */
function pick(value, key) {
  return value !== null && typeof value === 'object' ? value[key] : undefined;
}

function grid(...children) {
  const div = document.createElement('div');
  div.className = 'grid';
  div.append(...children);
  return div;
}

function labelled(text, el) {
  const label = document.createElement('label');
  label.append(text, el);
  return label;
}

/** A table of list rows (a term's targets or windows) with Add and Remove, as the
 *  counterweight rows have; a list keeps at least one row (untick the term to drop it). */
function rowsTable({ at, items, noun, add, max, columns, fresh }) {
  const list = Array.isArray(items) ? items : [];
  const wrap = document.createElement('div');
  wrap.className = 'table-wrap';
  const table = document.createElement('table');
  table.className = 'cw-table';
  table.dataset.rows = at;
  const head = document.createElement('tr');
  for (const c of [...columns.map((c) => c.head), null]) {
    const th = document.createElement('th');
    th.scope = 'col';
    if (c) th.textContent = c;
    else {
      const hidden = document.createElement('span');
      hidden.className = 'visually-hidden';
      hidden.textContent = 'Remove';
      th.append(hidden);
    }
    head.append(th);
  }
  const thead = document.createElement('thead');
  thead.append(head);
  const tbody = document.createElement('tbody');
  list.forEach((item, i) => {
    const tr = document.createElement('tr');
    for (const c of columns) {
      const td = document.createElement('td');
      td.append(input(`${at}/${i}/${c.key}`, c.kind, `${noun} ${i + 1} ${c.label}`, pick(item, c.key), c));
      tr.append(td);
    }
    const td = document.createElement('td');
    if (list.length > 1) {
      td.append(removeButton(`remove ${noun} ${i + 1}`, () => {
        list.splice(i, 1);
        writeJson();
        renderForm();
      }));
    }
    tr.append(td);
    tbody.append(tr);
  });
  table.append(thead, tbody);
  wrap.append(table);
  const button = document.createElement('button');
  button.type = 'button';
  button.className = 'secondary small';
  button.textContent = add;
  button.disabled = list.length >= max;
  button.addEventListener('click', () => {
    const now = getAt(state.doc, at);
    if (Array.isArray(now)) now.push(fresh(now));
    else setAt(state.doc, at, [fresh([])]);
    writeJson();
    renderForm();
  });
  return [wrap, button];
}

function objectiveOf(doc) {
  const design = doc.mounts_design;
  return design && design.objective && typeof design.objective === 'object' ? design.objective : {};
}

/** Ticks a term on (with the settings it starts from) or off. */
function setTerm(key, on) {
  if (!state.doc.mounts_design || typeof state.doc.mounts_design !== 'object') state.doc.mounts_design = {};
  const design = state.doc.mounts_design;
  const objective = objectiveOf(state.doc);
  if (on && objective[key] === undefined) objective[key] = TERMS.find((t) => t.key === key).start();
  if (!on) delete objective[key];
  design.objective = ordered(objective, TERMS.map((t) => t.key));
  writeJson();
  renderForm();
}

/** A box per term: ticked, its weight and its own settings; unticked, what it means. */
function renderTerms() {
  const objective = objectiveOf(state.doc);
  $('term-fields').replaceChildren(...TERMS.map((term) => {
    const settings = objective[term.key];
    const on = settings !== undefined;
    const box = document.createElement('fieldset');
    box.className = 'term';
    box.dataset.term = term.key;
    const legend = document.createElement('legend');
    const check = document.createElement('label');
    check.className = 'check';
    const toggle = document.createElement('input');
    toggle.type = 'checkbox';
    toggle.checked = on;
    toggle.dataset.term = term.key;
    toggle.setAttribute('aria-label', `use the term ${term.label.toLowerCase()}`);
    toggle.addEventListener('change', () => setTerm(term.key, toggle.checked));
    check.append(toggle, term.label);
    legend.append(check);
    const hint = document.createElement('p');
    hint.className = 'hint';
    hint.textContent = term.hint;
    box.append(legend, hint);
    if (!on) return box;
    const t = settings !== null && typeof settings === 'object' ? settings : {};
    const at = `${OBJECTIVE}/${term.key}`;
    const weight = labelled(`${term.label}: weight`, input(`${at}/weight`, 'number', `${term.label} weight`, t.weight,
      { min: 0, max: 1e6, optional: true, placeholder: '1 (default)' }));
    const parts = term.fields(at, t).flat();
    // The weight leads the term's first row of fields, or a row of its own above a table.
    if (parts[0] && parts[0].classList.contains('grid')) parts[0].prepend(weight);
    else parts.unshift(grid(weight));
    box.append(...parts);
    return box;
  }));
}

function onFieldInput(event) {
  const el = event.target;
  if (!el.dataset || !el.dataset.pointer) return;
  clearFieldError(el);
  state.edited = el.dataset.pointer;
  state.editedEl = el;
  if (el.dataset.kind === 'toggle') {
    setAnalysis(pointerTokens(el.dataset.pointer)[1], el.checked);
  } else if (el.dataset.pointer === '/kind') {
    setKind(el.value);
    writeJson();
    renderForm();
    return;
  } else {
    const gravity = /^(.*\/static_deflection\/gravity_m_s2)\/\d$/.exec(el.dataset.pointer);
    if (gravity && !Array.isArray(getAt(state.doc, gravity[1]))) setAt(state.doc, gravity[1], [...DEFAULT_GRAVITY]);
    const turn = /^(\/engine\/mounts\/\d+\/orientation_deg)\/\d$/.exec(el.dataset.pointer);
    if (turn && !Array.isArray(getAt(state.doc, turn[1]))) setAt(state.doc, turn[1], [0, 0, 0]);
    setAt(state.doc, el.dataset.pointer, fieldValue(el));
    oneTarget(el);
    // The same field elsewhere on the page (a mount's value is a variable's initial one).
    for (const other of form.querySelectorAll(`[data-pointer="${CSS.escape(el.dataset.pointer)}"]`)) {
      if (other === el) continue;
      showField(other, getAt(state.doc, el.dataset.pointer));
      clearFieldError(other);
    }
    // A variable's or tie's field sets its units, its initial value and the fields it may tie.
    if (/^\/mounts_design\/variables\/\d+(\/tied\/\d+)?\/pointer$/.test(el.dataset.pointer)) {
      writeJson();
      renderForm();
      const again = form.querySelector(`[data-pointer="${CSS.escape(el.dataset.pointer)}"]`);
      if (again) {
        state.editedEl = again;
        again.focus();
      }
      return;
    }
  }
  writeJson();
}

/** A frequency window names its mode by a DOF or by a rank: setting one clears the other. */
function oneTarget(el) {
  const m = /^(\/mounts_design\/objective\/frequency_windows\/windows\/\d+)\/(dof|mode)$/.exec(el.dataset.pointer);
  if (!m || fieldValue(el) === undefined) return;
  const other = `${m[1]}/${m[2] === 'dof' ? 'mode' : 'dof'}`;
  setAt(state.doc, other, undefined);
  const otherEl = form.querySelector(`[data-pointer="${CSS.escape(other)}"]`);
  if (otherEl) {
    showField(otherEl, undefined);
    clearFieldError(otherEl);
  }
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

/** Puts a document into the form and the JSON editor, with a note of where it came from. */
function loadDocument(doc, note) {
  state.doc = ordered(structuredClone(doc), ORDER);
  if (Array.isArray(state.doc.counterweights)) {
    state.doc.counterweights = state.doc.counterweights.map((cw) => ordered(cw, CW_FIELDS.map((f) => f.key)));
  }
  clearErrors();
  writeJson();
  renderForm();
  const shown = $('shown-inputs');
  shown.textContent = note || '';
  shown.hidden = !note;
}

// ---------------------------------------------------------------- validation errors

/** What a field is called on the page: its label, or its pointer. */
function fieldLabel(pointer) {
  const el = form.querySelector(`[data-pointer="${CSS.escape(pointer)}"]`);
  if (el) return el.getAttribute('aria-label') || (el.closest('label') ? el.closest('label').firstChild.textContent.trim() : pointer);
  return pointer;
}

const BOUNDS = ['min_kg', 'initial_kg', 'max_kg'];
const BOUND_NAMES = { min_kg: 'min', initial_kg: 'initial', max_kg: 'max' };

/** The counterweight bounds' rule in words, with this document's values. */
function boundsMessage(index) {
  const cw = state.doc.counterweights[index];
  const parts = BOUNDS.filter((k) => typeof cw[k] === 'number').map((k) => `${BOUND_NAMES[k]} ${fmt(cw[k])} kg`);
  return `The masses must keep min ≤ initial ≤ max; here ${parts.join(', ')}.`;
}

/** A server message in words a designer reads: operators as symbols, field names as on
 *  the page. */
function humanize(detail) {
  return detail
    .replace(/<=/g, '≤').replace(/>=/g, '≥')
    .replace(/\b(min|initial|max)_kg\b/g, (_, w) => w)
    .replace(/\b([a-z]+)_(mm|deg|rpm|hz|s|kg)\b/g, (_, w, unit) => `${w.replace(/_/g, ' ')} (${unit === 'deg' ? '°' : unit})`);
}

/** The rules between a term's fields, in words with this document's values. Each names
 *  the field to mark (the one edited, if it is one of them) and the pointer and rule the
 *  server reports it under, so a 422 of the same rule reads the same. */
function termErrors() {
  const o = objectiveOf(state.doc);
  const errors = [];
  const num = (v) => typeof v === 'number' && Number.isFinite(v);
  const mark = (candidates, fallback) => (candidates.includes(state.edited) ? state.edited : fallback);
  const windows = pick(o.frequency_windows, 'windows');
  if (Array.isArray(windows)) {
    windows.forEach((w, i) => {
      if (!w || typeof w !== 'object') return;
      const at = `${OBJECTIVE}/frequency_windows/windows/${i}`;
      if (num(w.min_hz) && num(w.max_hz) && w.max_hz <= w.min_hz) {
        errors.push({
          server: at, rule: 'interval_order', pointer: mark([`${at}/min_hz`, `${at}/max_hz`], `${at}/max_hz`),
          detail: `Frequency window ${i + 1} must keep min < max; here min ${fmt(w.min_hz)} Hz, max ${fmt(w.max_hz)} Hz.`,
        });
      }
      if ((w.dof === undefined) === (w.mode === undefined)) {
        errors.push({
          server: at, rule: 'window_target', pointer: mark([`${at}/dof`, `${at}/mode`], `${at}/dof`),
          detail: `Frequency window ${i + 1}: name its mode by a DOF or by a mode number (1–6), one of the two.`,
        });
      }
    });
  }
  const margin = o.order_margin;
  if (margin && typeof margin === 'object') {
    const at = `${OBJECTIVE}/order_margin`;
    const orders = margin.orders;
    if (!Array.isArray(orders) || orders.length < 1 || orders.length > 64 || !orders.every((k) => Number.isInteger(k) && k >= 1 && k <= 64)) {
      errors.push({
        server: `${at}/orders`, pointer: `${at}/orders`,
        detail: 'Order margin orders: one to 64 whole numbers from 1 to 64, separated by commas.',
      });
    }
    const r = margin.rpm_range;
    if (Array.isArray(r) && num(r[0]) && num(r[1]) && r[1] <= r[0]) {
      errors.push({
        server: `${at}/rpm_range`, rule: 'interval_order', pointer: mark([`${at}/rpm_range/0`, `${at}/rpm_range/1`], `${at}/rpm_range/1`),
        detail: `The order margin's speed range must keep from < to; here from ${fmt(r[0])} rpm, to ${fmt(r[1])} rpm.`,
      });
    }
  }
  const measured = pick(o.match, 'frequencies_hz');
  if (Array.isArray(measured) && measured.every(num)) {
    const first = measured.findIndex((v, i) => i > 0 && v < measured[i - 1]);
    if (first > 0) {
      const at = `${OBJECTIVE}/match/frequencies_hz`;
      errors.push({
        server: at, rule: 'ascending', pointer: mark(measured.map((_, i) => `${at}/${i}`), `${at}/${first}`),
        detail: `The measured frequencies must ascend, as the modes do; here ${measured.map(fmt).join(', ')} Hz.`,
      });
    }
  }
  const used = TERMS.filter((t) => o[t.key] !== undefined);
  if (used.length === 0) {
    errors.push({ server: OBJECTIVE, rule: 'terms_required', pointer: OBJECTIVE, detail: 'Tick at least one of the objective’s terms.' });
  } else if (used.every((t) => pick(o[t.key], 'weight') === 0)) {
    const weights = used.map((t) => `${OBJECTIVE}/${t.key}/weight`);
    errors.push({
      server: OBJECTIVE, rule: 'weights_not_both_zero', pointer: mark(weights, weights[0]),
      detail: 'The terms’ weights must not all be zero: the objective would be constant.',
    });
  }
  return errors;
}

/** A server error of a rule between a term's fields, as the page words it (null when it
 *  is none of those). */
function termError(e) {
  if (!(e.pointer || '').startsWith(OBJECTIVE)) return null;
  const order = /^(.*\/order_margin\/orders)\/\d+$/.exec(e.pointer);
  const at = order ? order[1] : e.pointer;
  return termErrors().find((l) => l.server === at && (l.rule === undefined || l.rule === e.rule)) || null;
}

/** The rules of the design variables, as the server checks them, in words with this
 *  document's values: a field of this engine's mounts, set by one variable or tie only,
 *  min ≤ initial ≤ max within the field's range, a tie of the variable's kind whose scaled
 *  range stays in that range, and the counts. Each names the field to mark (the one
 *  edited, if it is one of them) and the pointer and rule the server reports it under. */
function variableErrors() {
  const design = state.doc.mounts_design;
  if (!design || typeof design !== 'object') return [];
  const vars = design.variables;
  const errors = [];
  const num = (x) => typeof x === 'number' && Number.isFinite(x);
  const mark = (candidates, fallback) => (candidates.includes(state.edited) ? state.edited : fallback);
  if (!Array.isArray(vars) || vars.length < 1 || vars.length > MAX_VARIABLES) {
    errors.push({
      server: VARIABLES, pointer: VARIABLES,
      detail: `A mount design varies 1 to ${MAX_VARIABLES} design variables; here ${Array.isArray(vars) ? vars.length : 'none'}. Use Add variable.`,
    });
    if (!Array.isArray(vars)) return errors;
  }
  const n = mountCount();
  const own = vars.map((v) => mountField(pick(v, 'pointer')));
  const notAField = (at, what, p) => ({
    server: at, rule: 'design_pointer', pointer: at,
    detail: `${what}: ${typeof p === 'string' && p !== '' ? `“${p}”` : 'no field chosen'} is not a field of this engine's ${n} mounts; choose a mount's position, stiffness, damping or orientation.`,
  });
  /** Fields set so far, and by what, in the server's order. */
  const seen = [];
  const by = (s) => (s.t === undefined ? `design variable ${s.i + 1}` : `tie ${s.t + 1} of design variable ${s.i + 1}`);
  vars.forEach((v, i) => {
    const at = `${VARIABLES}/${i}`;
    const name = `Design variable ${i + 1}`;
    const f = own[i];
    const p = pick(v, 'pointer');
    if (!f) {
      errors.push(notAField(`${at}/pointer`, name, p));
      return;
    }
    const first = seen.find((s) => s.pointer === p);
    if (first) {
      errors.push({
        server: `${at}/pointer`, rule: 'duplicate_pointer', pointer: mark([`${at}/pointer`, first.at], `${at}/pointer`),
        detail: `${name}: ${fieldText(f)} is already set by ${by(first)}; a field takes one value.`,
      });
    }
    seen.push({ pointer: p, i, at: `${at}/pointer` });
    const k = f.kind;
    const inRange = (x) => num(x) && (k.min === undefined || (x >= k.min && x <= k.max));
    for (const key of ['min', 'max']) {
      if (num(v[key]) && !inRange(v[key])) {
        errors.push({
          server: `${at}/${key}`, rule: 'design_range', pointer: `${at}/${key}`,
          detail: `${name}: the bounds of a ${k.name} must lie from ${withUnit(k.min, k)} to ${withUnit(k.max, k)}; here ${key} ${withUnit(v[key], k)}.`,
        });
      }
    }
    const initial = documentValue(f);
    const initialAt = fieldPointer(f);
    if (inRange(v.min) && inRange(v.max) && num(initial) && !(v.min <= initial && initial <= v.max)) {
      errors.push({
        server: at, rule: 'bounds_order',
        pointer: mark([`${at}/min`, initialAt, `${at}/max`], v.min > v.max || initial < v.min ? `${at}/min` : `${at}/max`),
        detail: `${name} must keep min ≤ initial ≤ max; here min ${withUnit(v.min, k)}, initial ${withUnit(initial, k)} (the value of ${fieldText(f)}), max ${withUnit(v.max, k)}.`,
      });
    }
    const ties = Array.isArray(v.tied) ? v.tied : [];
    if (ties.length > MAX_TIES) {
      errors.push({ server: `${at}/tied`, pointer: `${at}/tied`, detail: `${name}: at most ${MAX_TIES} tied fields; here ${ties.length}.` });
    }
    ties.forEach((tie, t) => {
      const tat = `${at}/tied/${t}`;
      const tname = `Tie ${t + 1} of design variable ${i + 1}`;
      const q = pick(tie, 'pointer');
      const g = mountField(q);
      if (!g) {
        errors.push(notAField(`${tat}/pointer`, tname, q));
        return;
      }
      if (q === p) {
        errors.push({
          server: `${tat}/pointer`, rule: 'tie_to_self', pointer: `${tat}/pointer`,
          detail: `${tname} names the variable's own field (${fieldText(f)}); tie another field.`,
        });
        return;
      }
      const j = vars.findIndex((w, x) => own[x] && w.pointer === q);
      if (j >= 0) {
        errors.push({
          server: `${tat}/pointer`, rule: 'duplicate_pointer', also: 'tie_cycle',
          pointer: mark([`${tat}/pointer`, `${VARIABLES}/${j}/pointer`], `${tat}/pointer`),
          detail: `${tname}: ${fieldText(g)} is design variable ${j + 1}'s own field; a field takes one value, so vary it or tie it, not both.`,
        });
        return;
      }
      const before = seen.find((s) => s.pointer === q);
      if (before) {
        errors.push({
          server: `${tat}/pointer`, rule: 'duplicate_pointer', pointer: mark([`${tat}/pointer`, before.at], `${tat}/pointer`),
          detail: `${tname}: ${fieldText(g)} is already set by ${by(before)}; a field takes one value.`,
        });
        return;
      }
      seen.push({ pointer: q, i, t, at: `${tat}/pointer` });
      if (g.kind !== k) {
        errors.push({
          server: `${tat}/pointer`, rule: 'tie_units', pointer: `${tat}/pointer`,
          detail: `${tname}: ${fieldText(g)} is a ${g.kind.name}, the variable a ${k.name}; a tie joins fields of one kind and unit.`,
        });
        return;
      }
      const scale = pick(tie, 'scale') === undefined ? 1 : tie.scale;
      if (k.min !== undefined && inRange(v.min) && inRange(v.max) && num(scale) && Math.abs(scale) <= TIE_SCALE) {
        const lo = Math.min(v.min * scale, v.max * scale);
        const hi = Math.max(v.min * scale, v.max * scale);
        if (lo < k.min || hi > k.max) {
          errors.push({
            server: `${tat}/scale`, rule: 'design_range', pointer: `${tat}/scale`,
            detail: `${tname}: at scale ${fmt(scale)} ${fieldText(g)} would range from ${withUnit(lo, k)} to ${withUnit(hi, k)}; a ${k.name} must lie from ${withUnit(k.min, k)} to ${withUnit(k.max, k)}.`,
          });
        }
      }
    });
  });
  return errors;
}

/** A server error of a design variable's rule, as the page words it (null when it is
 *  none of those). */
function variableError(e) {
  if (!(e.pointer || '').startsWith(VARIABLES)) return null;
  return variableErrors().find((l) => l.server === e.pointer
    && (l.rule === undefined || l.rule === e.rule || l.also === e.rule)) || null;
}

/** Errors of one rule between the bounds of a counterweight become one, on the field
 *  the user edited (or the first one named), worded with the values. */
function regroup(errors) {
  const out = [];
  const seen = new Set();
  for (const e of errors) {
    const m = /^\/counterweights\/(\d+)\/(min_kg|initial_kg|max_kg)$/.exec(e.pointer || '');
    if (m && e.rule === 'bounds_order' && state.doc.counterweights && state.doc.counterweights[m[1]]) {
      if (seen.has(m[1])) continue;
      seen.add(m[1]);
      const edited = new RegExp(`^/counterweights/${m[1]}/(min_kg|initial_kg|max_kg)$`).test(state.edited || '');
      out.push({ pointer: edited ? state.edited : e.pointer, detail: boundsMessage(Number(m[1])), rule: e.rule });
      continue;
    }
    const term = termError(e) || variableError(e);
    if (term) {
      if (seen.has(term.pointer)) continue;
      seen.add(term.pointer);
      out.push({ pointer: term.pointer, detail: term.detail, rule: e.rule });
      continue;
    }
    out.push({ ...e, detail: humanize(e.detail || '') });
  }
  return out;
}

/** The checks the page can make before submitting: numbers where numbers go, at or above
 *  their minimum, and each counterweight's min ≤ initial ≤ max. */
function localErrors() {
  const errors = [];
  for (const el of form.querySelectorAll('input[data-pointer]')) {
    if (el.closest('fieldset[hidden], fieldset:disabled')) continue;
    const kind = el.dataset.kind;
    if (kind !== 'number' && kind !== 'integer') continue;
    // A mount field shown twice (in its mount's row and as a variable's initial value)
    // is checked once.
    if (errors.some((e) => e.pointer === el.dataset.pointer)) continue;
    const text = el.value.trim();
    const label = fieldLabel(el.dataset.pointer);
    if (text === '') {
      if (!('optional' in el.dataset) && getAt(state.doc, el.dataset.pointer) !== undefined) errors.push({ pointer: el.dataset.pointer, detail: `${label}: a number is required.` });
      continue;
    }
    const v = Number(text);
    if (!Number.isFinite(v)) errors.push({ pointer: el.dataset.pointer, detail: `${label}: not a number.` });
    else if (kind === 'integer' && !Number.isInteger(v)) errors.push({ pointer: el.dataset.pointer, detail: `${label}: a whole number is required.` });
    else if (el.min !== '' && v < Number(el.min)) errors.push({ pointer: el.dataset.pointer, detail: `${label}: at least ${el.min}.` });
    else if (el.max !== '' && v > Number(el.max)) errors.push({ pointer: el.dataset.pointer, detail: `${label}: at most ${el.max}.` });
    else if (el.dataset.above !== undefined && v <= Number(el.dataset.above)) errors.push({ pointer: el.dataset.pointer, detail: `${label}: more than ${el.dataset.above}.` });
    else if (el.dataset.below !== undefined && v >= Number(el.dataset.below)) errors.push({ pointer: el.dataset.pointer, detail: `${label}: less than ${el.dataset.below}.` });
  }
  if (!$('mounts-group').hidden) {
    for (const e of [...variableErrors(), ...termErrors()]) if (!errors.some((x) => x.pointer === e.pointer)) errors.push(e);
  }
  const weights = Array.isArray(state.doc.counterweights) ? state.doc.counterweights : [];
  weights.forEach((cw, i) => {
    if (!cw) return;
    const values = BOUNDS.map((k) => cw[k]);
    const ordered = values.filter((v) => typeof v === 'number');
    if (ordered.every((v, j) => j === 0 || ordered[j - 1] <= v)) return;
    const mine = new RegExp(`^/counterweights/${i}/(min_kg|initial_kg|max_kg)$`);
    const pointer = mine.test(state.edited || '') ? state.edited : `/counterweights/${i}/${cw.min_kg > cw.max_kg ? 'min_kg' : 'initial_kg'}`;
    if (!errors.some((e) => e.pointer === pointer)) errors.push({ pointer, detail: boundsMessage(i) });
  });
  return errors;
}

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
    // A mount field a variable varies is shown twice: mark the one edited.
    const shown = [...form.querySelectorAll(`[data-pointer="${CSS.escape(pointer)}"]`)].filter((x) => !x.closest('fieldset[hidden]'));
    const el = shown.includes(state.editedEl) ? state.editedEl : shown[0];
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
  if (event) event.preventDefault();
  clearErrors();
  const text = jsonBox.value;
  try {
    JSON.parse(text);
  } catch (e) {
    listError('JSON', e.message);
    return;
  }
  const local = localErrors();
  if (local.length) {
    $('submit-note').textContent = 'Not submitted: see the marked fields.';
    showFieldErrors(local);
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
    $('shown-inputs').hidden = true;
    setUrl({ job: record.id });
    follow(record);
    refreshJobs();
  } catch (e) {
    $('submit-note').textContent = '';
    if (e instanceof ApiError && e.status === 422 && Array.isArray(e.problem.errors)) {
      $('submit-note').textContent = 'The server rejected the job: see the marked fields.';
      showFieldErrors(regroup(e.problem.errors));
    } else {
      bannerFor(e, 'Submitting the job');
    }
  } finally {
    button.disabled = false;
  }
}

function duration(seconds) {
  if (seconds < 60) return `${Math.max(1, Math.round(seconds))} s`;
  if (seconds < 3600) return `${Math.floor(seconds / 60)} min ${Math.round(seconds % 60)} s`;
  return `${Math.floor(seconds / 3600)} h ${Math.round((seconds % 3600) / 60)} min`;
}

/** Time left from the fraction done and the time spent so far (the budget's pace). */
function timeLeft(record) {
  const p = record.progress || {};
  if (record.status !== 'running' || !record.started_at || !(p.fraction > 0.005) || p.fraction >= 1) return null;
  const spent = (Date.now() - Date.parse(record.started_at)) / 1000;
  if (!(spent > 1)) return null;
  return (spent * (1 - p.fraction)) / p.fraction;
}

function fmtProgress(record) {
  const p = record.progress || {};
  const parts = [`phase ${p.phase || record.status}`];
  if (p.max_iters) parts.push(`iteration ${p.iteration} of at most ${p.max_iters}`);
  if (p.evaluations) parts.push(`${p.evaluations} evaluations`);
  if (p.best_objective !== null && p.best_objective !== undefined) parts.push(`best objective ${fmt(p.best_objective)}`);
  const left = timeLeft(record);
  if (left !== null) parts.push(`about ${duration(left)} left at most`);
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
  $('run-id').textContent = record.name ? `${record.name} · ${record.id}` : record.id;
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

/** Result-view actions: from a balance result to its front, from a front point to an
 *  analyze job of that design. */
const VIEW_ACTIONS = {
  onTradeoff() {
    setKind('tradeoff');
    loadDocument(state.doc, 'The trade-off view of this design: submit to compute its force–moment front.');
    $('submit').scrollIntoView({ block: 'center' });
    $('submit').focus();
  },
  onAnalyzePoint(point) {
    designOf(point);
    submit();
  },
  onEditPoint(point) {
    designOf(point);
    $('submit').scrollIntoView({ block: 'center' });
  },
};

/** The shown document turned into an analyze job of a front point's design. */
function designOf(point) {
  setKind('analyze');
  const byName = new Map(point.counterweights.map((c) => [c.name, c]));
  for (const cw of state.doc.counterweights || []) {
    const p = byName.get(cw.name);
    if (!p) continue;
    cw.mass_kg = p.mass_kg;
    cw.radius_mm = p.radius_mm;
    cw.angle_deg = p.angle_deg;
    delete cw.radius_min_mm;
    delete cw.radius_max_mm;
    delete cw.angle_min_deg;
    delete cw.angle_max_deg;
    // The bounds must still hold the mass the front chose.
    if (typeof cw.min_kg === 'number' && cw.min_kg > p.mass_kg) cw.min_kg = p.mass_kg;
    if (typeof cw.max_kg === 'number' && cw.max_kg < p.mass_kg) cw.max_kg = p.mass_kg;
    if (typeof cw.initial_kg === 'number') cw.initial_kg = Math.min(Math.max(cw.initial_kg, cw.min_kg), cw.max_kg);
  }
  loadDocument(state.doc, `An analyze job of the front point's design (F̄ ${fmt(point.force_n)} N, T̄ ${fmt(point.moment_n_mm)} N·mm).`);
}

async function finished(record) {
  refreshJobs();
  if (record.status !== 'succeeded' || record.id !== state.shownId) return;
  try {
    const result = await callJson(jobPath(record.id, '/result'));
    if (record.id !== state.shownId) return;
    renderResult(record.id, result);
    await drawPlots(record.id);
  } catch (e) {
    bannerFor(e, 'Fetching the result');
  }
}

/** Draws a job's plots at the width the window has now, and remembers it: a window
 *  resized before the plots were drawn redraws them when it differs from that width. */
function drawPlots(id) {
  state.drawnWidth = window.innerWidth;
  return renderPlots(id);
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

// ---------------------------------------------------------------- the URL

/** `?job=ID` names the job shown, `?compare=A,B` the two compared: a reload or a shared
 *  link shows the same. */
function setUrl(params) {
  const url = new URL(window.location.href);
  url.search = '';
  for (const [k, v] of Object.entries(params)) if (v) url.searchParams.set(k, v);
  if (url.href !== window.location.href) history.pushState(params, '', url);
}

async function fromUrl() {
  const params = new URL(window.location.href).searchParams;
  const compare = params.get('compare');
  if (compare && compare.split(',').length === 2) {
    await showCompare(compare.split(','));
  }
  const job = params.get('job');
  if (job) await showJob(job, { push: false });
}

/** Shows a stored job: its own inputs in the editor, its progress and its result. */
async function showJob(id, { push = true } = {}) {
  let record;
  let doc;
  try {
    [record, doc] = await Promise.all([callJson(jobPath(id)), callJson(jobPath(id, '/document'))]);
  } catch (e) {
    bannerFor(e, `Showing job ${id.slice(0, 8)}`);
    return;
  }
  if (push) setUrl({ job: id });
  const when = new Date(record.created_at).toLocaleString();
  loadDocument(doc, `The inputs of job ${record.name ? `“${record.name}” ` : ''}${id.slice(0, 8)}, submitted ${when}: edit and submit to run a variant.`);
  follow(record);
  refreshJobs();
}

// ---------------------------------------------------------------- recent jobs

function jobItem(job) {
  const li = document.createElement('li');
  li.dataset.id = job.id;
  const show = document.createElement('button');
  show.type = 'button';
  show.className = 'job';
  show.setAttribute('aria-label', `show job ${job.name || job.id}, ${job.kind}, ${job.status}`);
  const id = document.createElement('code');
  id.textContent = job.id.slice(0, 8);
  const badge = document.createElement('span');
  badge.className = 'status';
  badge.dataset.status = job.status;
  badge.textContent = job.status;
  const when = document.createElement('span');
  when.className = 'hint when';
  when.textContent = `${job.kind} · ${new Date(job.created_at).toLocaleString(undefined, { dateStyle: 'medium', timeStyle: 'short' })}`;
  show.append(id, badge, when);
  if (job.name) {
    const name = document.createElement('span');
    name.className = 'name';
    name.textContent = job.name;
    show.prepend(name);
  }
  show.addEventListener('click', () => showJob(job.id));
  li.append(show);
  if (job.status === 'succeeded') {
    const pick = document.createElement('label');
    pick.className = 'pick-compare';
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = state.ticked.includes(job.id);
    box.setAttribute('aria-label', `compare job ${job.id}`);
    box.addEventListener('change', () => tick(job.id, box.checked));
    pick.append(box, 'compare');
    li.append(pick);
  }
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
}

function listPath(cursor, limit = PAGE) {
  const params = new URLSearchParams({ limit: String(limit) });
  if (state.query) params.set('q', state.query);
  if (cursor) params.set('cursor', cursor);
  return `/v1/jobs?${params}`;
}

/** The list, newest first: a refresh reloads as many jobs as are shown (at least a page),
 *  `more` appends the next page. */
async function refreshJobs({ more = false } = {}) {
  const shown = $('job-list').children.length;
  let list;
  try {
    list = await callJson(more ? listPath(state.nextCursor) : listPath(null, Math.min(Math.max(shown, PAGE), 200)));
  } catch (e) {
    bannerFor(e, 'Listing jobs');
    return;
  }
  const items = list.jobs.map(jobItem);
  if (more) $('job-list').append(...items);
  else $('job-list').replaceChildren(...items);
  state.nextCursor = list.next_cursor || null;
  $('jobs-more').hidden = !state.nextCursor;
  $('jobs-empty').hidden = $('job-list').children.length > 0;
  $('jobs-empty').textContent = state.query ? `No job named like “${state.query}”.` : 'No jobs yet.';
}

function tick(id, on) {
  state.ticked = state.ticked.filter((x) => x !== id);
  if (on) state.ticked.push(id);
  if (state.ticked.length > 2) state.ticked = state.ticked.slice(-2);
  for (const box of document.querySelectorAll('.pick-compare input')) {
    box.checked = state.ticked.includes(box.closest('li').dataset.id);
  }
  $('compare-selected').disabled = state.ticked.length !== 2;
}

async function showCompare(ids) {
  let results;
  try {
    results = await Promise.all(ids.map((id) => callJson(jobPath(id, '/result'))));
  } catch (e) {
    bannerFor(e, 'Comparing the jobs');
    return;
  }
  $('compare-body').replaceChildren(...compareSections(results[0], results[1], ids));
  $('compare').hidden = false;
  $('compare').dataset.jobs = ids.join(',');
  $('compare').scrollIntoView({ block: 'start' });
}

// ---------------------------------------------------------------- results

function renderResult(id, r) {
  $('result-body').replaceChildren(...resultSections(r, VIEW_ACTIONS));
  const link = $('download-json');
  link.href = jobPath(id, '/result');
  link.download = `${id.slice(0, 8)}-result.json`;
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
}

async function start() {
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
    loadDocument(withDefaults(state.preset), '');
    state.edited = null;
  });
  $('cw-add').addEventListener('click', () => {
    if (!Array.isArray(state.doc.counterweights)) state.doc.counterweights = [];
    const n = state.doc.counterweights.length + 1;
    state.doc.counterweights.push({
      name: `mu${n}`, mechanism: 1, link: 'crank', radius_mm: 100, angle_deg: 180,
      min_kg: 0.01, initial_kg: 2, max_kg: 10,
    });
    writeJson();
    renderForm();
  });
  $('var-add').addEventListener('click', () => {
    const design = state.doc.mounts_design;
    if (!design || typeof design !== 'object') return;
    if (!Array.isArray(design.variables)) design.variables = [];
    const fresh = freshVariable(design.variables);
    if (!fresh || design.variables.length >= MAX_VARIABLES) return;
    design.variables.push(fresh);
    writeJson();
    renderForm();
  });
  $('jobs-refresh').addEventListener('click', () => refreshJobs());
  $('jobs-more').addEventListener('click', () => refreshJobs({ more: true }));
  $('job-search-form').addEventListener('submit', (event) => {
    event.preventDefault();
    state.query = $('job-search').value.trim();
    refreshJobs();
  });
  $('job-search').addEventListener('search', () => {
    state.query = $('job-search').value.trim();
    refreshJobs();
  });
  $('compare-selected').addEventListener('click', () => {
    setUrl({ compare: state.ticked.join(','), job: state.shownId });
    showCompare(state.ticked);
  });
  $('compare-close').addEventListener('click', () => {
    $('compare').hidden = true;
    setUrl({ job: state.shownId });
  });
  // Plots are drawn at the width they are shown: a much wider or narrower window
  // redraws them, so their text keeps its size.
  let resizing = null;
  window.addEventListener('resize', () => {
    clearTimeout(resizing);
    resizing = setTimeout(() => {
      const ratio = window.innerWidth / state.drawnWidth;
      if ((ratio > 1.25 || ratio < 0.8) && state.shownId && !$('results').hidden) {
        drawPlots(state.shownId);
      }
    }, 300);
  });
  window.addEventListener('popstate', () => {
    $('compare').hidden = true;
    fromUrl();
  });
  setInterval(() => {
    if (document.visibilityState === 'visible') refreshJobs();
  }, 10000);
  await loadPreset();
  await refreshJobs();
  await fromUrl();
  form.dataset.ready = 'true';
}

start();
