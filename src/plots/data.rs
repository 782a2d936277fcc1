//! The parts of a stored result document (SPEC §5) that the plots draw, read with serde
//! so that any stored job renders: every section is optional, unknown fields are
//! skipped, and a `null` number (a non-finite value in the document) reads as NaN and
//! is left out of the drawing.

use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;

/// Numbers that may hold `null`.
fn numbers<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let raw: Vec<Option<f64>> = Deserialize::deserialize(d)?;
    Ok(raw.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

fn number_map<'de, D: Deserializer<'de>>(d: D) -> Result<BTreeMap<String, Vec<f64>>, D::Error> {
    let raw: BTreeMap<String, Vec<Option<f64>>> = Deserialize::deserialize(d)?;
    Ok(raw
        .into_iter()
        .map(|(k, v)| (k, v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect()))
        .collect())
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct PlotData {
    #[serde(default)]
    pub kind: Option<String>,
    /// Shaking-wrench traces per evaluation profile (`vs`, `cs`).
    #[serde(default)]
    pub traces: BTreeMap<String, ProfileTraces>,
    #[serde(default)]
    pub balance: Option<Balance>,
    #[serde(default)]
    pub modal: Option<Modal>,
    #[serde(default)]
    pub frf: Option<Frf>,
    #[serde(default)]
    pub critical_speeds: Option<CriticalSpeeds>,
    #[serde(default)]
    pub response: Option<Response>,
}

impl PlotData {
    pub fn from_json(text: &str) -> Result<PlotData, serde_json::Error> {
        serde_json::from_str(text)
    }

    /// The natural frequencies (Hz) in mode order: from the modal section, else from the
    /// FRF's Table 5.
    pub fn natural_frequencies_hz(&self) -> Vec<f64> {
        match (&self.modal, &self.frf) {
            (Some(m), _) if !m.modes.is_empty() => m.modes.iter().map(|m| m.frequency_hz).collect(),
            (_, Some(f)) => f.table.iter().map(|r| r.modal_hz).collect(),
            _ => Vec::new(),
        }
    }
}

/// `traces.{vs,cs}`: components `Fx Fy Fz` (N), `Tx Ty Tz` (N·mm), decimated.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct ProfileTraces {
    #[serde(default, deserialize_with = "numbers")]
    pub time_s: Vec<f64>,
    #[serde(default, deserialize_with = "number_map")]
    pub unbalanced: BTreeMap<String, Vec<f64>>,
    #[serde(default, deserialize_with = "number_map")]
    pub balanced: BTreeMap<String, Vec<f64>>,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Balance {
    #[serde(default)]
    pub mode: Option<String>,
    #[serde(default)]
    pub objective: Objective,
    #[serde(default)]
    pub solver: Solver,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Objective {
    #[serde(default)]
    pub normalize: Option<String>,
    #[serde(default)]
    pub certified_optimum: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Solver {
    #[serde(default)]
    pub method: Option<String>,
    /// Iterations run; the history records improvements only.
    #[serde(default)]
    pub iterations: Option<f64>,
    #[serde(default)]
    pub history: Vec<HistoryPoint>,
}

/// Best objective after an iteration.
#[derive(Debug, Clone, Deserialize)]
pub struct HistoryPoint {
    pub iteration: f64,
    pub objective: Option<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Modal {
    #[serde(default)]
    pub modes: Vec<Mode>,
    /// Absent in results stored before it was added.
    #[serde(default)]
    pub mount_positions_mm: Vec<[f64; 3]>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Mode {
    pub frequency_hz: f64,
    /// Mass-normalised shape [δx, δy, δz (m/√kg), θx, θy, θz (rad/√kg)] at the centre
    /// of gravity.
    pub shape: [f64; 6],
    #[serde(default)]
    pub dominant: Option<String>,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Frf {
    #[serde(default, deserialize_with = "numbers")]
    pub frequencies_hz: Vec<f64>,
    /// `Yx`, `Yy`, `Yz`: magnitude (dB re 1 (m/s)/N) and phase (°).
    #[serde(default)]
    pub outputs: BTreeMap<String, FrfOutput>,
    #[serde(default)]
    pub table: Vec<FrfTableRow>,
    #[serde(default)]
    pub participation: Option<Participation>,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct FrfOutput {
    #[serde(default, deserialize_with = "numbers")]
    pub magnitude_db: Vec<f64>,
    #[serde(default, deserialize_with = "numbers")]
    pub phase_deg: Vec<f64>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct FrfTableRow {
    pub modal_hz: f64,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Participation {
    pub output: String,
    #[serde(default)]
    pub modes: Vec<ParticipationCurve>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct ParticipationCurve {
    pub mode: usize,
    #[serde(default, deserialize_with = "numbers")]
    pub magnitude_db: Vec<f64>,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct CriticalSpeeds {
    pub rpm_range: [f64; 2],
    pub max_order: u32,
    #[serde(default)]
    pub margin_pct: Option<f64>,
    #[serde(default)]
    pub crossings: Vec<Crossing>,
    #[serde(default)]
    pub safe_bands_rpm: Vec<[f64; 2]>,
}

/// order·rpm/60 = f_n of mode `mode` (1-based).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct Crossing {
    pub order: u32,
    pub mode: usize,
    pub rpm: f64,
}

/// `response`: the cases in the order they are drawn.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct Response {
    #[serde(default)]
    pub unbalanced: Option<Case>,
    #[serde(default)]
    pub balanced: Option<Case>,
    #[serde(default)]
    pub cs_balanced: Option<Case>,
}

impl Response {
    /// (case name, case) for every case present.
    pub fn cases(&self) -> Vec<(&'static str, &Case)> {
        [
            ("unbalanced", &self.unbalanced),
            ("balanced", &self.balanced),
            ("cs_balanced", &self.cs_balanced),
        ]
        .into_iter()
        .filter_map(|(name, case)| case.as_ref().map(|c| (name, c)))
        .collect()
    }
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Case {
    #[serde(default)]
    pub traces: Option<CaseTraces>,
    #[serde(default)]
    pub spectrum: Option<Spectrum>,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct CaseTraces {
    #[serde(default, deserialize_with = "numbers")]
    pub time_s: Vec<f64>,
    #[serde(default)]
    pub velocity_mm_s: Axes,
}

#[derive(Debug, Clone, Default, Deserialize)]
pub struct Spectrum {
    #[serde(default, deserialize_with = "numbers")]
    pub frequencies_hz: Vec<f64>,
    #[serde(default)]
    pub amplitude_mm_s: Axes,
}

/// One series per engine axis.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct Axes {
    #[serde(default, deserialize_with = "numbers")]
    pub x: Vec<f64>,
    #[serde(default, deserialize_with = "numbers")]
    pub y: Vec<f64>,
    #[serde(default, deserialize_with = "numbers")]
    pub z: Vec<f64>,
}

impl Axes {
    pub fn by_axis(&self) -> [(&'static str, &[f64]); 3] {
        [("x", &self.x), ("y", &self.y), ("z", &self.z)]
    }
}
