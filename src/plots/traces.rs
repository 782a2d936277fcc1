//! Time traces and spectra, three stacked panels each: the shaking forces and moments
//! (paper Figs. 3–4), the centre of gravity's velocities (Figs. 8, 11) and their
//! amplitude spectra (Fig. 10).

use super::chart::{self, Panel, Series};
use super::{PlotError, Profile, natural_frequencies_hz, response_cases};
use crate::domain::{Axis, Case, Component};
use crate::report::{
    Extrema, ResponseCase, ResponseExtrema, ResponseTraces, ResultDocument, Traces, Xyz,
};

/// Which wrench part: forces `Fx Fy Fz` in N or moments `Tx Ty Tz` in N·mm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrench {
    Forces,
    Moments,
}

impl Wrench {
    fn components(self) -> ([(Component, &'static str); 3], &'static str) {
        match self {
            Wrench::Forces => (
                [
                    (Component::Fx, "Fx"),
                    (Component::Fy, "Fy"),
                    (Component::Fz, "Fz"),
                ],
                "N",
            ),
            Wrench::Moments => (
                [
                    (Component::Tx, "Tx"),
                    (Component::Ty, "Ty"),
                    (Component::Tz, "Tz"),
                ],
                "N·mm",
            ),
        }
    }
}

pub fn profile_traces(data: &ResultDocument, profile: Profile) -> Result<&Traces, PlotError> {
    data.traces
        .as_ref()
        .map(|t| t.get(profile))
        .filter(|t| !t.time_s.is_empty())
        .ok_or_else(|| {
            PlotError::Missing(format!(
                "the result has no shaking-wrench traces for the {} profile{}",
                profile.as_str(),
                if data.traces.is_none() {
                    " (the job was run with `traces: false`, or its kind has none)"
                } else {
                    ""
                }
            ))
        })
}

/// Unbalanced and balanced, per component: 2 series in each of 3 panels.
pub fn wrench(
    data: &ResultDocument,
    which: Wrench,
    profile: Profile,
    size: (u32, u32),
) -> Result<String, PlotError> {
    let traces = profile_traces(data, profile)?;
    let (components, unit) = which.components();
    let panels: Vec<Panel> = components
        .iter()
        .map(|&(c, name)| {
            let mut panel = Panel::new(name, "Time (s)", format!("{name} ({unit})"));
            for case in [Case::Unbalanced, Case::Balanced] {
                let (color, label) = chart::case_style(case);
                let (strided, extrema) = match case {
                    Case::Unbalanced => (
                        &traces.unbalanced,
                        traces.extrema.as_ref().map(|e| &e.unbalanced),
                    ),
                    _ => (
                        &traces.balanced,
                        traces.extrema.as_ref().map(|e| &e.balanced),
                    ),
                };
                // The series decimated by their extremes when the result has them: every
                // peak the stride of `time_s` steps over is drawn.
                let (x, y) = match extrema.map(|e| e.get(c)) {
                    Some(e) => (&e.time_s, &e.values),
                    None => (&traces.time_s, strided.get(c)),
                };
                panel.series.push(Series {
                    label: label.into(),
                    color,
                    x,
                    y,
                });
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
        profile.as_str().to_uppercase()
    );
    let (panels, omitted) = chart::without_flat(panels);
    let caption = chart::noting_omitted(&caption, &omitted);
    chart::document(size, &caption, |area| chart::stacked(area, &panels))
}

fn cases<'a>(
    data: &'a ResultDocument,
    what: &str,
) -> Result<Vec<(Case, &'a ResponseCase)>, PlotError> {
    let cases = response_cases(data);
    if cases.is_empty() {
        return Err(PlotError::Missing(format!(
            "the result has no {what} (analysis.response was off)"
        )));
    }
    Ok(cases)
}

pub fn check_velocity(data: &ResultDocument) -> Result<(), PlotError> {
    cases(data, "velocity traces").map(|_| ())
}

pub fn check_spectrum(data: &ResultDocument) -> Result<(), PlotError> {
    cases(data, "velocity spectra").map(|_| ())
}

fn by_axis<T>(v: &Xyz<T>, axis: Axis) -> &T {
    match axis {
        Axis::X => &v.x,
        Axis::Y => &v.y,
        Axis::Z => &v.z,
    }
}

/// A case's series to draw: per axis its x and y values.
type AxisSeries<'a> = (Case, Xyz<(&'a [f64], &'a [f64])>);

/// Series on one shared x axis.
fn shared<'a>(x: &'a [f64], values: &'a Xyz<Vec<f64>>) -> Xyz<(&'a [f64], &'a [f64])> {
    Xyz::from_array([Axis::X, Axis::Y, Axis::Z].map(|a| (x, by_axis(values, a).as_slice())))
}

/// A response case's per-axis series: decimated by their extremes, each at its own times,
/// when the result has them (every peak the stride steps over is drawn), else strided.
fn traced<'a>(
    c: &'a ResponseCase,
    extrema: impl Fn(&'a ResponseExtrema) -> &'a Xyz<Extrema>,
    strided: impl Fn(&'a ResponseTraces) -> &'a Xyz<Vec<f64>>,
) -> Xyz<(&'a [f64], &'a [f64])> {
    match c.traces.extrema.as_ref().map(extrema) {
        Some(e) => Xyz::from_array([Axis::X, Axis::Y, Axis::Z].map(|a| {
            let s = by_axis(e, a);
            (s.time_s.as_slice(), s.values.as_slice())
        })),
        None => shared(&c.traces.time_s, strided(&c.traces)),
    }
}

/// One panel per engine axis, one series per response case.
fn axis_panels<'a>(
    cases: &[AxisSeries<'a>],
    x_label: &str,
    y_label: impl Fn(&str) -> String,
    natural_hz: &[f64],
) -> Vec<Panel<'a>> {
    [(Axis::X, "x"), (Axis::Y, "y"), (Axis::Z, "z")]
        .into_iter()
        .map(|(axis, name)| {
            let mut panel = Panel::new(format!("Y{name}"), x_label, y_label(name));
            panel.markers = chart::frequency_markers(natural_hz);
            for (case, series) in cases {
                let (color, label) = chart::case_style(*case);
                let &(x, y) = by_axis(series, axis);
                panel.series.push(Series {
                    label: label.into(),
                    color,
                    x,
                    y,
                });
            }
            panel
        })
        .collect()
}

/// Y_x, Y_y, Y_z of the centre of gravity against time, one series per response case.
pub fn velocity(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let cases: Vec<_> = cases(data, "velocity traces")?
        .into_iter()
        .map(|(case, c)| (case, traced(c, |e| &e.velocity_mm_s, |t| &t.velocity_mm_s)))
        .collect();
    let panels = axis_panels(&cases, "Time (s)", |a| format!("Velocity Y{a} (mm/s)"), &[]);
    let (panels, omitted) = chart::without_flat(panels);
    let caption = chart::noting_omitted("Velocity response of the centre of gravity", &omitted);
    chart::document(size, &caption, |area| chart::stacked(area, &panels))
}

/// Amplitude spectra of the steady-state velocities, natural frequencies marked.
pub fn spectrum(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let cases: Vec<_> = cases(data, "velocity spectra")?
        .into_iter()
        .map(|(case, c)| {
            (
                case,
                shared(&c.spectrum.frequencies_hz, &c.spectrum.amplitude_mm_s),
            )
        })
        .collect();
    let natural = natural_frequencies_hz(data);
    let panels = axis_panels(
        &cases,
        "Frequency (Hz)",
        |a| format!("Amplitude |Y{a}| (mm/s)"),
        &natural,
    );
    let (panels, omitted) = chart::without_flat(panels);
    let caption = chart::noting_omitted("Velocity amplitude spectra (steady state)", &omitted);
    chart::document(size, &caption, |area| chart::stacked(area, &panels))
}

/// θx, θy, θz of the block against time, one series per response case.
pub fn angular_velocity(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let cases: Vec<_> = cases(data, "angular velocity traces")?
        .into_iter()
        .map(|(case, c)| {
            let series = traced(
                c,
                |e| &e.angular_velocity_rad_s,
                |t| &t.angular_velocity_rad_s,
            );
            (case, series)
        })
        .collect();
    let panels: Vec<Panel> = axis_panels(&cases, "Time (s)", |a| format!("θ{a} (rad/s)"), &[])
        .into_iter()
        .zip(["θx", "θy", "θz"])
        .map(|(mut p, name)| {
            p.title = name.into();
            p
        })
        .collect();
    let (panels, omitted) = chart::without_flat(panels);
    let caption = chart::noting_omitted("Angular velocity of the block", &omitted);
    chart::document(size, &caption, |area| chart::stacked(area, &panels))
}

/// |f| each mount transmits to the ground against time: one panel per mount, one series
/// per response case.
pub fn mount_forces(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let cases = cases(data, "mount force traces")?;
    let mounts = cases
        .iter()
        .map(|(_, c)| c.traces.mount_force_n.len())
        .min()
        .unwrap_or(0);
    let panels: Vec<Panel> = (0..mounts)
        .map(|m| {
            let mut panel = Panel::new(format!("Mount {}", m + 1), "Time (s)", "|f| (N)");
            for &(case, c) in &cases {
                let (color, label) = chart::case_style(case);
                let (x, y) = match c
                    .traces
                    .extrema
                    .as_ref()
                    .and_then(|e| e.mount_force_n.get(m))
                {
                    Some(e) => (&e.time_s, &e.values),
                    None => (&c.traces.time_s, &c.traces.mount_force_n[m]),
                };
                panel.series.push(Series {
                    label: label.into(),
                    color,
                    x,
                    y,
                });
            }
            panel
        })
        .collect();
    let (panels, omitted) = chart::without_flat(panels);
    let caption = chart::noting_omitted("Force each mount transmits to the ground", &omitted);
    chart::document(size, &caption, |area| chart::stacked(area, &panels))
}
