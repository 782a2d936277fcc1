//! Prescribed crank motion θ(t), ω(t), α(t) for the speed profiles, paper eq. 31.

use crate::domain::SpeedProfile;

/// Crank rotation, speed and acceleration at one instant (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CrankMotion {
    pub angle: f64,
    pub speed: f64,
    pub acceleration: f64,
}

impl SpeedProfile {
    /// θ(t) is the exact integral of ω(t) from θ(0) = 0. On a ramp, α = (ω1 − ω0)/ramp
    /// for t < ramp and 0 from the end of the ramp on.
    pub fn crank_motion(&self, t: f64) -> CrankMotion {
        match *self {
            SpeedProfile::Constant { omega, .. } => CrankMotion {
                angle: omega * t,
                speed: omega,
                acceleration: 0.0,
            },
            SpeedProfile::Ramp {
                omega_from,
                omega_to,
                ramp,
                ..
            } => {
                let rate = (omega_to - omega_from) / ramp;
                if t < ramp {
                    CrankMotion {
                        angle: omega_from * t + 0.5 * rate * t * t,
                        speed: omega_from + rate * t,
                        acceleration: rate,
                    }
                } else {
                    CrankMotion {
                        angle: 0.5 * (omega_from + omega_to) * ramp + omega_to * (t - ramp),
                        speed: omega_to,
                        acceleration: 0.0,
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_angle_is_the_integral_of_speed() {
        let p = SpeedProfile::Ramp {
            omega_from: 10.0,
            omega_to: 500.0,
            ramp: 1.0,
            hold: 0.5,
        };
        // Trapezoid rule on a fine grid integrates the piecewise-linear ω exactly
        // up to the one panel that straddles the kink at t = ramp.
        let (n, t_end) = (150_000, 1.5);
        let dt = t_end / n as f64;
        let mut integral = 0.0;
        for k in 0..n {
            let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
            integral += 0.5 * (p.crank_motion(t0).speed + p.crank_motion(t1).speed) * dt;
        }
        assert!((integral - p.crank_motion(t_end).angle).abs() < 1e-6);
        assert_eq!(p.crank_motion(0.5).acceleration, 490.0);
        assert_eq!(p.crank_motion(1.2).acceleration, 0.0);
        assert_eq!(p.sample_count(1000.0), 1500);
    }
}
