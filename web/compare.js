// Two jobs side by side: Table 2 (counterweights), Table 4 (RMS) and the modes, each
// value of job A, of job B and their difference.

import { COMPONENTS, DOF, cell, section, table } from './results.js';
import { diffNoise, fmtNoise } from './format.js';

/** (B − A)/A in %, null where A is zero. */
function relative(a, b) {
  if (a === null || a === undefined || b === null || b === undefined || a === 0) return null;
  return ((b - a) / Math.abs(a)) * 100;
}

/** A's value, B's and their difference: relative, or in `unit` next to a residual. */
function triple(a, b, reference, unit) {
  const d = relative(a, b);
  return [cell(fmtNoise(a, reference), a), cell(fmtNoise(b, reference), b), cell(diffNoise(d, a, b, reference, unit), d)];
}

function masses(r) {
  if (r.balance) return r.balance.counterweights.map((c) => [c.name, c.optimized_kg]);
  return (r.counterweights || []).map((c) => [c.name, c.mass_kg]);
}

/** The compare view's sections for results `a` and `b` of jobs `ids` [A, B]. */
export function compareSections(a, b, ids) {
  const [ia, ib] = ids.map((id) => id.slice(0, 8));
  const parts = [];
  const ma = masses(a);
  const mb = new Map(masses(b));
  if (ma.length || mb.size) {
    const names = [...new Set([...ma.map(([n]) => n), ...mb.keys()])];
    const mapA = new Map(ma);
    parts.push(section('Counterweights (Table 2)', table('compare-counterweights', `Masses used: job ${ia} (A) and job ${ib} (B)`,
      [['Counterweight', `A ${ia} (kg)`, `B ${ib} (kg)`, 'B − A (relative)']],
      names.map((n) => [n, ...triple(mapA.get(n), mb.get(n), 0)]))));
  }
  if (a.rms && b.rms) {
    const rows = [];
    for (const p of ['vs', 'cs']) {
      if (!a.rms[p] || !b.rms[p]) continue;
      for (const [c, unit] of COMPONENTS) {
        const ref = a.rms[p][c].unbalanced;
        rows.push([`${p.toUpperCase()} ${c} (${unit})`, ...triple(a.rms[p][c].balanced, b.rms[p][c].balanced, ref, unit)]);
      }
    }
    parts.push(section('Shaking forces and moments (Table 4)', table('compare-rms', 'Balanced RMS of each job; "≈ 0" where both are rounding noise next to unbalanced; B − A in units where either is a residual under 0.1 % of unbalanced',
      [['Profile and component', `A ${ia}`, `B ${ib}`, 'B − A (relative, or in units)']], rows)));
  }
  const modesA = a.modal ? a.modal.modes : a.mounts ? a.mounts.optimized.modes : null;
  const modesB = b.modal ? b.modal.modes : b.mounts ? b.mounts.optimized.modes : null;
  if (modesA && modesB) {
    const rows = modesA.map((m, i) => {
      const o = modesB[i];
      const share = (x) => (x ? DOF[x.energy_pct.indexOf(Math.max(...x.energy_pct))] : '—');
      return [String(i + 1), ...triple(m.frequency_hz, o ? o.frequency_hz : null, 0), share(m), share(o)];
    });
    parts.push(section('Modes', table('compare-modes', 'Natural frequencies and dominant DOF of each job',
      [['Mode', `A ${ia} (Hz)`, `B ${ib} (Hz)`, 'B − A (relative)', 'A dominant', 'B dominant']], rows)));
  }
  if (!parts.length) parts.push(section('Nothing in common', table('compare-none', 'These two results share no table', [['—']], [])));
  const head = document.createElement('p');
  head.className = 'hint';
  head.textContent = `A = job ${ia} (${a.kind}), B = job ${ib} (${b.kind}). Differences are (B − A)/|A|.`;
  return [head, ...parts];
}

