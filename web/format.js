// Number formatting shared by every table: the same style in a whole column, units in the
// headers, and a noise floor below which a difference is rounding, not a finding.

/** A value at most this fraction of its unbalanced counterpart is rounding noise: the
 *  wrench cancels to about 1e-11 of itself where a balance is exact, so a relative
 *  difference or reduction between two such values says nothing about the design. */
export const NOISE_FLOOR = 1e-9;

const GROUP = '\u202f';

function grouped(text) {
  const [int, frac] = text.split('.');
  const sign = int.startsWith('-') ? '−' : '';
  const digits = int.replace('-', '');
  const withGroups = digits.length > 4 ? digits.replace(/\B(?=(\d{3})+(?!\d))/g, GROUP) : digits;
  return sign + withGroups + (frac ? `.${frac}` : '');
}

/** A number with four significant digits (whole units from 1000 up), digits grouped by
 *  thousands; scientific (×10ⁿ) only below 1e-3 or from 1e12, where grouping would hide
 *  the magnitude. */
export function fmt(x) {
  if (x === null || x === undefined) return '—';
  if (typeof x !== 'number') return String(x);
  if (!Number.isFinite(x)) return String(x);
  const a = Math.abs(x);
  if (a === 0) return '0';
  if (Number.isInteger(x) && a < 1e12) return grouped(String(x));
  if (a < 1e-3 || a >= 1e12) {
    const [m, e] = x.toExponential(3).split('e');
    return `${grouped(String(Number(m)))}×10${superscript(Number(e))}`;
  }
  const digits = Math.max(0, 3 - Math.floor(Math.log10(a)));
  return grouped(String(Number(x.toFixed(digits))));
}

const SUPERSCRIPT = { '-': '⁻', 0: '⁰', 1: '¹', 2: '²', 3: '³', 4: '⁴', 5: '⁵', 6: '⁶', 7: '⁷', 8: '⁸', 9: '⁹' };

function superscript(n) {
  return [...String(n)].map((c) => SUPERSCRIPT[c]).join('');
}

/** A number with its unit: "8 818 000 N·mm". */
export function qty(x, unit) {
  if (x === null || x === undefined) return '—';
  return unit ? `${fmt(x)} ${unit}` : fmt(x);
}

/** A percentage with two decimals. */
export function pct(x) {
  return x === null || x === undefined ? '—' : `${grouped(x.toFixed(2))} %`;
}

/** True when both values are rounding noise next to `reference` (their unbalanced value). */
export function atNoise(values, reference) {
  const ref = Math.abs(reference || 0);
  return values.every((v) => v === null || v === undefined || Math.abs(v) <= NOISE_FLOOR * ref);
}

/** A value, or "≈ 0" when it is rounding noise next to `reference`. */
export function fmtNoise(x, reference) {
  return atNoise([x], reference) && x !== 0 ? '≈ 0' : fmt(x);
}

/** Below this fraction of its unbalanced value, a value is the residual of a balance: a
 *  difference relative to it (thousands of %) says nothing, the difference in units does. */
export const RESIDUAL = 1e-3;

/** A relative difference (%) of two values; "≈ 0" when both are rounding noise next to
 *  `reference`, and the difference in `unit` (b − a) when either is a residual under
 *  RESIDUAL of it. */
export function diffNoise(diffPct, a, b, reference, unit) {
  if (atNoise([a, b], reference)) return '≈ 0';
  const ref = Math.abs(reference || 0);
  if (unit && ref > 0 && Math.min(Math.abs(a), Math.abs(b)) <= RESIDUAL * ref) {
    const d = b - a;
    return `${d >= 0 ? '+' : ''}${fmt(d)} ${unit}`;
  }
  return pct(diffPct);
}

/** The signed change of a quantity in words: "fell 99.99 %", "rose 81.59 %", "≈ 0"
 *  when the change is within the noise floor. `reductionPct` is (before − after)/before. */
export function change(reductionPct, before, after) {
  if (reductionPct === null || reductionPct === undefined) return '—';
  if (Math.abs(after - before) <= NOISE_FLOOR * Math.abs(before)) return 'unchanged';
  if (reductionPct > 0) return `fell ${pct(reductionPct)}`;
  return `rose ${pct(-reductionPct)}`;
}

/** The number a table cell shows, back from its text (for sorting and tests). */
export function parseCell(text) {
  const t = text.replace(new RegExp(GROUP, 'g'), '').replace('−', '-').replace(/ %$/, '');
  return Number(t);
}
