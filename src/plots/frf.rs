//! The driving-point mobility (paper Fig. 6) and the modes' participation in one of its
//! outputs (Fig. 7).

use super::chart::{self, Panel, Series};
use super::{PlotError, natural_frequencies_hz};
use crate::domain::Output;
use crate::report::{FrfSection, Participation, ResultDocument};

fn output_name(output: Output) -> &'static str {
    match output {
        Output::Yx => "Yx",
        Output::Yy => "Yy",
        Output::Yz => "Yz",
    }
}

fn frf(data: &ResultDocument) -> Result<&FrfSection, PlotError> {
    data.frf
        .as_ref()
        .filter(|f| !f.frequencies_hz.is_empty())
        .ok_or_else(|| PlotError::Missing("the result has no FRF (analysis.frf was off)".into()))
}

pub fn check_frf(data: &ResultDocument) -> Result<(), PlotError> {
    frf(data).map(|_| ())
}

/// Magnitude (dB re 1 (m/s)/N) and phase (°) of Yx, Yy, Yz: 3 series in each of two
/// panels, the natural frequencies marked.
pub fn mobility(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let frf = frf(data)?;
    let markers = || chart::frequency_markers(&natural_frequencies_hz(data));
    let mut magnitude = Panel::new(
        "Magnitude",
        "Frequency (Hz)",
        "Mobility |Y| (dB re 1 (m/s)/N)",
    );
    let mut phase = Panel::new("Phase", "Frequency (Hz)", "Phase (°)");
    magnitude.markers = markers();
    phase.markers = markers();
    for (i, output) in Output::ALL.into_iter().enumerate() {
        let (name, output) = (output_name(output), frf.outputs.get(output));
        let color = chart::palette(i);
        magnitude.series.push(Series {
            label: name.into(),
            color,
            x: &frf.frequencies_hz,
            y: &output.magnitude_db,
        });
        phase.series.push(Series {
            label: name.into(),
            color,
            x: &frf.frequencies_hz,
            y: &output.phase_deg,
        });
    }
    chart::document(
        size,
        "Driving-point mobility: magnitude and phase",
        |area| chart::stacked(area, &[magnitude, phase]),
    )
}

/// How far below the highest curve the participation axis reaches (dB): a mode that
/// stays below it everywhere does not participate in the output and is not drawn.
pub const PARTICIPATION_RANGE_DB: f64 = 120.0;

fn participation_parts(data: &ResultDocument) -> Result<(&FrfSection, &Participation), PlotError> {
    let frf = frf(data)?;
    let p = Some(&frf.participation)
        .filter(|p| !p.modes.is_empty())
        .ok_or_else(|| PlotError::Missing("the result has no modal participation".into()))?;
    Ok((frf, p))
}

pub fn check_participation(data: &ResultDocument) -> Result<(), PlotError> {
    participation_parts(data).map(|_| ())
}

/// The chosen output's magnitude and every participating mode's |Y^r| (dB).
pub fn participation(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let (frf, p) = participation_parts(data)?;
    let total = Some(frf.outputs.get(p.output).magnitude_db.as_slice());
    let name = output_name(p.output);
    let top = chart::extent(
        p.modes
            .iter()
            .flat_map(|m| m.magnitude_db.iter().copied())
            .chain(total.into_iter().flatten().copied()),
    )
    .map_or(0.0, |(_, hi)| hi);
    let floor = top - PARTICIPATION_RANGE_DB;
    let mut panel = Panel::new(
        format!("Mode participation in {name}"),
        "Frequency (Hz)",
        format!("|{name}| (dB re 1 (m/s)/N)"),
    );
    panel.y_floor = Some(floor);
    if let Some(y) = total {
        panel.series.push(Series {
            label: format!("{name} (all modes)"),
            color: plotters::style::BLACK,
            x: &frf.frequencies_hz,
            y,
        });
    }
    for m in &p.modes {
        let participates = m.magnitude_db.iter().any(|v| v.is_finite() && *v > floor);
        if participates {
            panel.series.push(Series {
                label: format!("mode {}", m.mode),
                color: chart::palette(m.mode.saturating_sub(1)),
                x: &frf.frequencies_hz,
                y: &m.magnitude_db,
            });
        }
    }
    let caption = format!("Modal participation in the mobility {name}");
    chart::document(size, &caption, |area| panel.draw(area))
}
