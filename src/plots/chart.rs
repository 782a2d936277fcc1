//! What every plot shares: the SVG document, the panel of line series with labelled
//! axes, ranges, tick labels and colours.
//!
//! Conventions the tests rely on: every data series is one `<polyline>` of stroke width
//! [`SERIES_WIDTH`]; axes, ticks and markers are thinner; legend entries are colour
//! swatches (`<rect>`), not lines.

use super::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;

pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
pub type DrawResult = Result<(), DrawingAreaErrorKind<std::io::Error>>;

/// Stroke width of data series (px).
pub const SERIES_WIDTH: u32 = 2;
pub const FONT: &str = "sans-serif";

/// One colour per case, the same in every plot.
pub const UNBALANCED: RGBColor = RGBColor(214, 39, 40);
pub const BALANCED: RGBColor = RGBColor(31, 119, 180);
pub const CS_BALANCED: RGBColor = RGBColor(44, 160, 44);
pub const MARKER: RGBColor = RGBColor(110, 110, 110);
pub const GRID: RGBColor = RGBColor(225, 225, 225);

/// Distinct colours for series without a case (outputs, modes, orders).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

pub fn palette(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The colour and legend label of a response or trace case.
pub fn case_style(case: crate::domain::Case) -> (RGBColor, &'static str) {
    use crate::domain::Case;
    match case {
        Case::Unbalanced => (UNBALANCED, "unbalanced"),
        Case::Balanced => (BALANCED, "balanced"),
        Case::CsBalanced => (CS_BALANCED, "CS-balanced"),
    }
}

/// A finished SVG document: white background, the caption on top, `draw` fills the rest.
pub fn document(
    size: (u32, u32),
    caption: &str,
    draw: impl FnOnce(&Area) -> DrawResult,
) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let drawn = (|| {
            root.fill(&WHITE)?;
            let body = root.titled(caption, (FONT, 20))?;
            draw(&body)?;
            root.present()
        })();
        drawn.map_err(|e| PlotError::Draw(e.to_string()))?;
    }
    Ok(svg)
}

/// One line series: x and y of equal length (extra points of the longer are ignored);
/// non-finite points are left out.
pub struct Series<'a> {
    pub label: String,
    pub color: RGBColor,
    pub x: &'a [f64],
    pub y: &'a [f64],
}

/// A vertical marker line (a natural frequency) with its label.
pub struct Marker {
    pub x: f64,
    pub label: String,
}

/// A 2-D panel of line series.
pub struct Panel<'a> {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series<'a>>,
    pub markers: Vec<Marker>,
    /// Values below are drawn at this level (dB curves with −∞-like floors).
    pub y_floor: Option<f64>,
}

impl<'a> Panel<'a> {
    pub fn new(title: impl Into<String>, x_label: &str, y_label: impl Into<String>) -> Panel<'a> {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            markers: Vec::new(),
            y_floor: None,
        }
    }

    fn points(&self, s: &Series<'a>) -> Vec<(f64, f64)> {
        s.x.iter()
            .zip(s.y)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(&x, &y)| (x, self.y_floor.map_or(y, |f| y.max(f))))
            .collect()
    }

    pub fn draw(&self, area: &Area) -> DrawResult {
        let all: Vec<Vec<(f64, f64)>> = self.series.iter().map(|s| self.points(s)).collect();
        let (x0, x1) = extent(all.iter().flatten().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let (x0, x1) = padded(x0, x1, 0.0);
        let (y0, y1) = extent(all.iter().flatten().map(|p| p.1)).unwrap_or((0.0, 1.0));
        let (y0, y1) = padded(y0, y1, 0.06);
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, (FONT, 15))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let ticks = |v: &f64| tick(*v);
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_label_formatter(&ticks)
            .y_label_formatter(&ticks)
            .bold_line_style(GRID)
            .light_line_style(WHITE)
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 13))
            .draw()?;
        for m in self.markers.iter().filter(|m| (x0..=x1).contains(&m.x)) {
            chart.draw_series(DashedLineSeries::new(
                [(m.x, y0), (m.x, y1)],
                4,
                4,
                MARKER.stroke_width(1),
            ))?;
            chart.draw_series(std::iter::once(Text::new(
                m.label.clone(),
                (m.x, y1),
                (FONT, 11).into_font().color(&MARKER),
            )))?;
        }
        for (s, points) in self.series.iter().zip(all) {
            let color = s.color;
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(SERIES_WIDTH)))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled())
                });
        }
        if !self.series.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(MARKER)
                .label_font((FONT, 12))
                .draw()?;
        }
        Ok(())
    }
}

