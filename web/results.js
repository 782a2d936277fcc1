// The result document as tables, one section per part of the result, and the
// job's plots. Built with textContent only: no markup from the server is ever parsed.

import { ApiError, call, callJson, jobPath, token } from './api.js';

const COMPONENTS = [
  ['Fx', 'N'], ['Fy', 'N'], ['Fz', 'N'], ['F', 'N'],
  ['Tx', 'N·mm'], ['Ty', 'N·mm'], ['Tz', 'N·mm'], ['T', 'N·mm'],
];
const DOF = ['δx', 'δy', 'δz', 'θx', 'θy', 'θz'];
const DOF_NAMES = { x: 'δx', y: 'δy', z: 'δz', rx: 'θx', ry: 'θy', rz: 'θz' };

export function fmt(x) {
  if (x === null || x === undefined) return '—';
  if (typeof x !== 'number') return String(x);
  const a = Math.abs(x);
  if (Number.isInteger(x) && a < 1e6) return String(x);
  if (a >= 1e6 || a < 1e-3) return x.toExponential(3);
  if (a >= 1000) return x.toFixed(0);
  return String(Number(x.toPrecision(4)));
}

export function pct(x) {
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

/** Every section the result has, in reading order. */
export function resultSections(r) {
  return [
    summary(r), balanceTables(r), rmsTable(r), comparisonTable(r), modalTables(r), criticalTables(r), responseTables(r),
  ].filter(Boolean);
}

/** Blob URLs of the plots on show, revoked when they are replaced. */
const blobUrls = [];

/** Shows every plot the server lists for the job: `<img>` straight from the URL, or,
 *  with a token (an `<img>` cannot send Authorization), fetched and shown as a blob.
 *  `#plots[data-state]` ends as `done`, `unavailable` (no plot endpoints) or `error`. */
export async function renderPlots(id) {
  for (const url of blobUrls.splice(0)) URL.revokeObjectURL(url);
  const box = document.getElementById('plots');
  const note = document.getElementById('plots-note');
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
        blobUrls.push(url);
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
