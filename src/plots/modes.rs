//! Mode shapes (paper Fig. 5): the block's outline, the box spanned by its mounts, at
//! rest (dashed) and displaced by each mode (solid), in a 3-D view per mode.

use super::PlotError;
use super::chart::{self, FONT, SERIES_WIDTH};
use crate::report::{ModeReport, ResultDocument};
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// Largest displacement drawn, as a fraction of the outline's largest side: mode
/// shapes have no amplitude of their own.
pub const DISPLAY_FRACTION: f64 = 0.2;

/// Corners of the axis-aligned box spanned by `points` (mm), in the order
/// b0 b1 b2 b3 (z low) t0 t1 t2 t3 (z high), each loop counter-clockwise seen from +z.
pub fn box_corners(points: &[[f64; 3]]) -> [[f64; 3]; 8] {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let [x0, y0, z0] = lo;
    let [x1, y1, z1] = hi;
    [
        [x0, y0, z0],
        [x1, y0, z0],
        [x1, y1, z0],
        [x0, y1, z0],
        [x0, y0, z1],
        [x1, y0, z1],
        [x1, y1, z1],
        [x0, y1, z1],
    ]
}

/// A path through all twelve edges of the box (some walked twice), so one polyline
/// draws the outline.
pub fn edge_path(c: &[[f64; 3]; 8]) -> Vec<[f64; 3]> {
    [0, 1, 2, 3, 0, 4, 5, 1, 5, 6, 2, 6, 7, 3, 7, 4]
        .iter()
        .map(|&i| c[i])
        .collect()
}

/// Rigid-body displacement of a point r (m from the centre of gravity) by a shape
/// [δ, θ] (SI): u = δ + θ × r.
pub fn displacement(shape: &[f64; 6], r: [f64; 3]) -> [f64; 3] {
    let [dx, dy, dz, tx, ty, tz] = *shape;
    [
        dx + ty * r[2] - tz * r[1],
        dy + tz * r[0] - tx * r[2],
        dz + tx * r[1] - ty * r[0],
    ]
}

/// `points` (mm) displaced by `shape`, scaled so that the largest displacement is
/// `fraction` of `size_mm`. A shape that moves nothing leaves the points where they are.
pub fn displaced(
    points: &[[f64; 3]],
    shape: &[f64; 6],
    size_mm: f64,
    fraction: f64,
) -> Vec<[f64; 3]> {
    let u: Vec<[f64; 3]> = points
        .iter()
        .map(|p| displacement(shape, [p[0] * 1e-3, p[1] * 1e-3, p[2] * 1e-3]))
        .collect();
    let largest = u
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
        .fold(0.0, f64::max);
    let scale = if largest > 0.0 && largest.is_finite() {
        fraction * size_mm / largest
    } else {
        0.0
    };
    points
        .iter()
        .zip(&u)
        .map(|(p, v)| {
            [
                p[0] + scale * v[0],
                p[1] + scale * v[1],
                p[2] + scale * v[2],
            ]
        })
        .collect()
}

fn modes(data: &ResultDocument) -> Result<&[ModeReport], PlotError> {
    data.modal
        .as_ref()
        .map(|m| m.modes.as_slice())
        .filter(|m| !m.is_empty())
        .ok_or_else(|| {
            PlotError::Missing("the result has no modes (analysis.modal was off)".into())
        })
}

pub fn check(data: &ResultDocument) -> Result<(), PlotError> {
    modes(data).map(|_| ())
}

fn tuple(p: [f64; 3]) -> (f64, f64, f64) {
    (p[0], p[1], p[2])
}

