//! The balancing solver's convergence: best objective per iteration against the
//! certified optimum over the box.

use super::PlotError;
use super::chart::{self, Panel, Series};
use crate::domain::{Normalize, Solver};
use crate::report::{BalanceSection, ResultDocument};

fn balance(data: &ResultDocument) -> Result<&BalanceSection, PlotError> {
    data.balance
        .as_ref()
        .filter(|b| !b.solver.history.is_empty())
        .ok_or_else(|| {
            PlotError::Missing(
                "the result has no solver history (only balance jobs optimise)".into(),
            )
        })
}

pub fn check(data: &ResultDocument) -> Result<(), PlotError> {
    balance(data).map(|_| ())
}

/// The history as a staircase: the best objective holds until the next improvement,
/// and after the last one until iteration `last` (when later).
pub fn staircase(iterations: &[f64], objective: &[f64], last: Option<f64>) -> (Vec<f64>, Vec<f64>) {
    let mut x = Vec::with_capacity(2 * iterations.len() + 1);
    let mut y = Vec::with_capacity(2 * iterations.len() + 1);
    for (i, (&it, &f)) in iterations.iter().zip(objective).enumerate() {
        if i > 0 {
            x.push(it);
            y.push(y[y.len() - 1]);
        }
        x.push(it);
        y.push(f);
    }
    if let (Some(end), Some(&at), Some(&f)) = (last, x.last(), y.last())
        && end > at
    {
        x.push(end);
        y.push(f);
    }
    (x, y)
}

/// Two series: the solver's best objective and the certified optimum.
pub fn convergence(data: &ResultDocument, size: (u32, u32)) -> Result<String, PlotError> {
    let b = balance(data)?;
    let iterations: Vec<f64> = b
        .solver
        .history
        .iter()
        .map(|h| h.iteration as f64)
        .collect();
    let objective: Vec<f64> = b.solver.history.iter().map(|h| h.objective).collect();
    let (x, y) = staircase(&iterations, &objective, Some(b.solver.iterations as f64));
    let unit = match b.objective.normalize {
        Normalize::None => "N and N·mm, weighted",
        Normalize::Unbalanced => "1 = unbalanced",
    };
    let method = match b.solver.method {
        Solver::NelderMead => "Nelder–Mead",
        Solver::ParticleSwarm => "particle swarm",
    };
    let mut panel = Panel::new(
        format!("{method}, {} mode", b.mode.as_str().to_uppercase()),
        "Iteration (count)",
        format!("Objective f ({unit})"),
    );
    panel.series.push(Series {
        label: "best objective".into(),
        color: chart::BALANCED,
        x: &x,
        y: &y,
    });
    let span = chart::extent(x.iter().copied()).unwrap_or((0.0, 1.0));
    let optimum_x = [span.0, span.1];
    let optimum_y = [b.objective.certified_optimum; 2];
    panel.series.push(Series {
        label: "certified optimum".into(),
        color: chart::CS_BALANCED,
        x: &optimum_x,
        y: &optimum_y,
    });
    chart::document(size, "Solver convergence", |area| panel.draw(area))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_staircase_holds_each_best_value_until_the_next() {
        let (x, y) = staircase(&[0.0, 5.0, 9.0], &[3.0, 2.0, 1.5], Some(20.0));
        assert_eq!(x, [0.0, 5.0, 5.0, 9.0, 9.0, 20.0]);
        assert_eq!(y, [3.0, 3.0, 2.0, 2.0, 1.5, 1.5]);
        let (x, _) = staircase(&[0.0, 5.0], &[3.0, 2.0], Some(5.0));
        assert_eq!(x, [0.0, 5.0, 5.0]);
    }
}
