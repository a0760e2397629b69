//! Monitors: conservation drift (theory §7) and validity of the first-order model (theory §6.2).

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

/// What a run does when a validity measure passes its bound (theory §6.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ValidityAction {
    /// Carry on; each crossing is reported once, with its time and measure.
    #[default]
    Warn,
    /// End the run with [`crate::SimulateError::Validity`] at the first crossing.
    Stop,
    /// Perturbation model: when `|θ1|` passes its bound, restart the zero-order motion from the
    /// total rigid state (theory §6.2); the other measures warn.
    Relinearise,
    /// No monitor runs: no size measure, no spectrum, no warning (a run whose validity is
    /// known, timed without the monitors' cost).
    Off,
}

/// The validity policy of a run (a scene's `[validity]` table): thresholds beyond which the
/// linear models are no longer trusted (theory §6.1–6.2) and what to do then.
///
/// Defaults: rate ratio 10 %, 0.1 rad, 5 % of the body length and slope 0.1 are where the
/// neglected second-order terms (products of first-order quantities, `sin θ1 − θ1`, the
/// nonlinear strain `½ w'²` against `w'`) reach about 1 % to 10 % of the retained ones.
///
/// The rate ratio is `|ω1| / max(|ω0|, ω_ref)`. What it bounds is the neglected gyroscopic
/// product `ω1 × v1` of two first-order quantities against the retained terms of the same
/// first-order motion: `ω0 × v1` and its own inertia `v̇1 ~ ω_c v1`, with `ω_c` the rate at
/// which the first-order motion varies. Its fast part varies at the elastic frequencies, so
/// `ω_ref` defaults to the body's first elastic frequency (a body at rest or starting from
/// rest is not alarmed by a tiny `|ω1|` over a tiny `|ω0|`); its slow, rigid part, `ω1` held
/// over the run's time scale, is what `|θ1|` measures.
///
/// The spin rule (bodies generated without geometric stiffening): in mean axes the first
/// elastic frequency is `ω² = ω1² − Ω²` without the stiffening and `ω1² + (k − 1) Ω²` with it
/// (theory §6.1, `k ≈ 3.05` for a uniform beam), so a quasi-static deflection is off by the
/// factor `(1 + (k − 1) r) / (1 − r) ≈ 1 + k r` with `r = Ω²/ω1²`: `r = 0.03` is a 10 % error,
/// the default bound (0.1 would already be 33 %; the root-frame example of 6.1 diverges at
/// `r ≈ 0.06` of its free–free `ω1`, which is `r ≈ 0.16` of the cantilever `ω1` the rule
/// uses there).
///
/// The spectral monitor reports an eigenvalue of the frozen-coefficient first-order system
/// (other than the rigid-body ones) with `Re λ > growth_rate`; the default 1e-2 1/s is an
/// e-folding time of 100 s, far above the rounding of the eigenvalues of a stiff body
/// (`~1e-8 |λ|max`) and below any growth a run of minutes would notice. A spectrum costs a
/// real Schur decomposition of `A` (`N1 = NY1 + NX1` square): measured ~20 µs at 4 modes
/// (`N1 = 14`), ~0.6 ms at 16 (`N1 = 38`). The default interval, 0.5 s, keeps that below the
/// integration of the shipped slew even at 16 modes (exponential RK4 at 5 ms: ~1.3 ms per
/// simulated second); every 0.1 s the 16-mode slew took 34 ms instead of 8. A spectrum is
/// reused while the operating point `(y0, x0, u)` is unchanged (a coasting body).
///
/// A spectrum that is due is skipped while the zero-order motion barely drives the elastic
/// body: while the driving ratio `(Ω² + |ω̇0| + |a0|/ℓ) / ω1²` ([`driving_ratio`]) is below
/// `spectral_gate` (1 %). The frozen first-order system then differs from the free vibration
/// problem, whose elastic eigenvalues are `±iω_k`, by terms of that relative size: a
/// conservative (gyroscopic or centrifugal) one moves them along the imaginary axis until two
/// collide, which takes a change of the order of the frequency gaps (`ω2/ω1 ≈ 2.8` for a free
/// beam); a circulatory one (follower loads, the Euler force) moves a simple eigenvalue off the
/// axis only in second order, `~ ratio² ω1` (1e-4 ω1 at the gate, against a 1e-2 1/s
/// tolerance at ω1 = 90 rad/s). The spin rule, which warns at `Ω²/ω1² = 0.03`, lies above it.
/// The shipped slew at 16 modes (`Ω ≤ 1 rad/s`, `|ω̇0| ≤ 0.5 rad/s²`, `ω1 = 90 rad/s`: a
/// ratio of 2e-4) takes none; a spin near `ω1` or a 5e4 N m slew take every one that is due.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ValidityThresholds {
    /// What to do at a crossing.
    pub action: ValidityAction,
    /// Largest `|ω1| / max(|ω0|, omega_ref)`.
    pub rate_ratio: f64,
    /// Floor of `|ω0|` in the rate ratio, rad/s; `None`: the body's first elastic frequency
    /// (1e-3 rad/s for a monitor without a body).
    pub omega_ref: Option<f64>,
    /// Largest `|π1|` (planar `|θ1|`), rad.
    pub rotation: f64,
    /// Largest `max |Φ q| / ℓ`.
    pub deflection_ratio: f64,
    /// Largest `max |∂u/∂x|`, rad.
    pub slope: f64,
    /// Largest `Ω² / ω1²` for a body without geometric stiffening (theory §6.1).
    pub spin_ratio: f64,
    /// Largest real part of an elastic eigenvalue of the frozen-coefficient first-order
    /// system, 1/s (the spectral monitor's tolerance).
    pub growth_rate: f64,
    /// Time between spectra, s: the spectrum is taken at the first output time at or after
    /// each multiple (the size measures are checked at every output time).
    pub spectral_interval: f64,
    /// The driving ratio `(Ω² + |ω̇0| + |a0|/ℓ) / ω1²` below which a due spectrum is not taken
    /// (0: always taken); see [`driving_ratio`].
    pub spectral_gate: f64,
}

