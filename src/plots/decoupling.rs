//! The decoupling table of a mount design: for the initial and the optimised design, the
//! kinetic-energy share (%) of every mode (rows, with its frequency) in every DOF
//! (columns x, y, z, rx, ry, rz), as a matrix of cells shaded by the share and labelled
//! with it.

use super::PlotError;
use super::chart::{self, FONT};
use crate::report::ResultDocument;
use crate::report::mounts::DesignReport;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const DOFS: [&str; 6] = ["x", "y", "z", "rx", "ry", "rz"];

/// The two designs' tables, or why the result has none.
fn designs(data: &ResultDocument) -> Result<[(&'static str, &DesignReport); 2], PlotError> {
    let m = data
        .mounts
        .as_ref()
        .ok_or_else(|| PlotError::Missing("the result has no mount design (kind mounts)".into()))?;
    if m.initial.modes.is_empty() && m.optimized.modes.is_empty() {
        return Err(PlotError::Missing(
            "the result has no modes of either design to tabulate".into(),
        ));
    }
    Ok([("initial", &m.initial), ("optimised", &m.optimized)])
}

pub fn check(data: &ResultDocument) -> Result<(), PlotError> {
    designs(data).map(|_| ())
}

/// White at 0 %, full blue at 100 %.
pub fn shade(pct: f64) -> RGBColor {
    let t = (pct / 100.0).clamp(0.0, 1.0);
    let mix = |from: f64, to: f64| (from + (to - from) * t).round() as u8;
    RGBColor(mix(255.0, 31.0), mix(255.0, 119.0), mix(255.0, 180.0))
}

pub fn decoupling(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let both = designs(data)?;
    chart::document(
        size,
        "Mode decoupling: kinetic energy per DOF (%)",
        |area| {
            let panels = area.split_evenly((1, 2));
            for (panel, (name, design)) in panels.iter().zip(both) {
                let (w, h) = panel.dim_in_pixel();
                let (w, h) = (f64::from(w), f64::from(h));
                // Row labels take at most 30 % of the width; every text is sized to its
                // room, and a cell too narrow for its number shows only its shade.
                let left = 110.0f64.min(0.3 * w);
                let top = 50.0;
                let cell_w = ((w - left - 20.0) / 6.0).max(10.0);
                let cell_h = ((h - top - 20.0) / 6.0).max(10.0);
                let px = |v: f64| v.round() as i32;
                let room = |v: f64| v.max(0.0) as u32;
                let centred = |size: u32, color: &'static RGBColor| {
                    TextStyle::from((FONT, chart::font(size)).into_font())
                        .color(color)
                        .pos(Pos::new(HPos::Center, VPos::Center))
                };
                let title = format!("{name} design");
                panel.draw(&Text::new(
                    title.clone(),
                    (4, 15),
                    (
                        FONT,
                        chart::font(chart::fitting_font(&title, room(w - 8.0), 15)),
                    )
                        .into_font(),
                ))?;
                let head_px = chart::fitting_font("rx", room(cell_w - 4.0), 13);
                for (j, dof) in DOFS.iter().enumerate() {
                    panel.draw(&Text::new(
                        dof.to_string(),
                        (px(left + cell_w * (j as f64 + 0.5)), px(top - 12.0)),
                        centred(head_px, &BLACK),
                    ))?;
                }
                let number_px = chart::fitting_font("100.0", room(cell_w - 4.0), 12);
                let numbers = chart::text_width(5, number_px) as f64 <= cell_w - 2.0
                    && f64::from(number_px) <= cell_h - 2.0;
                for (r, mode) in design.modes.iter().enumerate() {
                    let y0 = top + cell_h * r as f64;
                    let label = format!("{} · {} Hz", mode.number, chart::tick(mode.frequency_hz));
                    let label_px = chart::fitting_font(&label, room(left - 8.0), 12);
                    panel.draw(&Text::new(
                        label,
                        (4, px(y0 + 0.5 * cell_h)),
                        TextStyle::from((FONT, chart::font(label_px)).into_font())
                            .pos(Pos::new(HPos::Left, VPos::Center)),
                    ))?;
                    for (j, &pct) in mode.energy_pct.iter().enumerate() {
                        let x0 = left + cell_w * j as f64;
                        panel.draw(&Rectangle::new(
                            [(px(x0), px(y0)), (px(x0 + cell_w), px(y0 + cell_h))],
                            shade(pct).filled(),
                        ))?;
                        panel.draw(&Rectangle::new(
                            [(px(x0), px(y0)), (px(x0 + cell_w), px(y0 + cell_h))],
                            chart::GRID.stroke_width(1),
                        ))?;
                        if numbers {
                            let color: &'static RGBColor = if pct > 55.0 { &WHITE } else { &BLACK };
                            panel.draw(&Text::new(
                                format!("{pct:.1}"),
                                (px(x0 + 0.5 * cell_w), px(y0 + 0.5 * cell_h)),
                                centred(number_px, color),
                            ))?;
                        }
                    }
                }
            }
            Ok(())
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shades_run_from_white_to_the_series_blue() {
        assert_eq!(shade(0.0), RGBColor(255, 255, 255));
        assert_eq!(shade(100.0), RGBColor(31, 119, 180));
        assert_eq!(shade(250.0), shade(100.0));
        let RGBColor(r, _, _) = shade(50.0);
        assert_eq!(r, 143);
    }
}
