//! Critical speeds and safe bands.

use super::preset_block;
use crate::domain::Dof;
use crate::units::{rad_s_to_rpm, rpm_to_rad_s};
use crate::vibration::{Modal, Mode, System, VibrationError, critical_speeds, modal};

fn one_mode(frequency_hz: f64) -> Modal {
    Modal {
        modes: vec![Mode {
            number: 1,
            frequency_hz,
            omega_rad_s: 2.0 * std::f64::consts::PI * frequency_hz,
            damping_ratio: 0.01,
            shape: [0.0; 6],
            energy_pct: [100.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            dominant: Dof::X,
        }],
    }
}

#[test]
fn one_mode_two_orders_by_hand() {
    // f = 10 Hz: order 1 meets it at 600 rpm, order 2 at 300 rpm. ±10 % bands:
    // [540, 660] and [270, 330]; the rest of 0–1000 rpm is safe.
    let result = critical_speeds(&one_mode(10.0), 2, (0.0, rpm_to_rad_s(1000.0)), 10.0).unwrap();
    let rpms: Vec<(u32, f64)> = result
        .crossings
        .iter()
        .map(|c| (c.order, rad_s_to_rpm(c.speed)))
        .collect();
    assert_eq!(rpms.len(), 2);
    assert_eq!(rpms[0].0, 2);
    assert!((rpms[0].1 - 300.0).abs() < 1e-9 && (rpms[1].1 - 600.0).abs() < 1e-9);
    let expected = [[0.0, 270.0], [330.0, 540.0], [660.0, 1000.0]];
    assert_eq!(result.safe_bands.len(), 3);
    for (band, want) in result.safe_bands.iter().zip(expected) {
        let band = band.map(rad_s_to_rpm);
        assert!((band[0] - want[0]).abs() < 1e-9 && (band[1] - want[1]).abs() < 1e-9);
    }
}

#[test]
fn preset_bands_avoid_every_order_near_every_mode() {
    let modal = modal(&System::assemble(&preset_block()).unwrap()).unwrap();
    let margin = 10.0;
    let result = critical_speeds(&modal, 4, (0.0, rpm_to_rad_s(5000.0)), margin).unwrap();
    for c in &result.crossings {
        let f = modal.modes[c.mode - 1].frequency_hz;
        let rpm = rad_s_to_rpm(c.speed);
        assert!((f64::from(c.order) * rpm / 60.0 - f).abs() < 1e-9 * f);
        assert!((0.0..=5000.0).contains(&rpm));
    }
    // 4 orders × 6 modes, all of them below 5000 rpm (the highest, 79.4 Hz at order 1,
    // is 4764 rpm).
    assert_eq!(result.crossings.len(), 24);
    for band in &result.safe_bands {
        let band = band.map(rad_s_to_rpm);
        assert!(band[0] < band[1]);
        for rpm in [band[0], 0.5 * (band[0] + band[1]), band[1]] {
            for order in 1..=4 {
                for mode in &modal.modes {
                    let ratio = f64::from(order) * rpm / 60.0 / mode.frequency_hz;
                    assert!((ratio - 1.0).abs() >= margin / 100.0 - 1e-12);
                }
            }
        }
    }
}

#[test]
fn rejects_bad_parameters() {
    let modal = one_mode(10.0);
    for (order, range, margin) in [
        (0, (0.0, 1000.0), 10.0),
        (2, (-1.0, 1000.0), 10.0),
        (2, (500.0, 500.0), 10.0),
        (2, (0.0, f64::NAN), 10.0),
        (2, (0.0, 1000.0), -1.0),
        (2, (0.0, 1000.0), 100.0),
    ] {
        assert!(matches!(
            critical_speeds(&modal, order, range, margin),
            Err(VibrationError::InvalidParameter { .. })
        ));
    }
}