impl Default for ValidityThresholds {
    fn default() -> Self {
        Self {
            action: ValidityAction::Warn,
            rate_ratio: 0.1,
            omega_ref: None,
            rotation: 0.1,
            deflection_ratio: 0.05,
            slope: 0.1,
            spin_ratio: 0.03,
            growth_rate: 1e-2,
            spectral_interval: 0.5,
            spectral_gate: 1e-2,
        }
    }
}

impl ValidityThresholds {
    /// The restart measure a relinearising run acts on, if `s` passes its bound: `|θ1|`, the
    /// secular one (theory §6.2: a constant part of `ω1` makes it grow linearly). The rate
    /// ratio is not: in a root frame `ω1` oscillates with the vibration (the frame turns with
    /// the root's slope), and folding an oscillating `ω1` into `ω0` makes the new zero-order
    /// spin wrong half a period later; a deflection is kept by a restart, so it only warns.
    pub fn restart_reason(&self, s: &ValiditySample) -> Option<ValidityReason> {
        (s.rotation1 > self.rotation).then_some(ValidityReason::Rotation)
    }
}

/// The driving ratio of the spectral gate, `(Ω² + |ω̇0| + |a0|/ℓ) / ω1²`: the rigid rate `Ω`,
/// angular acceleration `ω̇0` and acceleration of the body origin `a0 = V̇0 + ω0 × V0` against
/// the first elastic frequency `ω1` and the body's length `ℓ` (centrifugal, Euler and frame
/// inertia terms of the first-order stiffness, each relative to the elastic stiffness), from
/// the zero-order quasi-velocities `x0` and their rates `xdot0` in the body's layout (planar
/// `[Vx, Vy, ω]`, spatial `[V, ω]`). Infinite if `ω1` is not a positive frequency (no gate).
pub fn driving_ratio(info: &crate::BodyInfo, x0: &[f64], xdot0: &[f64]) -> f64 {
    let w1 = info.first_frequency;
    if !(w1.is_finite() && w1 > 0.0 && info.length > 0.0) {
        return f64::INFINITY;
    }
    let (spin2, spin_rate, accel) = match info.motion {
        crate::MotionKind::Planar => {
            let (v, w) = ([x0[0], x0[1]], x0[2]);
            let a = [xdot0[0] - w * v[1], xdot0[1] + w * v[0]];
            (w * w, xdot0[2].abs(), norm2(&a))
        }
        crate::MotionKind::Spatial => {
            let (v, w) = ([x0[0], x0[1], x0[2]], [x0[3], x0[4], x0[5]]);
            let a = [
                xdot0[0] + w[1] * v[2] - w[2] * v[1],
                xdot0[1] + w[2] * v[0] - w[0] * v[2],
                xdot0[2] + w[0] * v[1] - w[1] * v[0],
            ];
            (
                norm3(&w).powi(2),
                norm3(&[xdot0[3], xdot0[4], xdot0[5]]),
                norm3(&a),
            )
        }
    };
    let ratio = (spin2 + spin_rate + accel / info.length) / (w1 * w1);
    // A non-finite state opens the gate: the spectrum, or the integrator, reports it.
    if ratio.is_nan() { f64::INFINITY } else { ratio }
}

