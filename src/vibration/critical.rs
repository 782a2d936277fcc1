//! Critical speeds: excitation order n at crank speed N (rpm) has frequency n·N/60 (Hz);
//! it is critical where n·N/60 = f_r for a natural frequency f_r (SPEC §4).

use serde::Serialize;

use super::{Modal, VibrationError};

/// A crank speed at which an excitation order meets a natural frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Crossing {
    pub order: u32,
    /// 1-based mode number.
    pub mode: usize,
    /// N = 60·f_r / order (rpm).
    pub rpm: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CriticalSpeeds {
    /// Crossings inside the operating range, ascending in rpm.
    pub crossings: Vec<Crossing>,
    /// Sub-ranges [from, to] (rpm) of the operating range where no order n = 1…max_order
    /// has n·N/60 within ±margin % of any natural frequency, ascending.
    pub safe_bands_rpm: Vec<[f64; 2]>,
}

/// Crossings for orders 1…`max_order` within `rpm_range` = (low, high) and the safe bands
/// with `margin_pct`: order n excludes N ∈ [60 f_r (1 − m)/n, 60 f_r (1 + m)/n], m = margin/100.
pub fn critical_speeds(
    modal: &Modal,
    max_order: u32,
    rpm_range: (f64, f64),
    margin_pct: f64,
) -> Result<CriticalSpeeds, VibrationError> {
    let (lo, hi) = rpm_range;
    let invalid = |name, value, reason| VibrationError::InvalidParameter {
        name,
        value,
        reason,
    };
    if max_order == 0 {
        return Err(invalid("max_order", 0.0, "must be at least 1"));
    }
    if !(lo.is_finite() && lo >= 0.0) {
        return Err(invalid("rpm_range.from", lo, "must be finite and ≥ 0"));
    }
    if !(hi.is_finite() && hi > lo) {
        return Err(invalid("rpm_range.to", hi, "must be finite and > from"));
    }
    if !(margin_pct.is_finite() && (0.0..100.0).contains(&margin_pct)) {
        return Err(invalid("margin_pct", margin_pct, "must be in [0, 100)"));
    }
    let margin = margin_pct / 100.0;
    let mut crossings = Vec::new();
    let mut forbidden = Vec::new();
    for order in 1..=max_order {
        for mode in &modal.modes {
            let rpm = 60.0 * mode.frequency_hz / f64::from(order);
            if (lo..=hi).contains(&rpm) {
                crossings.push(Crossing {
                    order,
                    mode: mode.number,
                    rpm,
                });
            }
            let (a, b) = (rpm * (1.0 - margin), rpm * (1.0 + margin));
            if b >= lo && a <= hi {
                forbidden.push([a.max(lo), b.min(hi)]);
            }
        }
    }
    crossings.sort_by(|a, b| a.rpm.total_cmp(&b.rpm));
    forbidden.sort_by(|a, b| a[0].total_cmp(&b[0]));
    let mut safe_bands_rpm = Vec::new();
    let mut start = lo;
    for [a, b] in forbidden {
        if a > start {
            safe_bands_rpm.push([start, a]);
        }
        start = start.max(b);
    }
    if start < hi {
        safe_bands_rpm.push([start, hi]);
    }
    Ok(CriticalSpeeds {
        crossings,
        safe_bands_rpm,
    })
}
