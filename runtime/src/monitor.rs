//! Monitors: conservation drift (THEORY 7) and validity of the first-order model (THEORY 6.2).

use crate::model::{Momentum, ValiditySample, norm3};
use std::fmt;

/// Drift of the invariants relative to their initial values.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Drift {
    /// `|E − E0| / |E0|` (absolute `|E − E0|` if `E0 = 0`).
    pub energy: f64,
    /// `|P − P0| / |P0|` (absolute if `P0 = 0`).
    pub linear: f64,
    /// `|H − H0| / |H0|` (absolute if `H0 = 0`).
    pub angular: f64,
}

impl Drift {
    fn max(self, o: Drift) -> Drift {
        Drift {
            energy: self.energy.max(o.energy),
            linear: self.linear.max(o.linear),
            angular: self.angular.max(o.angular),
        }
    }
}

/// Tracks energy and momentum drift against the initial values; for a free body without
/// loads and damping all three drifts should stay at the integrator's tolerance (C1).
#[derive(Debug, Clone, PartialEq)]
pub struct ConservationMonitor {
    e0: f64,
    p0: Momentum,
    max: Drift,
    max_at: [f64; 3],
}

fn rel(d: f64, scale: f64) -> f64 {
    if scale > 0.0 { d / scale } else { d }
}

impl ConservationMonitor {
    /// Start from the initial energy and momentum.
    pub fn new(e0: f64, p0: Momentum) -> Self {
        Self {
            e0,
            p0,
            max: Drift::default(),
            max_at: [0.0; 3],
        }
    }

    /// Record the state at `t`; returns the current drift.
    pub fn observe(&mut self, t: f64, energy: f64, p: &Momentum) -> Drift {
        let dl = [
            p.linear[0] - self.p0.linear[0],
            p.linear[1] - self.p0.linear[1],
            p.linear[2] - self.p0.linear[2],
        ];
        let da = [
            p.angular[0] - self.p0.angular[0],
            p.angular[1] - self.p0.angular[1],
            p.angular[2] - self.p0.angular[2],
        ];
        let d = Drift {
            energy: rel((energy - self.e0).abs(), self.e0.abs()),
            linear: rel(norm3(&dl), self.p0.linear_norm()),
            angular: rel(norm3(&da), self.p0.angular_norm()),
        };
        let old = self.max;
        self.max = self.max.max(d);
        for (i, (n, o)) in [
            (self.max.energy, old.energy),
            (self.max.linear, old.linear),
            (self.max.angular, old.angular),
        ]
        .into_iter()
        .enumerate()
        {
            if n > o {
                self.max_at[i] = t;
            }
        }
        d
    }

    /// Largest drift seen so far.
    pub fn max(&self) -> Drift {
        self.max
    }

    /// Times of the largest energy, linear and angular drift, s.
    pub fn max_at(&self) -> [f64; 3] {
        self.max_at
    }
}

/// Thresholds beyond which the first-order model is no longer trusted (THEORY 6.2). The
/// defaults (10 % rate ratio, 0.1 rad, 5 % of the body length) are where neglected
/// second-order terms reach about 1 % to 10 % of retained ones.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValidityThresholds {
    /// Largest `|ω1| / max(|ω0|, omega_ref)`.
    pub rate_ratio: f64,
    /// Floor of `|ω0|` in the rate ratio, rad/s: the rigid rates of interest, so that a body at
    /// rest does not trip the monitor with a tiny `|ω1|`.
    pub omega_ref: f64,
    /// Largest `|π1|` (planar `|θ1|`), rad.
    pub rotation: f64,
    /// Largest `max |Φ q1| / ℓ`.
    pub deflection_ratio: f64,
}

impl Default for ValidityThresholds {
    fn default() -> Self {
        Self {
            rate_ratio: 0.1,
            omega_ref: 1e-3,
            rotation: 0.1,
            deflection_ratio: 0.05,
        }
    }
}

/// Which validity condition was violated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ValidityReason {
    /// `|ω1| / |ω0|` too large.
    RateRatio,
    /// `|π1|` too large.
    Rotation,
    /// `max |Φ q1| / ℓ` too large.
    Deflection,
}

/// The first crossing of one threshold.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Violation {
    /// Time of the first output at which the threshold was exceeded, s.
    pub t: f64,
    /// Which condition.
    pub reason: ValidityReason,
    /// The measured value.
    pub value: f64,
    /// The threshold.
    pub threshold: f64,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = match self.reason {
            ValidityReason::RateRatio => "|ω1|/|ω0|",
            ValidityReason::Rotation => "|θ1| (rad)",
            ValidityReason::Deflection => "max|Φq1|/ℓ",
        };
        write!(
            f,
            "first-order model invalid at t = {} s: {what} = {:.3e} exceeds {:.3e}",
            self.t, self.value, self.threshold
        )
    }
}

