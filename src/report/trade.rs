//! What a balanced design traded: per evaluation profile, whether the RMS of |F| and of
//! |T| rose or fell against the unbalanced mechanism. An optimum of a weighted sum can
//! cut one and raise the other (on the paper's preset exact force balance raises the
//! moment by about 82 %); a signed `reduction_pct` alone does not say so.

use super::wrench::{Components, RmsRow};
use crate::domain::PerProfile;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Relative change below which a value counts as unchanged (rounding of the tables).
const UNCHANGED: f64 = 1e-9;

/// How a balanced RMS value compares with the unbalanced one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Change {
    Rose,
    Fell,
    /// Within 1e-9 relative.
    Unchanged,
}

/// One profile's trade: which of |F| and |T| the balanced design raised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Trade {
    /// RMS |F| balanced against unbalanced.
    pub force: Change,
    /// RMS |T| balanced against unbalanced.
    pub moment: Change,
    /// (balanced − unbalanced)/unbalanced·100 of RMS |F| (%): positive where it rose.
    /// Null when the unbalanced value is zero.
    pub force_change_pct: Option<f64>,
    /// The same for RMS |T| (%).
    pub moment_change_pct: Option<f64>,
    /// `force_down_moment_up`, `force_up_moment_down`, `both_down`, `both_up`, or
    /// `unchanged` (either one unchanged counts as down).
    pub summary: TradeSummary,
}

/// The trade in one word.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum TradeSummary {
    BothDown,
    ForceDownMomentUp,
    ForceUpMomentDown,
    BothUp,
    Unchanged,
}

fn change(row: &RmsRow) -> (Change, Option<f64>) {
    let (u, b) = (row.unbalanced, row.balanced);
    let pct = (u > 0.0).then(|| (b - u) / u * 100.0);
    let scale = u.abs().max(b.abs()).max(f64::MIN_POSITIVE);
    let c = if (b - u).abs() <= UNCHANGED * scale {
        Change::Unchanged
    } else if b > u {
        Change::Rose
    } else {
        Change::Fell
    };
    (c, pct)
}

impl Trade {
    pub fn of(table: &Components<RmsRow>) -> Trade {
        let (force, force_change_pct) = change(&table.F);
        let (moment, moment_change_pct) = change(&table.T);
        let summary = match (force, moment) {
            (Change::Unchanged, Change::Unchanged) => TradeSummary::Unchanged,
            (Change::Rose, Change::Rose) => TradeSummary::BothUp,
            (Change::Rose, _) => TradeSummary::ForceUpMomentDown,
            (_, Change::Rose) => TradeSummary::ForceDownMomentUp,
            _ => TradeSummary::BothDown,
        };
        Trade {
            force,
            moment,
            force_change_pct,
            moment_change_pct,
            summary,
        }
    }

    /// Per profile, from the RMS tables.
    pub fn per_profile(rms: &PerProfile<Components<RmsRow>>) -> PerProfile<Trade> {
        rms.map(Trade::of)
    }
}