/// Panels stacked top to bottom, one per area.
pub fn stacked(area: &Area, panels: &[Panel]) -> DrawResult {
    let areas = area.split_evenly((panels.len().max(1), 1));
    for (panel, a) in panels.iter().zip(&areas) {
        panel.draw(a)?;
    }
    Ok(())
}

/// The least and greatest finite values.
pub fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// [lo, hi] widened by `fraction` of its span on each side; a single value gets a span
/// of 10 % of itself (or ±1 at zero), so that a flat series (Fz of a planar engine)
/// still has an axis.
pub fn padded(lo: f64, hi: f64, fraction: f64) -> (f64, f64) {
    let span = hi - lo;
    let scale = lo.abs().max(hi.abs());
    // NaN spans count as flat too.
    if span.partial_cmp(&(1e-12 * scale)) != Some(std::cmp::Ordering::Greater) {
        let half = if scale > 0.0 { 0.1 * scale } else { 1.0 };
        return (lo - half, hi + half);
    }
    (lo - fraction * span, hi + fraction * span)
}

/// A tick label with four significant digits at most: plain between 1e-3 and 1e5,
/// scientific outside (N·mm moments reach 1e7).
pub fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !v.is_finite() {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&a) {
        let text = format!("{v:.2e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        return format!("{}e{exponent}", trim_zeros(mantissa));
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    trim_zeros(&format!("{v:.decimals$}")).to_string()
}

fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// Natural frequencies as markers; modes within 0.1 % of each other share one
/// (the preset's three translational modes coincide).
pub fn frequency_markers(natural_hz: &[f64]) -> Vec<Marker> {
    let mut markers: Vec<(f64, Vec<usize>)> = Vec::new();
    for (i, &f) in natural_hz.iter().enumerate().filter(|(_, f)| f.is_finite()) {
        match markers
            .iter_mut()
            .find(|(g, _)| (g - f).abs() <= 1e-3 * f.abs())
        {
            Some((_, modes)) => modes.push(i + 1),
            None => markers.push((f, vec![i + 1])),
        }
    }
    markers
        .into_iter()
        .map(|(x, modes)| Marker {
            x,
            label: format!(
                "f{}",
                modes
                    .iter()
                    .map(usize::to_string)
                    .collect::<Vec<_>>()
                    .join(",")
            ),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_four_significant_digits_at_most() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(1.0), "1");
        assert_eq!(tick(0.5), "0.5");
        assert_eq!(tick(12.345), "12.35");
        assert_eq!(tick(-2500.0), "-2500");
        assert_eq!(tick(0.0012), "0.0012");
        assert_eq!(tick(8.0e6), "8e6");
        assert_eq!(tick(-1.25e6), "-1.25e6");
        assert_eq!(tick(2.5e-7), "2.5e-7");
    }

    #[test]
    fn padding_gives_a_flat_series_an_axis() {
        assert_eq!(padded(0.0, 0.0, 0.05), (-1.0, 1.0));
        assert_eq!(padded(10.0, 10.0, 0.05), (9.0, 11.0));
        assert_eq!(padded(0.0, 10.0, 0.1), (-1.0, 11.0));
        assert_eq!(
            extent([f64::NAN, 3.0, -1.0, f64::INFINITY]),
            Some((-1.0, 3.0))
        );
        assert_eq!(extent([f64::NAN]), None);
    }

    #[test]
    fn coincident_natural_frequencies_share_a_marker() {
        let m = frequency_markers(&[9.8, 18.7, 79.44690956868294, 79.44690956868294, 79.45]);
        let labels: Vec<&str> = m.iter().map(|m| m.label.as_str()).collect();
        assert_eq!(labels, ["f1", "f2", "f3,4,5"]);
    }
}
