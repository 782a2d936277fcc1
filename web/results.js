// The result document as tables, one section per part of the result, a view per job
// kind, CSV and SVG downloads, and the job's plots. Built with textContent only: no markup
// from the server is ever parsed.

import { ApiError, call, callJson, jobPath, token } from './api.js';
import { change, diffNoise, fmt, fmtNoise, pct, qty } from './format.js';

export const COMPONENTS = [
  ['Fx', 'N'], ['Fy', 'N'], ['Fz', 'N'], ['F', 'N'],
  ['Tx', 'N·mm'], ['Ty', 'N·mm'], ['Tz', 'N·mm'], ['T', 'N·mm'],
];
export const DOF = ['δx', 'δy', 'δz', 'θx', 'θy', 'θz'];
export const DOF_NAMES = { x: 'δx', y: 'δy', z: 'δz', rx: 'θx', ry: 'θy', rz: 'θz' };

/** A cell: its text and, for CSV, the number behind it. */
export function cell(text, value) {
  return { text, value };
}

const cellText = (c) => (c !== null && typeof c === 'object' ? c.text : c);
const cellValue = (c) => {
  if (c !== null && typeof c === 'object') return c.value === undefined || c.value === null ? c.text : c.value;
  return c;
};

function csvField(v) {
  const s = String(v === undefined || v === null ? '' : v);
  return /[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
}

/** The table as CSV: the last header row, then the body, raw numbers where known. */
export function tableCsv(headRows, bodyRows) {
  const head = headRows[headRows.length - 1].map((c) => (Array.isArray(c) ? c[0] : c));
  const lines = [head, ...bodyRows.map((row) => row.map(cellValue))];
  return `${lines.map((row) => row.map(csvField).join(',')).join('\n')}\n`;
}

/** Offers `text` as a file download. */
export function download(name, text, type) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

/** A table from header rows (arrays of strings or [text, colspan]) and body rows of cells;
 *  a CSV button downloads it. `onRow(i)` makes each row selectable. */
export function table(name, caption, headRows, bodyRows, { onRow, rowClass } = {}) {
  const t = document.createElement('table');
  t.className = 'data';
  t.dataset.table = name;
  const c = document.createElement('caption');
  c.textContent = caption;
  t.append(c);
  const thead = document.createElement('thead');
  for (const row of headRows) {
    const tr = document.createElement('tr');
    for (const headCell of row) {
      const th = document.createElement('th');
      th.scope = 'col';
      const [text, span] = Array.isArray(headCell) ? headCell : [headCell, 1];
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
  bodyRows.forEach((row, r) => {
    const tr = document.createElement('tr');
    row.forEach((value, i) => {
      const td = document.createElement(i === 0 ? 'th' : 'td');
      if (i === 0) td.scope = 'row';
      td.textContent = cellText(value);
      const raw = cellValue(value);
      if (typeof raw === 'number') td.dataset.value = String(raw);
      tr.append(td);
    });
    if (rowClass) {
      const extra = rowClass(r);
      if (extra) tr.classList.add(extra);
    }
    if (onRow) {
      tr.tabIndex = 0;
      tr.classList.add('pick');
      tr.addEventListener('click', () => onRow(r, tr));
      tr.addEventListener('keydown', (e) => {
        if (e.key === 'Enter' || e.key === ' ') {
          e.preventDefault();
          onRow(r, tr);
        }
      });
    }
    tbody.append(tr);
  });
  t.append(thead, tbody);
  const wrap = document.createElement('div');
  wrap.className = 'table-wrap';
  const csv = document.createElement('button');
  csv.type = 'button';
  csv.className = 'link small csv';
  csv.textContent = 'CSV';
  csv.dataset.csv = name;
  csv.setAttribute('aria-label', `download table ${name} as CSV`);
  csv.addEventListener('click', () => download(`${name}.csv`, tableCsv(headRows, bodyRows), 'text/csv'));
  wrap.append(t, csv);
  return wrap;
}

export function section(title, ...children) {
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

function paragraph(text, className = 'hint') {
  const p = document.createElement('p');
  p.className = className;
  p.textContent = text;
  return p;
}

function button(text, onClick, className = 'secondary small') {
  const b = document.createElement('button');
  b.type = 'button';
  b.className = className;
  b.textContent = text;
  b.addEventListener('click', onClick);
  return b;
}

/** What the objective's value is measured in. */
function objectiveUnit(o) {
  return o.normalize === 'none' ? 'σ₁·N + σ₂·N·mm' : '× unbalanced';
}

function objectiveCaption(o) {
  const how = o.normalize === 'none'
    ? `not normalised: σ₁·${o.metric} |F| (N) + σ₂·${o.metric} |T| (N·mm)`
    : `${o.metric}, each term a ratio to the unbalanced mechanism (1 = unbalanced)`;
  return `Objective (paper eq. 30): ${how}; σ₁ = ${o.force_weight}, σ₂ = ${o.moment_weight}`;
}

/** The headline figures, above the tables. */
function summary(r) {
  const tiles = [];
  const o = r.balance && r.balance.objective;
  if (o) tiles.push(['Objective', qty(o.optimized, o.normalize === 'none' ? '' : '× unbalanced'), `from ${fmt(o.unbalanced)} unbalanced (${objectiveUnit(o)}); gap ${fmt(o.gap)}`]);
  for (const [c, label] of [['F', 'Shaking force |F|'], ['T', 'Shaking moment |T|']]) {
    const v = r.rms && r.rms.vs && r.rms.vs[c];
    if (v) tiles.push([`${label}, VS ramp`, change(v.reduction_pct, v.unbalanced, v.balanced), `RMS ${fmt(v.unbalanced)} → ${fmtNoise(v.balanced, v.unbalanced)} ${c === 'F' ? 'N' : 'N·mm'}`]);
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
    if (!r.counterweights || !r.counterweights.length) return null;
    const rows = r.counterweights.map((cw) => [cw.name, cell(fmt(cw.mass_kg), cw.mass_kg)]);
    return section('Counterweights', table('counterweights', 'Counterweight masses (analyze job)', [['Name', 'Mass (kg)']], rows));
  }
  const cmp = r.comparison && r.comparison.balance;
  const head = ['Counterweight', 'Min (kg)', 'Initial (kg)', 'Max (kg)'];
  if (cmp) head.push('VS-optimised (kg)', 'CS-optimised (kg)');
  else head.push(`Optimised, ${b.mode.toUpperCase()} (kg)`);
  head.push('Certified (kg)');
  const n = (x) => cell(fmt(x), x);
  const rows = b.counterweights.map((cw, i) => {
    const row = [cw.name, n(cw.min_kg), n(cw.initial_kg), n(cw.max_kg)];
    if (cmp) row.push(n(cmp.vs.counterweights[i].optimized_kg), n(cmp.cs.counterweights[i].optimized_kg));
    else row.push(n(cw.optimized_kg));
    row.push(n(cw.certified_kg));
    return row;
  });
  const o = b.objective;
  const s = b.solver;
  const unit = objectiveUnit(o);
  const objective = table('objective', objectiveCaption(o),
    [['Quantity', `Value (${unit})`]], [
      ['Unbalanced (μ = 0)', n(o.unbalanced)],
      ['Initial masses', n(o.initial)],
      ['Optimised', n(o.optimized)],
      ['Certified optimum', n(o.certified_optimum)],
      ['Lower bound', n(o.lower_bound)],
      ['Gap to the certified optimum (relative)', n(o.gap)],
      [`Solver ${s.method}: iterations`, n(s.iterations)],
      ['Objective evaluations', n(s.evaluations)],
      ['Termination', s.termination],
      ['Solver time (ms)', n(s.elapsed_ms)],
    ]);
  return section('Balancing',
    table('counterweights', 'Table 2: counterweight masses', [head], rows),
    objective);
}

/** What the optimum traded, in words, with the way to the front. */
function tradeNote(r, onTradeoff) {
  const t = r.trade && (r.trade[r.balance ? r.balance.mode : 'vs'] || r.trade.vs);
  if (!t || !['force_down_moment_up', 'force_up_moment_down', 'both_up'].includes(t.summary)) return null;
  const box = document.createElement('div');
  box.className = 'note';
  box.dataset.note = 'trade';
  const words = (what, rose, changePct) => `${what} ${rose === 'rose' ? 'rose' : 'fell'} ${pct(Math.abs(changePct))}`;
  const o = r.balance && r.balance.objective;
  const weights = o ? `σ₁ = ${o.force_weight} on the force, σ₂ = ${o.moment_weight} on the moment` : 'its weights';
  box.append(paragraph(
    `What the objective traded: the RMS shaking ${words('force', t.force, t.force_change_pct)} and the RMS shaking `
    + `${words('moment', t.moment, t.moment_change_pct)}. The optimum of the weighted sum (${weights}) is one point of `
    + 'a trade-off between the two; the force–moment front shows the designs in between.', 'hint'));
  if (onTradeoff) box.append(button('Open the trade-off view of this design', onTradeoff));
  return box;
}

function rmsTable(r, options) {
  if (!r.rms) return null;
  const profiles = [['cs', 'CS'], ['vs', 'VS']].filter(([p]) => r.rms[p]);
  const head1 = ['', ...profiles.map(([p, label]) => [`${label} (${profileNote(r, p)})`, 3])];
  const head2 = ['Component', ...profiles.flatMap(() => ['Unbalanced', 'Balanced', 'Change'])];
  const rows = COMPONENTS.map(([c, unit]) => [
    `${c} (${unit})`,
    ...profiles.flatMap(([p]) => {
      const v = r.rms[p][c];
      return [
        cell(fmt(v.unbalanced), v.unbalanced),
        cell(fmtNoise(v.balanced, v.unbalanced), v.balanced),
        cell(change(v.reduction_pct, v.unbalanced, v.balanced), v.reduction_pct),
      ];
    }),
  ]);
  return section('Shaking forces and moments',
    table('rms', 'Table 4: RMS of the shaking forces and moments, unbalanced and balanced; change of the balanced from the unbalanced', [head1, head2], rows),
    tradeNote(r, options.onTradeoff));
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
  const head2 = ['Component', ...profiles.flatMap(() => ['CS balancing', 'VS balancing', 'Diff'])];
  const rows = COMPONENTS.map(([k, unit]) => [
    `${k} (${unit})`,
    ...profiles.flatMap(([p]) => {
      const v = c[p][k];
      const ref = r.rms && r.rms[p] ? r.rms[p][k].unbalanced : 0;
      return [
        cell(fmtNoise(v.cs_optimized, ref), v.cs_optimized),
        cell(fmtNoise(v.vs_optimized, ref), v.vs_optimized),
        // Table 3's Diff is (CS − VS)/CS: in units, VS − CS is its opposite sign.
        cell(diffNoise(v.diff_pct, v.vs_optimized, v.cs_optimized, ref, unit), v.diff_pct),
      ];
    }),
  ]);
  return section('VS versus CS balancing',
    table('comparison', 'Table 3: RMS with CS- and VS-optimised masses; Diff = (CS − VS)/CS (eq. 32); "≈ 0" where both are rounding noise (≤ 1e-9 of unbalanced), CS − VS in units where both are residuals under 0.1 % of unbalanced', [head1, head2], rows));
}

function modesTable(name, caption, modes, damping = true) {
  const rows = modes.map((m, i) => [
    String(m.number || i + 1),
    cell(fmt(m.frequency_hz), m.frequency_hz),
    ...(damping ? [cell(fmt(m.damping_ratio), m.damping_ratio)] : []),
    ...m.energy_pct.map((e) => cell(e.toFixed(1), e)),
    DOF_NAMES[m.dominant] || m.dominant,
  ]);
  const head = ['Mode', 'Frequency (Hz)', ...(damping ? ['Damping ratio'] : []), ...DOF.map((d) => `${d} (%)`), 'Dominant'];
  return table(name, caption, [head], rows);
}

function modalTables(r) {
  const parts = [];
  if (r.modal) {
    parts.push(modesTable('modes', 'Natural frequencies and modal kinetic energy distribution over the six DOF (%)', r.modal.modes));
  }
  if (r.frf && r.frf.table) {
    const rows = r.frf.table.map((t) => [String(t.mode), cell(fmt(t.modal_hz), t.modal_hz), cell(fmt(t.frf_hz), t.frf_hz), cell(pct(t.diff_pct), t.diff_pct)]);
    parts.push(table('frf', `Table 5: natural frequencies, modal vs FRF peaks (driving point ${r.frf.point_mm.join(', ')} mm)`,
      [['Mode', 'Modal (Hz)', 'FRF (Hz)', 'Difference']], rows));
  }
  return parts.length ? section('Modes and frequency response', ...parts) : null;
}

function criticalTables(r) {
  const c = r.critical_speeds;
  if (!c) return null;
  const orders = Array.from({ length: c.max_order }, (_, i) => i + 1);
  const modes = [...new Set(c.crossings.map((x) => x.mode))].sort((a, b) => a - b);
  const frequency = (mode) => {
    const m = r.modal && r.modal.modes.find((x) => (x.number || 0) === mode);
    return m ? cell(fmt(m.frequency_hz), m.frequency_hz) : '—';
  };
  const crossings = modes.map((mode) => [String(mode), frequency(mode), ...orders.map((order) => {
    const hit = c.crossings.find((x) => x.mode === mode && x.order === order);
    return hit ? cell(fmt(hit.rpm), hit.rpm) : '—';
  })]);
  const bands = c.safe_bands_rpm.map(([from, to], i) => [String(i + 1), cell(fmt(from), from), cell(fmt(to), to)]);
  const [lo, hi] = c.rpm_range || [];
  return section('Critical speeds',
    table('critical', `Crank speeds (rpm) where an excitation order meets a natural frequency, ${fmt(lo)}–${fmt(hi)} rpm`,
      [['Mode', 'f (Hz)', ...orders.map((o) => `Order ${o} (rpm)`)]], crossings),
    table('safe-bands', `Safe speed bands: no order within ±${c.margin_pct} % of a natural frequency`,
      [['Band', 'From (rpm)', 'To (rpm)']], bands));
}

const CASE_NAMES = { unbalanced: 'unbalanced', balanced: 'balanced', cs_balanced: 'CS-balanced' };

function responseTables(r) {
  const parts = [];
  const resp = r.response;
  if (resp) {
    const cases = ['unbalanced', 'balanced', 'cs_balanced'].filter((k) => resp[k]);
    const base = resp.unbalanced;
    const ch = (k, group, axis, value, ref) => {
      if (k === 'unbalanced') return '—';
      const red = resp.reduction_pct && resp.reduction_pct[k];
      const v = red && (axis === null ? red[group] : red[group][axis]);
      return cell(change(v, ref, value), v);
    };
    const p = resp.profile;
    const when = `${fmt(p.from_rpm)} → ${fmt(p.to_rpm)} rpm in ${fmt(p.ramp_s)} s, hold ${fmt(p.hold_s)} s`;
    const xyz = ['x', 'y', 'z'];
    parts.push(table('response', `Velocity of the centre of gravity (RMS over the response), ${when}`,
      [['Excitation', ...xyz.map((a) => `RMS ${a} (mm/s)`), ...xyz.map((a) => `Peak ${a} (mm/s)`), ...xyz.map((a) => `Change ${a}`)]],
      cases.map((k) => {
        const c = resp[k];
        return [CASE_NAMES[k],
          ...xyz.map((a) => cell(fmtNoise(c.rms_mm_s[a], base.rms_mm_s[a]), c.rms_mm_s[a])),
          ...xyz.map((a) => cell(fmtNoise(c.peak_mm_s[a], base.peak_mm_s[a]), c.peak_mm_s[a])),
          ...xyz.map((a) => ch(k, 'velocity', a, c.rms_mm_s[a], base.rms_mm_s[a]))];
      })));
    parts.push(table('angular', `Angular velocity of the block (RMS over the response), ${when}`,
      [['Excitation', 'RMS θx (rad/s)', 'RMS θy (rad/s)', 'RMS θz (rad/s)', 'Peak θz (rad/s)', 'Change θx', 'Change θy', 'Change θz']],
      cases.map((k) => {
        const c = resp[k];
        return [CASE_NAMES[k],
          ...xyz.map((a) => cell(fmtNoise(c.angular_rms_rad_s[a], base.angular_rms_rad_s[a]), c.angular_rms_rad_s[a])),
          cell(fmtNoise(c.angular_peak_rad_s.z, base.angular_peak_rad_s.z), c.angular_peak_rad_s.z),
          ...xyz.map((a) => ch(k, 'angular_velocity', a, c.angular_rms_rad_s[a], base.angular_rms_rad_s[a]))];
      })));
    const mounts = base.mount_force_rms_n.map((_, i) => i);
    parts.push(table('mount-forces', `Force each mount transmits to the ground (RMS of |f|), ${when}`,
      [['Excitation', ...mounts.map((i) => `Mount ${i + 1} (N)`), ...mounts.map((i) => `Change ${i + 1}`)]],
      cases.map((k) => {
        const c = resp[k];
        return [CASE_NAMES[k],
          ...mounts.map((i) => cell(fmtNoise(c.mount_force_rms_n[i], base.mount_force_rms_n[i]), c.mount_force_rms_n[i])),
          ...mounts.map((i) => {
            if (k === 'unbalanced') return '—';
            const red = resp.reduction_pct[k] && resp.reduction_pct[k].mount_force[i];
            return cell(change(red, base.mount_force_rms_n[i], c.mount_force_rms_n[i]), red);
          })];
      })));
  }
  // The harmonic solution checked against time integration, on the unbalanced
  // excitation and on the job's masses; on a balanced block both are rounding noise next
  // to the unbalanced response, and show as ≈ 0.
  const unbalancedRms = r.verification_unbalanced ? r.verification_unbalanced.time_domain_rms_mm_s : null;
  for (const [name, v] of [['verification-unbalanced', r.verification_unbalanced], ['verification', r.verification]]) {
    if (!v) continue;
    const ref = resp ? resp.unbalanced.rms_mm_s : unbalancedRms;
    const rows = ['x', 'y', 'z'].map((k) => {
      const t = v.time_domain_rms_mm_s[k];
      const h = v.harmonic_rms_mm_s[k];
      const reference = ref ? ref[k] : Math.max(Math.abs(t), Math.abs(h)) / NOISE_REF;
      return [k, cell(fmtNoise(t, reference), t), cell(fmtNoise(h, reference), h), cell(diffNoise(v.diff_pct[k], t, h, reference), v.diff_pct[k])];
    });
    const excitation = CASE_NAMES[v.excitation] || v.excitation;
    parts.push(table(name, `Verification at ${fmt(v.rpm)} rpm over ${fmt(v.window_s)} s, ${excitation} excitation: time integration vs harmonic solution ("≈ 0" where a value is rounding noise next to the unbalanced response)`,
      [['Velocity', 'Time domain RMS (mm/s)', 'Harmonic RMS (mm/s)', 'Difference']], rows));
  }
  return parts.length ? section('Response of the block', ...parts) : null;
}

/** Without an unbalanced response to compare with, a verification's values are their own
 *  reference (never noise). */
const NOISE_REF = 1;

// ---------------------------------------------------------------- tradeoff jobs

function tradeoffView(r, options) {
  const t = r.tradeoff;
  if (!t) return null;
  const detail = document.createElement('div');
  detail.className = 'point-detail';
  detail.id = 'tradeoff-point';
  const show = (i, tr) => {
    for (const row of tr.parentElement.children) row.classList.toggle('selected', row === tr);
    const p = t.front[i];
    const rows = p.counterweights.map((cw) => [cw.name, cell(fmt(cw.mass_kg), cw.mass_kg), cell(fmt(cw.radius_mm), cw.radius_mm), cell(fmt(cw.angle_deg), cw.angle_deg)]);
    const heading = paragraph(`Point ${i}${i === t.knee ? ' (knee)' : ''}: F̄ ${qty(p.force_n, 'N')} (${fmt(p.force_ratio)} × unbalanced), T̄ ${qty(p.moment_n_mm, 'N·mm')} (${fmt(p.moment_ratio)} × unbalanced), ${p.certified ? 'certified' : 'not certified'}; bound on T̄ ${qty(p.lower_bound_n_mm, 'N·mm')}.`, '');
    const actions = document.createElement('div');
    actions.className = 'actions';
    if (options.onAnalyzePoint) actions.append(button('Submit this design as an analyze job', () => options.onAnalyzePoint(p), 'primary small'));
    if (options.onEditPoint) actions.append(button('Load this design into the form', () => options.onEditPoint(p)));
    detail.replaceChildren(heading, table('tradeoff-design', `The design of point ${i}: counterweights`, [['Counterweight', 'Mass (kg)', 'Radius (mm)', 'Angle (°)']], rows), actions);
  };
  const names = t.front.length ? t.front[0].counterweights.map((c) => c.name) : [];
  const rows = t.front.map((p, i) => [
    `${i}${i === t.knee ? ' (knee)' : ''}${i === t.extremes.least_force.index ? ' (least F̄)' : ''}${i === t.extremes.least_moment.index ? ' (least T̄)' : ''}`,
    cell(fmt(p.force_ratio), p.force_ratio), cell(fmt(p.moment_ratio), p.moment_ratio),
    cell(fmt(p.force_n), p.force_n), cell(fmt(p.moment_n_mm), p.moment_n_mm),
    ...p.counterweights.map((c) => cell(fmt(c.mass_kg), c.mass_kg)),
    p.certified ? 'yes' : 'no',
  ]);
  const front = table('tradeoff', `The force–moment front (${t.mode.toUpperCase()} profile, ${t.metric}); unbalanced F̄₀ = ${qty(t.unbalanced.force_n, 'N')}, T̄₀ = ${qty(t.unbalanced.moment_n_mm, 'N·mm')}. Click a point to see its design.`,
    [['Point', 'F̄ / F̄₀', 'T̄ / T̄₀', 'F̄ (N)', 'T̄ (N·mm)', ...names.map((n) => `${n} (kg)`), 'Certified']], rows,
    { onRow: show, rowClass: (i) => (i === t.knee ? 'knee' : '') });
  const w = t.weighted_optimum;
  const note = w ? paragraph(`The weighted optimum (σ₁ = ${w.force_weight}, σ₂ = ${w.moment_weight}) for reference: F̄ ${fmt(w.force_ratio)} × unbalanced, T̄ ${fmt(w.moment_ratio)} × unbalanced.`) : null;
  return section('Force–moment front', front, note, detail);
}

// ---------------------------------------------------------------- mounts jobs

const TERMS = [
  ['decoupling', 'Decoupling'], ['frequency_windows', 'Frequency windows'], ['order_margin', 'Order margin'],
  ['transmitted_force', 'Transmitted force'], ['match', 'Frequency match'], ['static_deflection', 'Static deflection'],
];

function mountsView(r) {
  const m = r.mounts;
  if (!m) return null;
  const n = (x) => cell(fmt(x), x);
  const variables = table('mount-variables', 'Design variables: bounds, initial and optimised values (tied fields follow with their scale)',
    [['Field', 'Min', 'Initial', 'Max', 'Optimised', 'Tied']],
    m.variables.map((v) => [v.pointer, n(v.min), n(v.initial), n(v.max), n(v.optimized),
      v.tied.map((t) => `${t.pointer} × ${fmt(t.scale)}`).join('; ') || '—']));
  const terms = table('mount-terms', `Objective terms, initial → optimised design (total ${fmt(m.objective.initial)} → ${fmt(m.objective.optimized)})`,
    [['Term', 'Weight', 'Initial', 'Optimised', 'Change']],
    TERMS.filter(([k]) => m.objective.terms[k]).map(([k, label]) => {
      const t = m.objective.terms[k];
      const red = t.initial === 0 ? null : ((t.initial - t.optimized) / t.initial) * 100;
      return [label, n(t.weight), n(t.initial), n(t.optimized), cell(change(red, t.initial, t.optimized), red)];
    }));
  const design = (d, which) => [
    modesTable(`mount-modes-${which}`, `Modes of the ${which} design: frequencies and kinetic energy per DOF (%) (the decoupling matrix)`, d.modes, false),
    d.decoupling.length ? table(`mount-decoupling-${which}`, `Decoupling targets, ${which} design`,
      [['DOF', 'Mode', 'Target (%)', 'Share (%)', 'Shortfall (%)', 'Met']],
      d.decoupling.map((x) => [DOF_NAMES[x.dof] || x.dof, String(x.mode), n(x.min_energy_pct), n(x.energy_pct), n(x.shortfall_pct), x.met ? 'yes' : 'no'])) : null,
    table(`mount-forces-${which}`, `Static deflection and transmitted force per mount, ${which} design (total ${qty(d.transmitted_force_total_n, 'N')})`,
      [['Mount', 'Static deflection (mm)', 'Transmitted force RMS (N)']],
      d.static_deflection_mm.map((x, i) => [String(i + 1), n(x), n(d.transmitted_force_rms_n[i])])),
  ];
  return [
    section('Mount design', variables, terms),
    section('Initial mounts', ...design(m.initial, 'initial')),
    section('Optimised mounts', ...design(m.optimized, 'optimised')),
  ];
}

/** Every section the result has, in reading order; `options` carries the actions the
 *  page offers (onTradeoff, onAnalyzePoint, onEditPoint). */
export function resultSections(r, options = {}) {
  return [
    summary(r), tradeoffView(r, options), ...(mountsView(r) || []), balanceTables(r), rmsTable(r, options),
    comparisonTable(r), modalTables(r), criticalTables(r), responseTables(r),
  ].filter(Boolean);
}

/** Blob URLs of the plots on show, revoked when they are replaced. */
const blobUrls = [];

/** The plot's URL at the width it is shown (the text then keeps its size in px). */
function sizedUrl(url, width, aspect) {
  const w = Math.max(200, Math.min(4000, Math.round(width)));
  const h = Math.max(200, Math.min(4000, Math.round(w * aspect)));
  return `${url}?width=${w}&height=${h}`;
}

/** Height over width of each plot as the server draws it by default. */
const ASPECT = {
  forces: 1, moments: 1, velocity: 1, spectrum: 1, frf: 0.78, modes: 0.69, convergence: 0.62,
  participation: 0.62, campbell: 0.62, tradeoff: 0.78, decoupling: 0.42, angular_velocity: 1, mount_forces: 1.22,
};

/** Shows every plot the server lists for the job: `<img>` straight from the URL, or,
 *  with a token (an `<img>` cannot send Authorization), fetched and shown as a blob.
 *  Each has an SVG download link. `#plots[data-state]` ends as `done`, `unavailable` (no
 *  plot endpoints) or `error`. */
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
    const save = document.createElement('a');
    save.textContent = 'SVG';
    save.className = 'download';
    save.dataset.svg = plot.name;
    save.href = plot.url;
    save.download = `${plot.name}.svg`;
    caption.append(link, ' · ', save);
    figure.append(img, caption);
    box.append(figure);
    const width = Math.max(200, figure.clientWidth - 16 || 640);
    const url = sizedUrl(plot.url, width, ASPECT[plot.name] || 0.75);
    const loaded = new Promise((resolve) => {
      img.onload = resolve;
      img.onerror = resolve;
    });
    if (token()) {
      try {
        const blob = await (await call(url)).blob();
        const blobUrl = URL.createObjectURL(blob);
        blobUrls.push(blobUrl);
        img.src = blobUrl;
        save.href = blobUrl;
      } catch (e) {
        caption.append(` (not loaded: ${e.message})`);
        return;
      }
    } else {
      img.src = url;
    }
    await loaded;
  });
  await Promise.all(figures);
  note.textContent = listing.plots.length ? '' : 'No plots for this job.';
  box.dataset.state = 'done';
}

