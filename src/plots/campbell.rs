//! The Campbell diagram: excitation frequency k·n/60 (Hz) of every order k against the
//! crank speed n (rpm), the natural frequencies as horizontal lines, the critical speeds
//! (order·rpm/60 = f_n) circled and the speed bands free of any order within the margin
//! of any natural frequency shaded.

use super::PlotError;
use super::chart::{self, FONT, SERIES_WIDTH};
use super::natural_frequencies_hz;
use crate::report::{CriticalSpeedsSection as CriticalSpeeds, ResultDocument};
use plotters::prelude::*;

/// Where everything sits, in (rpm, Hz).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    pub rpm_range: (f64, f64),
    /// Top of the frequency axis (Hz).
    pub f_top: f64,
    /// Per order: the line from (rpm0, f0) to (rpm1, f1), cut at the top of the axis.
    pub order_lines: Vec<(u32, [(f64, f64); 2])>,
    /// Per mode: its natural frequency (Hz).
    pub natural_hz: Vec<f64>,
    /// Per crossing: (order, mode, rpm, Hz).
    pub crossings: Vec<(u32, usize, f64, f64)>,
    pub safe_bands: Vec<(f64, f64)>,
}

/// The diagram's geometry. The frequency axis reaches 25 % above the highest natural
/// frequency; each order line is cut where it leaves the axis.
pub fn geometry(cs: &CriticalSpeeds, natural_hz: &[f64]) -> Geometry {
    let (rpm0, rpm1) = (cs.rpm_range[0], cs.rpm_range[1]);
    let f_max = chart::extent(natural_hz.iter().copied()).map_or(0.0, |(_, hi)| hi);
    let f_top = if f_max > 0.0 {
        1.25 * f_max
    } else {
        f64::from(cs.max_order.max(1)) * rpm1 / 60.0
    };
    let order_lines = (1..=cs.max_order)
        .map(|k| {
            let order = f64::from(k);
            let end = rpm1.min(f_top * 60.0 / order);
            (k, [(rpm0, order * rpm0 / 60.0), (end, order * end / 60.0)])
        })
        .collect();
    let crossings = cs
        .crossings
        .iter()
        .map(|c| (c.order, c.mode, c.rpm, f64::from(c.order) * c.rpm / 60.0))
        .collect();
    Geometry {
        rpm_range: (rpm0, rpm1),
        f_top,
        order_lines,
        natural_hz: natural_hz.to_vec(),
        crossings,
        safe_bands: cs.safe_bands_rpm.iter().map(|b| (b[0], b[1])).collect(),
    }
}

fn parts(data: &ResultDocument) -> Result<(&CriticalSpeeds, Vec<f64>), PlotError> {
    let cs = data.critical_speeds.as_ref().ok_or_else(|| {
        PlotError::Missing(
            "the result has no critical speeds (analysis.critical_speeds was off)".into(),
        )
    })?;
    let natural = natural_frequencies_hz(data);
    if natural.is_empty()
        || cs.rpm_range[1].partial_cmp(&cs.rpm_range[0]) != Some(std::cmp::Ordering::Greater)
    {
        return Err(PlotError::Missing(
            "the result has no natural frequencies or speed range to draw against".into(),
        ));
    }
    Ok((cs, natural))
}

pub fn check(data: &ResultDocument) -> Result<(), PlotError> {
    parts(data).map(|_| ())
}

const SAFE: RGBColor = RGBColor(160, 220, 160);