/// One 3-D panel per mode; each draws one solid polyline, the displaced outline.
pub fn mode_shapes(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let modes = modes(data)?;
    let mounts = data
        .modal
        .as_ref()
        .map(|m| m.mount_positions_mm.clone())
        .unwrap_or_default();
    let outline = box_corners(&mounts);
    let sides = [0, 1, 2].map(|a| outline[6][a] - outline[0][a]);
    let size_mm = sides.iter().copied().fold(0.0, f64::max).max(1.0);
    let centre = [0, 1, 2].map(|a| 0.5 * (outline[6][a] + outline[0][a]));
    let half = 0.5 * size_mm * (1.0 + 2.0 * DISPLAY_FRACTION);
    let range = |a: usize| (centre[a] - half)..(centre[a] + half);
    let rest = edge_path(&outline);
    let caption = "Mode shapes: x, y, z in mm, ticks on x (right) and y (up); dashed: the box \
        spanned by the mounts at rest, solid: displaced, scaled for display";
    chart::document(size, caption, |area| {
        let columns = 3.min(modes.len());
        let rows = modes.len().div_ceil(columns);
        let panels = area.split_evenly((rows, columns));
        for (i, (mode, panel)) in modes.iter().zip(&panels).enumerate() {
            let moved = displaced(&rest, &mode.shape, size_mm, DISPLAY_FRACTION);
            let moved_mounts = displaced(&mounts, &mode.shape, size_mm, DISPLAY_FRACTION);
            let title = format!(
                "Mode {}: {} Hz ({})",
                i + 1,
                chart::tick(mode.frequency_hz),
                mode.dominant
            );
            let room = panel.dim_in_pixel().0.saturating_sub(12);
            let title_px = chart::fitting_font(&title, room, chart::TITLE_FONT);
            let mut chart = ChartBuilder::on(panel)
                .caption(title, (FONT, chart::font(title_px)))
                .margin(6)
                .build_cartesian_3d(range(0), range(1), range(2))?;
            chart.with_projection(|mut p| {
                p.yaw = 0.6;
                p.pitch = 0.35;
                p.scale = 0.75;
                p.into_matrix()
            });
            let ticks = |v: &f64| chart::tick(*v);
            chart
                .configure_axes()
                // The three axes span the same range, and the ends of the x and z
                // axes meet at the front corner, where their labels would run into
                // each other: z is labelled by the other two.
                .x_labels(3)
                .y_labels(3)
                .z_labels(0)
                .max_light_lines(0)
                .axis_panel_style(chart::GRID.mix(0.35))
                .bold_grid_style(chart::GRID)
                .label_style((FONT, chart::font(11)))
                .x_formatter(&ticks)
                .y_formatter(&ticks)
                .z_formatter(&ticks)
                .draw()?;
            chart.draw_series(std::iter::once(DashedPathElement::new(
                rest.iter().copied().map(tuple),
                4,
                3,
                chart::MARKER.stroke_width(1),
            )))?;
            let color = chart::palette(i);
            chart.draw_series(std::iter::once(PathElement::new(
                moved.into_iter().map(tuple).collect::<Vec<_>>(),
                color.stroke_width(SERIES_WIDTH),
            )))?;
            chart.draw_series(
                moved_mounts
                    .into_iter()
                    .map(|p| Circle::new(tuple(p), 3, color.filled())),
            )?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MOUNTS: [[f64; 3]; 4] = [
        [400.0, 245.0, 0.0],
        [400.0, -245.0, 0.0],
        [-400.0, 245.0, 0.0],
        [-400.0, -245.0, 0.0],
    ];

    fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }

    #[test]
    fn the_edge_path_walks_all_twelve_edges() {
        let c = box_corners(&[[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]);
        let path = edge_path(&c);
        let mut edges: Vec<(usize, usize)> = path
            .windows(2)
            .map(|w| {
                let i = c.iter().position(|p| *p == w[0]).unwrap();
                let j = c.iter().position(|p| *p == w[1]).unwrap();
                (i.min(j), i.max(j))
            })
            .collect();
        edges.sort();
        edges.dedup();
        assert_eq!(edges.len(), 12);
        // Every edge joins corners that differ along exactly one axis.
        for (i, j) in edges {
            let differing = (0..3).filter(|&a| c[i][a] != c[j][a]).count();
            assert_eq!(differing, 1, "{i}–{j} is not an edge");
        }
    }

    #[test]
    fn a_translation_moves_every_point_alike_by_the_display_fraction() {
        let shape = [0.0, 0.3, 0.0, 0.0, 0.0, 0.0];
        let moved = displaced(&MOUNTS, &shape, 800.0, 0.2);
        for (p, q) in MOUNTS.iter().zip(&moved) {
            assert_eq!([q[0] - p[0], q[2] - p[2]], [0.0, 0.0]);
            assert!((q[1] - p[1] - 160.0).abs() < 1e-9);
        }
    }

    #[test]
    fn a_rotation_about_z_keeps_distances_to_the_axis_and_tilts_nothing() {
        let shape = [0.0, 0.0, 0.0, 0.0, 0.0, 0.125];
        let moved = displaced(&MOUNTS, &shape, 800.0, 0.2);
        let largest = MOUNTS
            .iter()
            .zip(&moved)
            .map(|(p, q)| distance(*p, *q))
            .fold(0.0, f64::max);
        assert!((largest - 160.0).abs() < 1e-9);
        for (p, q) in MOUNTS.iter().zip(&moved) {
            assert_eq!(q[2], 0.0);
            // θ × r is perpendicular to r: the first-order motion is tangential.
            let u = [q[0] - p[0], q[1] - p[1]];
            assert!((u[0] * p[0] + u[1] * p[1]).abs() < 1e-9 * 400.0 * 160.0);
        }
    }

    #[test]
    fn a_rotation_about_x_lifts_the_y_sides_oppositely() {
        let shape = [0.0, 0.0, 0.0, 0.09, 0.0, 0.0];
        let moved = displaced(&MOUNTS, &shape, 800.0, 0.2);
        for (p, q) in MOUNTS.iter().zip(&moved) {
            assert_eq!(q[2].signum(), p[1].signum(), "u_z = θx·y");
            assert!((q[2].abs() - 160.0).abs() < 1e-9);
        }
    }
}
