//! Time traces and spectra, three stacked panels each: the shaking forces and moments
//! (paper Figs. 3–4), the centre of gravity's velocities (Figs. 8, 11) and their
//! amplitude spectra (Fig. 10).

use super::chart::{self, Panel, Series};
use super::data::{Case, PlotData, ProfileTraces};
use super::{PlotError, Profile};

/// Which wrench part: forces `Fx Fy Fz` in N or moments `Tx Ty Tz` in N·mm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrench {
    Forces,
    Moments,
}

impl Wrench {
    fn components(self) -> ([&'static str; 3], &'static str) {
        match self {
            Wrench::Forces => (["Fx", "Fy", "Fz"], "N"),
            Wrench::Moments => (["Tx", "Ty", "Tz"], "N·mm"),
        }
    }
}

pub fn profile_traces(data: &PlotData, profile: Profile) -> Result<&ProfileTraces, PlotError> {
    data.traces
        .get(profile.key())
        .filter(|t| !t.time_s.is_empty())
        .ok_or_else(|| {
            PlotError::Missing(format!(
                "the result has no shaking-wrench traces for the {} profile",
                profile.key()
            ))
        })
}

/// Unbalanced and balanced, per component: 2 series in each of 3 panels.
pub fn wrench(
    data: &PlotData,
    which: Wrench,
    profile: Profile,
    size: (u32, u32),
) -> Result<String, PlotError> {
    let traces = profile_traces(data, profile)?;
    let (components, unit) = which.components();
    let panels: Vec<Panel> = components
        .iter()
        .map(|&c| {
            let mut panel = Panel::new(c, "Time (s)", format!("{c} ({unit})"));
            for (case, values) in [
                ("unbalanced", &traces.unbalanced),
                ("balanced", &traces.balanced),
            ] {
                if let Some(y) = values.get(c) {
                    let (color, label) = chart::case_style(case);
                    panel.series.push(Series {
                        label: label.into(),
                        color,
                        x: &traces.time_s,
                        y,
                    });
                }
            }
            panel
        })
        .collect();
    let what = match which {
        Wrench::Forces => "Shaking forces",
        Wrench::Moments => "Shaking moments",
    };
    let caption = format!(
        "{what}, unbalanced vs balanced ({} profile)",
        profile.key().to_uppercase()
    );
    chart::document(size, &caption, |area| chart::stacked(area, &panels))
}

fn cases_with<'a, T>(
    data: &'a PlotData,
    part: impl Fn(&'a Case) -> Option<&'a T>,
    what: &str,
) -> Result<Vec<(&'static str, &'a T)>, PlotError> {
    let cases: Vec<(&'static str, &T)> = data
        .response
        .iter()
        .flat_map(|r| r.cases())
        .filter_map(|(name, case)| part(case).map(|p| (name, p)))
        .collect();
    if cases.is_empty() {
        return Err(PlotError::Missing(format!(
            "the result has no {what} (analysis.response was off)"
        )));
    }
    Ok(cases)
}

pub fn check_velocity(data: &PlotData) -> Result<(), PlotError> {
    cases_with(data, |c| c.traces.as_ref(), "velocity traces").map(|_| ())
}

pub fn check_spectrum(data: &PlotData) -> Result<(), PlotError> {
    cases_with(data, |c| c.spectrum.as_ref(), "velocity spectra").map(|_| ())
}

/// One panel per engine axis, one series per response case.
fn axis_panels<'a>(
    cases: &[(&'static str, &'a [f64], &'a super::data::Axes)],
    x_label: &str,
    y_label: impl Fn(&str) -> String,
    natural_hz: &[f64],
) -> Vec<Panel<'a>> {
    ["x", "y", "z"]
        .into_iter()
        .enumerate()
        .map(|(axis, name)| {
            let mut panel = Panel::new(format!("Y{name}"), x_label, y_label(name));
            panel.markers = chart::frequency_markers(natural_hz);
            for &(case, x, values) in cases {
                let (color, label) = chart::case_style(case);
                panel.series.push(Series {
                    label: label.into(),
                    color,
                    x,
                    y: values.by_axis()[axis].1,
                });
            }
            panel
        })
        .collect()
}

/// Y_x, Y_y, Y_z of the centre of gravity against time, one series per response case.
pub fn velocity(data: &PlotData, size: (u32, u32)) -> Result<String, PlotError> {
    let cases: Vec<_> = cases_with(data, |c| c.traces.as_ref(), "velocity traces")?
        .into_iter()
        .map(|(case, t)| (case, t.time_s.as_slice(), &t.velocity_mm_s))
        .collect();
    let panels = axis_panels(&cases, "Time (s)", |a| format!("Velocity Y{a} (mm/s)"), &[]);
    chart::document(size, "Velocity response of the centre of gravity", |area| {
        chart::stacked(area, &panels)
    })
}

/// Amplitude spectra of the steady-state velocities, natural frequencies marked.
pub fn spectrum(data: &PlotData, size: (u32, u32)) -> Result<String, PlotError> {
    let cases: Vec<_> = cases_with(data, |c| c.spectrum.as_ref(), "velocity spectra")?
        .into_iter()
        .map(|(case, s)| (case, s.frequencies_hz.as_slice(), &s.amplitude_mm_s))
        .collect();
    let natural = data.natural_frequencies_hz();
    let panels = axis_panels(
        &cases,
        "Frequency (Hz)",
        |a| format!("Amplitude |Y{a}| (mm/s)"),
        &natural,
    );
    chart::document(size, "Velocity amplitude spectra (steady state)", |area| {
        chart::stacked(area, &panels)
    })
}
