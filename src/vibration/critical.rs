//! Critical speeds: excitation order k at crank speed ω (rad/s) has the angular frequency
//! k·ω; it is critical where k·ω = ω_r for a natural angular frequency ω_r.

use super::{Modal, VibrationError};

/// A crank speed at which an excitation order meets a natural frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossing {
    pub order: u32,
    /// 1-based mode number.
    pub mode: usize,
    /// ω = ω_r / order (rad/s).
    pub speed: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CriticalSpeeds {
    /// Crossings inside the operating range, ascending in speed.
    pub crossings: Vec<Crossing>,
    /// Sub-ranges [from, to] (rad/s) of the operating range where no order k = 1…max_order
    /// has k·ω within ±margin % of any natural frequency, ascending.
    pub safe_bands: Vec<[f64; 2]>,
}

/// Crossings for orders 1…`max_order` within `speed_range` = (low, high) (rad/s) and the
/// safe bands with `margin_pct`: order k excludes ω ∈ [ω_r (1 − m)/k, ω_r (1 + m)/k],
/// m = margin/100.
pub fn critical_speeds(
    modal: &Modal,
    max_order: u32,
    speed_range: (f64, f64),
    margin_pct: f64,
) -> Result<CriticalSpeeds, VibrationError> {
    let (lo, hi) = speed_range;
    let invalid = |name, value, reason| VibrationError::InvalidParameter {
        name,
        value,
        reason,
    };
    if max_order == 0 {
        return Err(invalid("max_order", 0.0, "must be at least 1"));
    }
    if !(lo.is_finite() && lo >= 0.0) {
        return Err(invalid("speed_range.from", lo, "must be finite and ≥ 0"));
    }
    if !(hi.is_finite() && hi > lo) {
        return Err(invalid("speed_range.to", hi, "must be finite and > from"));
    }
    if !(margin_pct.is_finite() && (0.0..100.0).contains(&margin_pct)) {
        return Err(invalid("margin_pct", margin_pct, "must be in [0, 100)"));
    }
    let margin = margin_pct / 100.0;
    let mut crossings = Vec::new();
    let mut forbidden = Vec::new();
    for order in 1..=max_order {
        for mode in &modal.modes {
            let speed = mode.omega_rad_s / f64::from(order);
            if (lo..=hi).contains(&speed) {
                crossings.push(Crossing {
                    order,
                    mode: mode.number,
                    speed,
                });
            }
            let (a, b) = (speed * (1.0 - margin), speed * (1.0 + margin));
            if b >= lo && a <= hi {
                forbidden.push([a.max(lo), b.min(hi)]);
            }
        }
    }
    crossings.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    forbidden.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut safe_bands = Vec::new();
    let mut start = lo;
    for [a, b] in forbidden {
        if a > start {
            safe_bands.push([start, a]);
        }
        start = start.max(b);
    }
    if start < hi {
        safe_bands.push([start, hi]);
    }
    Ok(CriticalSpeeds {
        crossings,
        safe_bands,
    })
}