fn norm2(v: &[f64; 2]) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// Which validity condition was violated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ValidityReason {
    /// `|ω1| / |ω0|` too large.
    RateRatio,
    /// `|π1|` too large.
    Rotation,
    /// `max |Φ q| / ℓ` too large.
    Deflection,
    /// `max |∂u/∂x|` too large.
    Slope,
    /// `Ω² / ω1²` too large for a body without geometric stiffening.
    Spin,
    /// An elastic eigenvalue of the frozen first-order system with `Re λ > growth_rate`; `mode`
    /// is the elastic coordinate that carries it (largest modal component of its eigenvector).
    Growth {
        /// Index of the carrying mode (`q_mode`).
        mode: usize,
    },
}

/// The first crossing of one threshold.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Violation {
    /// Time of the first output at which the threshold was exceeded, s.
    pub t: f64,
    /// Which condition.
    pub reason: ValidityReason,
    /// The measured value (`Re λ` for [`ValidityReason::Growth`], 1/s).
    pub value: f64,
    /// The threshold.
    pub threshold: f64,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (t, v, th) = (self.t, self.value, self.threshold);
        let first = |f: &mut fmt::Formatter<'_>, what: &str| {
            write!(
                f,
                "first-order model invalid at t = {t} s: {what} = {v:.3e} exceeds {th:.3e}"
            )
        };
        let field = |f: &mut fmt::Formatter<'_>, what: &str| {
            write!(
                f,
                "linear deformation field invalid at t = {t} s: {what} = {v:.3e} exceeds {th:.3e}"
            )
        };
        match self.reason {
            ValidityReason::RateRatio => first(f, "|ω1|/max(|ω0|, ω_ref)"),
            ValidityReason::Rotation => first(f, "|θ1| (rad)"),
            ValidityReason::Deflection => field(f, "max|Φq|/ℓ"),
            ValidityReason::Slope => field(f, "max|∂u/∂x|"),
            ValidityReason::Spin => write!(
                f,
                "spin too fast for a body without geometric stiffening at t = {t} s: \
                 Ω²/ω1² = {v:.3e} exceeds {th:.3e}"
            ),
            ValidityReason::Growth { mode } => write!(
                f,
                "first-order model unstable at t = {t} s: eigenvalue with Re λ = {v:.4e} 1/s \
                 (tolerance {th:.1e}), carried by mode q_{mode}"
            ),
        }
    }
}

/// Checks the validity measures of a run and records the first crossing of each threshold.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidityMonitor {
    /// Thresholds in use.
    pub thresholds: ValidityThresholds,
    /// `ω1` of the spin rule, rad/s; `None`: no spin rule (a body with geometric stiffening).
    pub spin_frequency: Option<f64>,
    /// The floor of `|ω0|` in the rate ratio, rad/s ([`ValidityThresholds::omega_ref`]).
    rate_floor: f64,
    violations: Vec<Violation>,
    worst: [f64; 3],
}

/// The floor of the rate ratio without a body.
const BODILESS_RATE_FLOOR: f64 = 1e-3;