/// One series per order and per natural frequency; a circle per critical speed; a
/// shaded rectangle per safe band.
pub fn campbell(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let (cs, natural) = parts(data)?;
    let g = geometry(cs, &natural);
    let margin = cs.margin_pct;
    chart::document(size, "Campbell diagram", |area| {
        let (rpm0, rpm1) = g.rpm_range;
        let mut entries = vec![("safe band".to_string(), SAFE)];
        entries.extend(g.natural_hz.iter().enumerate().map(|(mode, &f)| {
            (
                format!("f{} = {} Hz", mode + 1, chart::tick(f)),
                chart::palette(mode),
            )
        }));
        let title = format!(
            "Excitation orders against natural frequencies; shaded: safe bands (±{margin} %)"
        );
        let area = chart::legend_strip(area, Some(&title), &entries)?;
        let (width, height) = area.dim_in_pixel();
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            // Room on the right for the order labels at the lines' ends.
            .margin_right(36)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d(rpm0..rpm1, 0.0..g.f_top)?;
        let ticks = |v: &f64| chart::tick(*v);
        chart
            .configure_mesh()
            .x_desc("Crank speed (rpm)")
            .y_desc("Frequency (Hz)")
            .x_labels(chart::x_tick_count(width, rpm0, rpm1))
            .y_labels(chart::y_tick_count(height))
            .x_label_formatter(&ticks)
            .y_label_formatter(&ticks)
            .bold_line_style(chart::GRID)
            .light_line_style(WHITE)
            .label_style((FONT, chart::font(chart::TICK_FONT)))
            .axis_desc_style((FONT, chart::font(chart::AXIS_FONT)))
            .draw()?;
        chart.draw_series(
            g.safe_bands
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, 0.0), (b, g.f_top)], SAFE.mix(0.45).filled())),
        )?;
        for (mode, &f) in g.natural_hz.iter().enumerate() {
            chart.draw_series(LineSeries::new(
                [(rpm0, f), (rpm1, f)],
                chart::palette(mode).stroke_width(SERIES_WIDTH),
            ))?;
        }
        for &(k, [start, end]) in &g.order_lines {
            chart.draw_series(LineSeries::new(
                [start, end],
                BLACK.stroke_width(SERIES_WIDTH),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("{k}×"),
                end,
                (FONT, chart::font(chart::TICK_FONT)).into_font(),
            )))?;
        }
        chart.draw_series(
            g.crossings
                .iter()
                .map(|&(_, _, rpm, f)| Circle::new((rpm, f), 4, RED.stroke_width(1))),
        )?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::Crossing;

    fn speeds() -> (CriticalSpeeds, Vec<f64>) {
        let natural = vec![10.0, 25.0, 40.0];
        let crossings = (1..=3u32)
            .flat_map(|k| {
                natural.iter().enumerate().map(move |(i, f)| Crossing {
                    order: k,
                    mode: i + 1,
                    rpm: 60.0 * f / f64::from(k),
                })
            })
            .filter(|c| c.rpm <= 3000.0)
            .collect();
        let cs = CriticalSpeeds {
            rpm_range: [0.0, 3000.0],
            max_order: 3,
            margin_pct: 10.0,
            crossings,
            safe_bands_rpm: vec![[700.0, 900.0]],
        };
        (cs, natural)
    }

    #[test]
    fn crossings_sit_on_their_order_line_at_the_natural_frequency() {
        let (cs, natural) = speeds();
        let g = geometry(&cs, &natural);
        assert_eq!(g.crossings.len(), cs.crossings.len());
        for &(k, mode, rpm, f) in &g.crossings {
            // order·rpm/60 = f_n, up to rounding of the division that made rpm.
            assert!((f - natural[mode - 1]).abs() < 1e-12 * natural[mode - 1]);
            let (_, [(r0, f0), (r1, f1)]) = g.order_lines[k as usize - 1];
            let on_line = f0 + (f1 - f0) * (rpm - r0) / (r1 - r0);
            assert!((on_line - f).abs() < 1e-9 * f, "order {k} at {rpm} rpm");
            assert!(
                (r0..=r1).contains(&rpm),
                "inside the drawn part of the line"
            );
        }
    }

    #[test]
    fn order_lines_are_cut_at_the_top_of_the_axis() {
        let (cs, natural) = speeds();
        let g = geometry(&cs, &natural);
        assert_eq!(g.f_top, 50.0);
        // 1×: 3000 rpm is 50 Hz, just the top; 3×: leaves the axis at 1000 rpm.
        assert_eq!(g.order_lines[0].1[1], (3000.0, 50.0));
        assert_eq!(g.order_lines[2].1[1], (1000.0, 50.0));
        assert!(g.order_lines.iter().all(|(_, [a, _])| *a == (0.0, 0.0)));
    }
}
