//! What every plot shares: the SVG document, the panel of line series with labelled
//! axes, ranges, tick labels and colours.
//!
//! Conventions the tests rely on: every data series is one `<polyline>` of stroke width
//! [`SERIES_WIDTH`]; axes, ticks and markers are thinner; legend entries are colour
//! swatches (`<rect>` of 14 × 10 px) with their labels, in a strip above the chart
//! ([`legend_strip`]) so that no legend covers data.

use super::PlotError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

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
            let body = titled(&root, caption)?;
            draw(&body)?;
            root.present()
        })();
        drawn.map_err(|e| PlotError::Draw(e.to_string()))?;
    }
    Ok(svg)
}

/// The caption centred on top, broken into lines that fit the width; the area below.
fn titled<'a>(
    area: &Area<'a>,
    caption: &str,
) -> Result<Area<'a>, DrawingAreaErrorKind<std::io::Error>> {
    let (width, _) = area.dim_in_pixel();
    let lines = wrap(caption, width.saturating_sub(2 * MARGIN), CAPTION_FONT);
    let line = CAPTION_FONT as i32 + 6;
    let (strip, rest) = area.split_vertically((lines.len() as i32 * line + 8) as u32);
    for (i, text) in lines.iter().enumerate() {
        strip.draw(&Text::new(
            text.clone(),
            (width as i32 / 2, 5 + i as i32 * line),
            TextStyle::from((FONT, font(CAPTION_FONT)).into_font())
                .pos(Pos::new(HPos::Center, VPos::Top)),
        ))?;
    }
    Ok(rest)
}

/// The largest text size up to `max_px` (and at least 8 px) at which `text` fits in
/// `width` px.
pub fn fitting_font(text: &str, width: u32, max_px: u32) -> u32 {
    (8..=max_px)
        .rev()
        .find(|&px| text_width(text.chars().count(), px) <= width)
        .unwrap_or(8)
}