impl ValidityMonitor {
    /// A monitor with the given thresholds (no spin rule).
    pub fn new(thresholds: ValidityThresholds) -> Self {
        Self {
            thresholds,
            spin_frequency: None,
            rate_floor: thresholds.omega_ref.unwrap_or(BODILESS_RATE_FLOOR),
            violations: Vec::new(),
            worst: [0.0; 3],
        }
    }

    /// The monitor a body's runs use: with the spin rule against `first_frequency` unless the
    /// body was generated with geometric stiffening, and the rate ratio's floor at
    /// `first_frequency` unless the thresholds give one.
    pub fn for_body(thresholds: ValidityThresholds, info: &crate::BodyInfo) -> Self {
        let elastic = (info.first_frequency.is_finite() && info.first_frequency > 0.0)
            .then_some(info.first_frequency);
        Self {
            spin_frequency: (!info.stiffening).then_some(info.first_frequency),
            rate_floor: thresholds
                .omega_ref
                .or(elastic)
                .unwrap_or(BODILESS_RATE_FLOOR),
            ..Self::new(thresholds)
        }
    }

    /// The rate ratio of `s`: `|ω1| / max(|ω0|, floor)`.
    fn rate_ratio(&self, s: &ValiditySample) -> f64 {
        s.omega1 / s.omega0.max(self.rate_floor)
    }

    fn report(&mut self, v: Violation) -> Option<Violation> {
        let bad = v.value.is_nan() || v.value > v.threshold;
        // Once per measure: the growth of the spectrum counts once, whichever mode carries it.
        let same =
            |o: &Violation| std::mem::discriminant(&o.reason) == std::mem::discriminant(&v.reason);
        (bad && !self.violations.iter().any(same)).then(|| {
            self.violations.push(v);
            v
        })
    }

    /// Record `s` at `t`; returns the violations that are new at this call (each reason is
    /// reported once, at its first crossing). A relinearising run acts on `|θ1|` itself
    /// ([`ValidityThresholds::restart_reason`]), so it is not reported then.
    pub fn observe(&mut self, t: f64, s: &ValiditySample) -> Vec<Violation> {
        let th = self.thresholds;
        let rate_ratio = self.rate_ratio(s);
        let spin = self
            .spin_frequency
            .map(|w1| (ValidityReason::Spin, (s.omega0 / w1).powi(2), th.spin_ratio));
        let rotation = (th.action != ValidityAction::Relinearise).then_some((
            ValidityReason::Rotation,
            s.rotation1,
            th.rotation,
        ));
        let measured = [
            Some((
                ValidityReason::Deflection,
                s.deflection_ratio,
                th.deflection_ratio,
            )),
            Some((ValidityReason::Slope, s.slope, th.slope)),
            Some((ValidityReason::RateRatio, rate_ratio, th.rate_ratio)),
            rotation,
            spin,
        ];
        let worst = [rate_ratio, s.rotation1, s.deflection_ratio];
        for (w, v) in self.worst.iter_mut().zip(worst) {
            // NaN counts as a violation: an invalid state is never silently valid.
            *w = if v.is_nan() { f64::NAN } else { w.max(v) };
        }
        // Nothing is allocated unless a measure crosses its bound (the common case is none).
        let crossed = |m: &Option<(ValidityReason, f64, f64)>| {
            m.is_some_and(|(_, value, threshold)| value.is_nan() || value > threshold)
        };
        if !measured.iter().any(crossed) {
            return Vec::new();
        }
        measured
            .into_iter()
            .flatten()
            .filter_map(|(reason, value, threshold)| {
                self.report(Violation {
                    t,
                    reason,
                    value,
                    threshold,
                })
            })
            .collect()
    }