/// Checks the validity measures of the first-order motion and records the first crossing of
/// each threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidityMonitor {
    /// Thresholds in use.
    pub thresholds: ValidityThresholds,
    violations: Vec<Violation>,
    worst: [f64; 3],
}

impl ValidityMonitor {
    /// A monitor with the given thresholds.
    pub fn new(thresholds: ValidityThresholds) -> Self {
        Self {
            thresholds,
            violations: Vec::new(),
            worst: [0.0; 3],
        }
    }

    /// Record `s` at `t`; returns the violations that are new at this call (each reason is
    /// reported once, at its first crossing).
    pub fn observe(&mut self, t: f64, s: &ValiditySample) -> Vec<Violation> {
        let th = self.thresholds;
        let measured = [
            (
                ValidityReason::RateRatio,
                s.omega1 / s.omega0.max(th.omega_ref),
                th.rate_ratio,
            ),
            (ValidityReason::Rotation, s.rotation1, th.rotation),
            (
                ValidityReason::Deflection,
                s.deflection_ratio,
                th.deflection_ratio,
            ),
        ];
        let mut new = Vec::new();
        for (i, (reason, value, threshold)) in measured.into_iter().enumerate() {
            // NaN counts as a violation: an invalid state is never silently valid.
            self.worst[i] = if value.is_nan() {
                f64::NAN
            } else {
                self.worst[i].max(value)
            };
            let bad = value.is_nan() || value > threshold;
            if bad && !self.violations.iter().any(|v| v.reason == reason) {
                let v = Violation {
                    t,
                    reason,
                    value,
                    threshold,
                };
                self.violations.push(v);
                new.push(v);
            }
        }
        new
    }

    /// All first crossings so far, in time order.
    pub fn violations(&self) -> &[Violation] {
        &self.violations
    }

    /// Whether every threshold has held so far.
    pub fn is_valid(&self) -> bool {
        self.violations.is_empty()
    }

    /// Largest rate ratio, rotation and deflection ratio seen.
    pub fn worst(&self) -> [f64; 3] {
        self.worst
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conservation_drift_is_relative() {
        let p0 = Momentum {
            linear: [2.0, 0.0, 0.0],
            angular: [0.0, 0.0, 4.0],
        };
        let mut m = ConservationMonitor::new(10.0, p0);
        let p = Momentum {
            linear: [2.0, 0.002, 0.0],
            angular: [0.0, 0.0, 4.004],
        };
        let d = m.observe(1.5, 10.01, &p);
        assert!((d.energy - 1e-3).abs() < 1e-12);
        assert!((d.linear - 1e-3).abs() < 1e-12);
        assert!((d.angular - 1e-3).abs() < 1e-12);
        m.observe(2.0, 10.0, &p0);
        assert_eq!(m.max(), d);
        assert_eq!(m.max_at(), [1.5; 3]);
    }

    #[test]
    fn validity_reports_first_crossing_with_time_and_reason() {
        let mut m = ValidityMonitor::new(ValidityThresholds::default());
        let ok = ValiditySample {
            omega0: 1.0,
            omega1: 0.01,
            rotation1: 0.01,
            deflection_ratio: 0.001,
        };
        assert!(m.observe(0.0, &ok).is_empty());
        let bad = ValiditySample { omega1: 0.2, ..ok };
        let v = m.observe(2.5, &bad);
        assert_eq!(v.len(), 1);
        assert_eq!((v[0].t, v[0].reason), (2.5, ValidityReason::RateRatio));
        assert!(v[0].to_string().contains("t = 2.5 s"), "{}", v[0]);
        // Reported once only.
        assert!(m.observe(3.0, &bad).is_empty());
        let nan = ValiditySample {
            deflection_ratio: f64::NAN,
            ..ok
        };
        assert_eq!(m.observe(4.0, &nan)[0].reason, ValidityReason::Deflection);
        assert!(!m.is_valid());
        // At rest, the rate ratio uses the floor omega_ref.
        let mut m = ValidityMonitor::new(ValidityThresholds::default());
        let rest = ValiditySample {
            omega0: 0.0,
            omega1: 1e-6,
            ..ok
        };
        assert!(m.observe(0.0, &rest).is_empty());
    }
}