/// `text` broken at spaces into lines of at most `width` px at `px` (by
/// [`text_width`]); a word longer than a line gets a line of its own.
pub fn wrap(text: &str, width: u32, px: u32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(last)
                if text_width(last.chars().count() + 1 + word.chars().count(), px) <= width =>
            {
                last.push(' ');
                last.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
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
        let entries: Vec<(String, RGBColor)> = self
            .series
            .iter()
            .map(|s| (s.label.clone(), s.color))
            .collect();
        let area = legend_strip(area, Some(&self.title), &entries)?;
        let (width, height) = area.dim_in_pixel();
        // One min/max pair per pixel column keeps every peak a denser series has.
        let buckets = width.saturating_sub(Y_LABEL_AREA + 2 * MARGIN) as usize;
        let all: Vec<Vec<(f64, f64)>> = self
            .series
            .iter()
            .map(|s| peak_preserving(&self.points(s), buckets))
            .collect();
        let (x0, x1) = extent(all.iter().flatten().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let (x0, x1) = padded(x0, x1, 0.0);
        let (y0, y1) = extent(all.iter().flatten().map(|p| p.1)).unwrap_or((0.0, 1.0));
        let (y0, y1) = padded(y0, y1, 0.06);
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let ticks = |v: &f64| tick(*v);
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .x_labels(x_tick_count(width, x0, x1))
            .y_labels(y_tick_count(height))
            .x_label_formatter(&ticks)
            .y_label_formatter(&ticks)
            .bold_line_style(GRID)
            .light_line_style(WHITE)
            .label_style((FONT, font(TICK_FONT)))
            .axis_desc_style((FONT, font(AXIS_FONT)))
            .draw()?;
        // Marker labels go in the first of three rows from the top where they do not
        // run into the previous label of that row; one that fits none is left out (its
        // line still shows).
        let plot_height = f64::from(chart.plotting_area().dim_in_pixel().1.max(1));
        let row_step = (y1 - y0) * f64::from(TICK_FONT + 4) / plot_height;
        let mut row_ends = [i32::MIN; 3];
        for m in self.markers.iter().filter(|m| (x0..=x1).contains(&m.x)) {
            chart.draw_series(DashedLineSeries::new(
                [(m.x, y0), (m.x, y1)],
                4,
                4,
                MARKER.stroke_width(1),
            ))?;
            let left = chart.backend_coord(&(m.x, y1)).0;
            let right = left + text_width(m.label.chars().count(), TICK_FONT) as i32;
            if let Some(row) = row_ends.iter().position(|&end| left > end + 4) {
                row_ends[row] = right;
                chart.draw_series(std::iter::once(Text::new(
                    m.label.clone(),
                    (m.x, y1 - row as f64 * row_step),
                    (FONT, font(TICK_FONT)).into_font().color(&MARKER),
                )))?;
            }
        }
        // The series of largest amplitude first: a smaller one drawn over it stays in
        // sight (a balanced moment that rose would otherwise hide the unbalanced one).
        let mut order: Vec<usize> = (0..all.len()).collect();
        order.sort_by(|&a, &b| amplitude(&all[b]).total_cmp(&amplitude(&all[a])));
        for i in order {
            let color = self.series[i].color;
            chart.draw_series(LineSeries::new(
                all[i].iter().copied(),
                color.mix(SERIES_OPACITY).stroke_width(SERIES_WIDTH),
            ))?;
        }
        Ok(())
    }

    /// Whether every series stays within rounding of zero, next to `scale` (the largest
    /// magnitude of the whole plot).
    pub fn is_flat(&self, scale: f64) -> bool {
        self.series
            .iter()
            .flat_map(|s| s.y.iter())
            .filter(|v| v.is_finite())
            .all(|v| v.abs() <= NOISE_FLOOR * scale)
    }

    /// The largest finite magnitude of its series.
    pub fn magnitude(&self) -> f64 {
        self.series
            .iter()
            .flat_map(|s| s.y.iter())
            .filter(|v| v.is_finite())
            .fold(0.0, |m, v| m.max(v.abs()))
    }
}

/// A value at most this fraction of the largest in its plot is rounding noise: the
/// wrench of a planar engine has Fz, Tx, Ty of about 1e-11 of its other components.
pub const NOISE_FLOOR: f64 = 1e-9;

/// Opacity of data series, so that crossings show both.
pub const SERIES_OPACITY: f64 = 0.9;
/// Text sizes (px at the drawn size): tick labels, axis titles, panel titles, legend
/// entries and the plot's caption.
pub const TICK_FONT: u32 = 13;
pub const AXIS_FONT: u32 = 14;
pub const TITLE_FONT: u32 = 15;
pub const LEGEND_FONT: u32 = 13;
pub const CAPTION_FONT: u32 = 18;

/// The size to ask plotters for so that the SVG's `font-size` is `px`: its SVG backend
/// writes a font's size divided by 1.24.
pub fn font(px: u32) -> f64 {
    f64::from(px) * 1.24
}
const MARGIN: u32 = 10;
const X_LABEL_AREA: u32 = 44;
const Y_LABEL_AREA: u32 = 80;

/// Width (px) a text of `chars` characters takes at `font` px in a sans-serif face, a
/// generous estimate (the browser lays the text out; digits are 0.55 em in common faces).
pub fn text_width(chars: usize, font: u32) -> u32 {
    (chars as f64 * 0.62 * font as f64).ceil() as u32
}

/// How many x tick labels fit in `width` px without touching: each takes the width of the
/// longest label this range can produce, plus a gap.
pub fn x_tick_count(width: u32, x0: f64, x1: f64) -> usize {
    let longest = [x0, x1, 0.5 * (x0 + x1), x1 - (x1 - x0) / 7.0]
        .iter()
        .map(|v| tick(*v).chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    let room = width.saturating_sub(Y_LABEL_AREA + 2 * MARGIN);
    let each = text_width(longest + 2, TICK_FONT) + 12;
    ((room / each.max(1)) as usize).clamp(2, 10)
}

/// How many y tick labels fit in `height` px, two text heights apart (at least 3, so
/// that a short panel still has a scale beside its zero).
pub fn y_tick_count(height: u32) -> usize {
    let room = height.saturating_sub(X_LABEL_AREA + 2 * MARGIN);
    ((room / (2 * TICK_FONT + 4)) as usize).clamp(3, 10)
}

/// The largest magnitude of a series' y values.
fn amplitude(points: &[(f64, f64)]) -> f64 {
    points.iter().fold(0.0, |m, p| m.max(p.1.abs()))
}

/// At most about `4 × buckets` points: per bucket of consecutive points, the first and
/// last and the least and greatest y, in order. A series of fewer points is returned as
/// it is. Peaks survive, where a stride would step over them.
pub fn peak_preserving(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if buckets < 2 || points.len() <= 4 * buckets {
        return points.to_vec();
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(4 * buckets);
    for chunk in points.chunks(per) {
        let lo = chunk
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
            .map_or(0, |(i, _)| i);
        let hi = chunk
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.1.total_cmp(&b.1.1))
            .map_or(0, |(i, _)| i);
        let mut picks = [0, lo, hi, chunk.len() - 1];
        picks.sort_unstable();
        let mut last = usize::MAX;
        for i in picks {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    }
    out
}

/// A strip above a chart with its title and a colour swatch and label per entry, laid out
/// in rows that fit the width; the area below it is returned. The legend thus never
/// covers data.
pub fn legend_strip<'a>(
    area: &Area<'a>,
    title: Option<&str>,
    entries: &[(String, RGBColor)],
) -> Result<Area<'a>, DrawingAreaErrorKind<std::io::Error>> {
    let (width, _) = area.dim_in_pixel();
    let line = LEGEND_FONT as i32 + 8;
    let right = width as i32 - MARGIN as i32;
    let mut items: Vec<(i32, i32, &str, RGBColor)> = Vec::new();
    let (mut x, mut y) = (MARGIN as i32, 0);
    let mut rows = 0;
    // The title's lines, the entries after its last one.
    let title_lines = title.map_or_else(Vec::new, |t| {
        wrap(t, width.saturating_sub(2 * MARGIN), TITLE_FONT)
    });
    if let Some(last) = title_lines.last() {
        rows = title_lines.len() as i32;
        y = (rows - 1) * line;
        x += text_width(last.chars().count(), TITLE_FONT) as i32 + 24;
    }
    for (label, color) in entries {
        let w = 14 + 6 + text_width(label.chars().count(), LEGEND_FONT) as i32 + 18;
        if rows == 0 || (x + w > right && x > MARGIN as i32) {
            if rows > 0 {
                y += line;
            }
            rows += 1;
            x = MARGIN as i32;
        }
        items.push((x, y, label, *color));
        x += w;
    }
    let height = (rows.max(1) * line + 6) as u32;
    let (strip, rest) = area.split_vertically(height);
    for (i, t) in title_lines.iter().enumerate() {
        strip.draw(&Text::new(
            t.clone(),
            (MARGIN as i32, 4 + i as i32 * line),
            (FONT, font(TITLE_FONT)).into_font().style(FontStyle::Bold),
        ))?;
    }
    for (x, y, label, color) in items {
        let mid = y + 4 + LEGEND_FONT as i32 / 2;
        strip.draw(&Rectangle::new(
            [(x, mid - 5), (x + 14, mid + 5)],
            color.filled(),
        ))?;
        strip.draw(&Text::new(
            label.to_string(),
            (x + 20, y + 4),
            (FONT, font(LEGEND_FONT)).into_font(),
        ))?;
    }
    Ok(rest)
}

/// Panels stacked top to bottom, one per area.
pub fn stacked(area: &Area, panels: &[Panel]) -> DrawResult {
    let areas = area.split_evenly((panels.len().max(1), 1));
    for (panel, a) in panels.iter().zip(&areas) {
        panel.draw(a)?;
    }
    Ok(())
}

/// The panels with something to show, and the titles of those left out because every
/// series in them is rounding noise next to the plot's largest value (Fz of a planar
/// engine). With nothing anywhere, all are kept.
pub fn without_flat(panels: Vec<Panel<'_>>) -> (Vec<Panel<'_>>, Vec<String>) {
    let scale = panels.iter().map(Panel::magnitude).fold(0.0, f64::max);
    if scale == 0.0 {
        return (panels, Vec::new());
    }
    let (flat, kept): (Vec<_>, Vec<_>) = panels.into_iter().partition(|p| p.is_flat(scale));
    (kept, flat.into_iter().map(|p| p.title).collect())
}

/// The caption with a note of the panels left out.
pub fn noting_omitted(caption: &str, omitted: &[String]) -> String {
    if omitted.is_empty() {
        return caption.to_string();
    }
    format!(
        "{caption}; {} ≈ 0 throughout, not drawn",
        omitted.join(", ")
    )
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
    fn decimation_keeps_every_peak_and_the_ends() {
        // A sine of 10 000 points with one spike: a stride of 20 would step over it.
        let points: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                let t = i as f64 * 1e-4;
                let spike = if i == 4_321 { 50.0 } else { 0.0 };
                (t, (2.0 * std::f64::consts::PI * 7.0 * t).sin() + spike)
            })
            .collect();
        let kept = peak_preserving(&points, 500);
        assert!(kept.len() <= 4 * 500, "{}", kept.len());
        assert_eq!(kept.first(), points.first());
        assert_eq!(kept.last(), points.last());
        assert!(kept.contains(&points[4_321]), "the spike survives");
        let lowest = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert!(kept.iter().any(|p| p.1 == lowest), "the trough survives");
        assert!(kept.windows(2).all(|w| w[0].0 < w[1].0), "in x order");
        // Few points: as they are.
        assert_eq!(peak_preserving(&points[..100], 500), points[..100].to_vec());
    }

    #[test]
    fn a_panel_of_rounding_noise_is_left_out() {
        fn panel<'a>(title: &str, y: &'a [f64]) -> Panel<'a> {
            let mut p = Panel::new(title, "t", "y");
            p.series.push(Series {
                label: "a".into(),
                color: BALANCED,
                x: &[0.0, 1.0, 2.0],
                y,
            });
            p
        }
        let big = [0.0, 1e4, -2e4];
        let noise = [1e-8, -3e-9, 0.0];
        let (kept, omitted) = without_flat(vec![panel("Fx", &big), panel("Fz", &noise)]);
        assert_eq!(kept.len(), 1);
        assert_eq!(omitted, ["Fz"]);
        assert_eq!(
            noting_omitted("Forces", &omitted),
            "Forces; Fz ≈ 0 throughout, not drawn"
        );
        // All zero: nothing to compare with, all kept.
        let (kept, omitted) = without_flat(vec![panel("Fz", &noise), panel("Tz", &noise)]);
        assert_eq!((kept.len(), omitted.len()), (2, 0));
    }

    #[test]
    fn long_titles_wrap_at_spaces_to_the_width() {
        let lines = wrap(
            "Shaking forces, unbalanced vs balanced (VS profile)",
            200,
            18,
        );
        assert!(lines.len() > 1, "{lines:?}");
        for l in &lines {
            assert!(
                text_width(l.chars().count(), 18) <= 200 || !l.contains(' '),
                "{l}"
            );
        }
        assert_eq!(
            lines.join(" "),
            "Shaking forces, unbalanced vs balanced (VS profile)"
        );
        assert_eq!(wrap("short", 200, 18), ["short"]);
    }

    #[test]
    fn tick_counts_leave_room_between_labels() {
        assert_eq!(x_tick_count(300, 0.0, 1.0), 2);
        assert!(x_tick_count(900, 0.0, 5000.0) >= 5);
        // Longer labels, fewer ticks.
        assert!(x_tick_count(400, 0.0, 2.5e6) < x_tick_count(400, 0.0, 5.0));
        assert_eq!(y_tick_count(100), 3);
        assert!(y_tick_count(600) >= 8);
    }

    #[test]
    fn coincident_natural_frequencies_share_a_marker() {
        let m = frequency_markers(&[9.8, 18.7, 79.44690956868294, 79.44690956868294, 79.45]);
        let labels: Vec<&str> = m.iter().map(|m| m.label.as_str()).collect();
        assert_eq!(labels, ["f1", "f2", "f3,4,5"]);
    }
}