    /// Record an unstable elastic eigenvalue (growth rate `rate`, 1/s, carried by `mode`) of
    /// the spectrum taken at `t`; returns the violation if it is the first growth of the run.
    pub fn observe_growth(&mut self, t: f64, rate: f64, mode: usize) -> Option<Violation> {
        self.report(Violation {
            t,
            reason: ValidityReason::Growth { mode },
            value: rate,
            threshold: self.thresholds.growth_rate,
        })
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
            slope: 0.001,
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

    /// A planar body described by its length, first elastic frequency and stiffening alone.
    fn rigid_planar(length: f64, first_frequency: f64, stiffening: bool) -> crate::BodyInfo {
        crate::BodyInfo {
            name: "body",
            base: "body",
            declared: "Body",
            source: "body.body",
            motion: crate::MotionKind::Planar,
            n_modes: 0,
            rigid_coordinates: 3,
            rigid_velocities: 3,
            coordinates: &[],
            velocities: &[],
            loads: &[],
            length,
            stations: &[],
            mode_shapes: &[],
            tip_modes: &[],
            mode_slopes: &[],
            first_frequency,
            stiffening,
        }
    }

    /// The spectral gate's ratio: the shipped slew's largest rates against the 16-mode beam's
    /// first frequency are far below the gate, a spin at the first frequency is at 1, and the
    /// origin's acceleration counts with its centripetal part.
    #[test]
    fn the_driving_ratio_measures_the_rigid_motion_against_the_first_frequency() {
        let planar = rigid_planar(2.0, 90.0, false);
        let slew = driving_ratio(&planar, &[0.0, 0.0, 1.0], &[0.0, 0.0, 0.5]);
        assert!((slew - 1.5 / 8100.0).abs() < 1e-15, "{slew}");
        assert!(slew < ValidityThresholds::default().spectral_gate);
        assert_eq!(driving_ratio(&planar, &[0.0, 0.0, 90.0], &[0.0; 3]), 1.0);
        // V = (0, 3) m/s turning at 2 rad/s: a = ω × V = (−6, 0) m/s², over ℓ = 2 m.
        let turning = driving_ratio(&planar, &[0.0, 3.0, 2.0], &[0.0; 3]);
        assert!((turning - (4.0 + 3.0) / 8100.0).abs() < 1e-15, "{turning}");
        let spatial = crate::BodyInfo {
            motion: crate::MotionKind::Spatial,
            ..planar
        };
        let r = driving_ratio(
            &spatial,
            &[0.0, 0.0, 0.0, 0.0, 3.0, 4.0],
            &[0.0, 0.0, 0.0, 0.0, 0.0, 2.0],
        );
        assert!((r - (25.0 + 2.0) / 8100.0).abs() < 1e-15, "{r}");
        let rigid = crate::BodyInfo {
            first_frequency: f64::INFINITY,
            ..planar
        };
        assert_eq!(driving_ratio(&rigid, &[0.0; 3], &[0.0; 3]), f64::INFINITY);
    }

    /// A body starting from rest: `|ω0|` and `|ω1|` both start at zero, and `|ω1|` is large
    /// against `|ω0|` while both are tiny. Against the body's first elastic frequency the
    /// ratio is what it is: silent at `4.4e-4` rad/s (the tutorial arm's first output, which
    /// the fixed 1e-3 rad/s floor alarmed at 0.44), a crossing at a tenth of the frequency.
    #[test]
    fn the_rate_ratio_is_defined_from_rest() {
        let info = rigid_planar(1.5, 8.642, true);
        let start = ValiditySample {
            omega0: 3.0e-5,
            omega1: 4.4e-4,
            rotation1: 1e-7,
            deflection_ratio: 1e-6,
            slope: 1e-6,
        };
        let mut m = ValidityMonitor::for_body(ValidityThresholds::default(), &info);
        assert!(m.observe(0.01, &start).is_empty());
        assert!((m.worst()[0] - 4.4e-4 / 8.642).abs() < 1e-15);
        let fast = ValiditySample {
            omega1: 0.9,
            ..start
        };
        let v = m.observe(0.02, &fast);
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].reason, ValidityReason::RateRatio);
        assert!((v[0].value - 0.9 / 8.642).abs() < 1e-15);
        // A floor the scene gives wins: the old 1e-3 rad/s alarms at the first output.
        let own = ValidityThresholds {
            omega_ref: Some(1e-3),
            ..ValidityThresholds::default()
        };
        let mut m = ValidityMonitor::for_body(own, &info);
        assert_eq!(m.observe(0.01, &start)[0].reason, ValidityReason::RateRatio);
    }
}
