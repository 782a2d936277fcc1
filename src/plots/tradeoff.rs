//! The force–moment front of a `tradeoff` job: T̄ against F̄, both as ratios to the
//! unbalanced mechanism (the caption gives the unbalanced values in N and N·mm), with
//! the unbalanced design, the paper's 0.5/0.5 optimum and the knee marked.

use super::PlotError;
use super::chart::{self, FONT, SERIES_WIDTH};
use crate::domain::Metric;
use crate::report::ResultDocument;
use crate::report::tradeoff::TradeoffSection;
use plotters::prelude::*;

fn section(data: &ResultDocument) -> Result<&TradeoffSection, PlotError> {
    data.tradeoff
        .as_ref()
        .filter(|t| !t.front.is_empty())
        .ok_or_else(|| {
            PlotError::Missing("the result has no front (only tradeoff jobs trace one)".into())
        })
}

pub fn check(data: &ResultDocument) -> Result<(), PlotError> {
    section(data).map(|_| ())
}

/// A marked point: its label, colour and position in ratio space.
struct Mark {
    label: String,
    color: RGBColor,
    at: (f64, f64),
}

pub fn front(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let t = section(data)?;
    let line: Vec<(f64, f64)> = t
        .front
        .iter()
        .map(|p| (p.force_ratio, p.moment_ratio))
        .collect();
    let knee = &t.front[t.knee.min(t.front.len() - 1)];
    let mut marks = vec![
        Mark {
            label: "unbalanced (1, 1)".into(),
            color: chart::UNBALANCED,
            at: (1.0, 1.0),
        },
        Mark {
            label: format!(
                "knee: {:.4} N, {} N·mm",
                knee.force_n,
                chart::tick(knee.moment_n_mm)
            ),
            color: chart::PALETTE[1],
            at: (knee.force_ratio, knee.moment_ratio),
        },
    ];
    if let Some(w) = &t.weighted_optimum {
        marks.push(Mark {
            label: format!("{}/{} weighted optimum", w.force_weight, w.moment_weight),
            color: chart::CS_BALANCED,
            at: (w.force_ratio, w.moment_ratio),
        });
    }
    let xs = line.iter().map(|p| p.0).chain(marks.iter().map(|m| m.at.0));
    let ys = line.iter().map(|p| p.1).chain(marks.iter().map(|m| m.at.1));
    let (x0, x1) = chart::extent(xs).unwrap_or((0.0, 1.0));
    let (y0, y1) = chart::extent(ys).unwrap_or((0.0, 1.0));
    let (x0, x1) = chart::padded(x0, x1, 0.05);
    let (y0, y1) = chart::padded(y0, y1, 0.05);
    let caption = format!(
        "Force–moment front, {} mode, {} ({} points)",
        t.mode.as_str().to_uppercase(),
        match t.metric {
            Metric::Rms => "RMS",
            Metric::Mean => "mean",
            Metric::Peak => "peak",
        },
        t.front.len()
    );
    let subtitle = format!(
        "ratios to unbalanced: F̄ = {} N, T̄ = {} N·mm",
        chart::tick(t.unbalanced.force_n),
        chart::tick(t.unbalanced.moment_n_mm)
    );
    chart::document(size, &caption, |area| {
        let mut entries = vec![("front (ε-constraint)".to_string(), chart::BALANCED)];
        entries.extend(marks.iter().map(|m| (m.label.clone(), m.color)));
        let area = chart::legend_strip(area, Some(&subtitle), &entries)?;
        let (width, height) = area.dim_in_pixel();
        let mut c = ChartBuilder::on(&area)
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        let ticks = |v: &f64| chart::tick(*v);
        c.configure_mesh()
            .x_desc("Shaking force F̄ / unbalanced (ratio)")
            .y_desc("Shaking moment T̄ / unbalanced (ratio)")
            .x_labels(chart::x_tick_count(width, x0, x1))
            .y_labels(chart::y_tick_count(height))
            .x_label_formatter(&ticks)
            .y_label_formatter(&ticks)
            .bold_line_style(chart::GRID)
            .light_line_style(WHITE)
            .label_style((FONT, chart::font(chart::TICK_FONT)))
            .axis_desc_style((FONT, chart::font(chart::AXIS_FONT)))
            .draw()?;
        let color = chart::BALANCED;
        c.draw_series(LineSeries::new(
            line.clone(),
            color.stroke_width(SERIES_WIDTH),
        ))?;
        c.draw_series(line.iter().map(|&p| Circle::new(p, 2, color.filled())))?;
        for m in &marks {
            c.draw_series(std::iter::once(Circle::new(
                m.at,
                6,
                m.color.stroke_width(1),
            )))?;
        }
        Ok(())
    })
}
