//! The planner's error and cost models, free of runs: what a probe's numbers predict for a
//! setting the planner did not run.
//!
//! * Fixed-step methods of order `p`: from the runs at `h` and `h/2`, the error at `h/2` is
//!   `|y_h − y_{h/2}| / (2^p − 1)` (Richardson) and scales as `h^p`.
//! * Dormand–Prince: the error is taken proportional to the tolerance (tolerance
//!   proportionality), so from runs at `r1 > r2` the error at `r2` is `|y_{r1} − y_{r2}| · r2 /
//!   (r1 − r2)`; its step count grows as `r^{-1/5}`.
//! * The perturbation model's own error is `C ε²` times the size of what is measured (theory
//!   4.1, 6.2: the neglected terms are quadratic in the first-order motion), with `ε` the
//!   largest of the first-order run's validity measures.
//! * Without geometric stiffening the elastic response is wrong at `O(Ω²/ω1²)` (theory §6.1: the
//!   one-mode estimate `ω² = ω1² + (k − 1)Ω²`, `k ≈ 3` for a uniform beam).

/// The errors a candidate is judged on: tip deflection (m) and attitude (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Errors {
    pub tip: f64,
    pub attitude: f64,
}

impl Errors {
    pub fn new(tip: f64, attitude: f64) -> Self {
        Errors { tip, attitude }
    }

    pub fn plus(self, o: Errors) -> Errors {
        Errors::new(self.tip + o.tip, self.attitude + o.attitude)
    }

    pub fn scaled(self, s: f64) -> Errors {
        Errors::new(self.tip * s, self.attitude * s)
    }

    /// The error on what the plan is asked about, in its unit: the largest of those selected.
    pub fn on(&self, target: Target) -> f64 {
        match target {
            Target::Tip => self.tip,
            Target::Attitude => self.attitude,
            Target::Both => self.tip.max(self.attitude),
        }
    }
}

/// What `--tol` bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// The tip deflection's largest error over the output times, m.
    Tip,
    /// The attitude's largest error, rad (planar |θ − θ_ref|; spatial the rotation angle).
    Attitude,
    /// Both, each against the same number (m and rad).
    Both,
}

/// The constant of the perturbation model's `C ε²` estimate. The measured own errors on the
/// three planned scenes are 0.4 to 2 times `ε²` (slew θ: 2.5e-10 rad at ε² = 1.6e-10 and a 1 rad
/// turn); 4 keeps the estimate above them.
pub const PERTURBATION_C: f64 = 4.0;

/// `k` of theory §6.1's one-mode estimate `ω² = ω1² + (k − 1)Ω²` (uniform cantilever, 3.05).
pub const STIFFENING_K: f64 = 3.0;

/// `Ω/ω1` above which a body is stiffened whatever the estimate (theory §6.1: without K_G the
/// error "was catastrophic at Ω/ω1 ≈ 0.25" in a root frame).
pub const STIFFEN_ALWAYS_ABOVE: f64 = 0.25;

/// The relative error of the elastic response without geometric stiffening at spin `omega`
/// against the first frequency `omega1`.
pub fn stiffening_error(omega: f64, omega1: f64) -> f64 {
    if omega1 <= 0.0 {
        return f64::INFINITY;
    }
    STIFFENING_K * (omega / omega1).powi(2)
}

/// The perturbation model's own error: `C ε²` times the measured scales.
pub fn perturbation_error(eps: f64, scale: Errors) -> Errors {
    scale.scaled(PERTURBATION_C * eps * eps)
}

/// A fixed-step method's error model from its runs at `coarse` and `coarse / 2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepModel {
    /// Order of the method.
    pub order: i32,
    /// The finer probe's step, s, and its estimated errors.
    pub step: f64,
    pub error: Errors,
}

impl StepModel {
    /// From the differences `diff` between the runs at `2·fine` and `fine`.
    pub fn richardson(order: i32, fine: f64, diff: Errors) -> Self {
        let f = 1.0 / (2f64.powi(order) - 1.0);
        StepModel {
            order,
            step: fine,
            error: diff.scaled(f),
        }
    }

    pub fn error_at(&self, h: f64) -> Errors {
        self.error.scaled((h / self.step).powi(self.order))
    }

    /// The largest step not above `h_max` whose estimated error on `target` is at most
    /// `budget`, on the grid `interval / k` (so that steps end on the output times).
    pub fn step_for(&self, budget: f64, target: Target, h_max: f64, interval: f64) -> Option<f64> {
        let e = self.error.on(target);
        let raw = if e > 0.0 {
            self.step * (budget / e).powf(1.0 / self.order as f64)
        } else {
            f64::INFINITY
        };
        on_grid(raw.min(h_max), interval)
    }
}

/// The largest step `interval / k` (k = 1, 2, …) not above `h`; `None` below `interval / 1e6`.
pub fn on_grid(h: f64, interval: f64) -> Option<f64> {
    if h.is_nan() || h <= 0.0 {
        return None;
    }
    let k = (interval / h * (1.0 - 1e-12)).ceil().max(1.0);
    (k <= 1e6).then(|| interval / k)
}

/// Dormand–Prince's error and step-count model from runs at tolerances `r1 > r2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TolModel {
    pub rtol: f64,
    pub error: Errors,
    /// The probes' tolerances and step counts, loosest first.
    pub probes: [(f64, f64); 2],
}

impl TolModel {
    pub fn from_pair(r1: f64, r2: f64, diff: Errors, steps: [usize; 2]) -> Self {
        TolModel {
            rtol: r2,
            error: diff.scaled(r2 / (r1 - r2)),
            probes: [(r1, steps[0] as f64), (r2, steps[1] as f64)],
        }
    }

    pub fn error_at(&self, rtol: f64) -> Errors {
        self.error.scaled(rtol / self.rtol)
    }

    /// Steps as `rtol^(−a)` from the nearer probe, `a` fitted to the two probes within
    /// [0, 1/5]: 1/5 for an accuracy-limited step, near 0 where the stiffest mode's stability
    /// holds the step down whatever the tolerance.
    pub fn steps_at(&self, rtol: f64) -> f64 {
        let [(r1, s1), (r2, s2)] = self.probes;
        let a = ((s2 / s1).ln() / (r1 / r2).ln()).clamp(0.0, 0.2);
        let (r, s) = if (rtol / r1).ln().abs() < (rtol / r2).ln().abs() {
            (r1, s1)
        } else {
            (r2, s2)
        };
        s * (r / rtol).powf(a)
    }

    /// The loosest tolerance of the 1-2-5 ladder in `[1e-12, max]` whose estimated error is
    /// within `budget`.
    pub fn rtol_for(&self, budget: f64, target: Target, max: f64) -> Option<f64> {
        let e = self.error.on(target);
        let raw = if e > 0.0 { self.rtol * budget / e } else { max };
        one_two_five_below(raw.min(max)).filter(|r| *r >= 1e-12)
    }
}

/// The largest of 1, 2, 5 × 10^k not above `v`.
pub fn one_two_five_below(v: f64) -> Option<f64> {
    if !v.is_finite() || v <= 0.0 {
        return None;
    }
    let e = v.log10().floor();
    let base = 10f64.powf(e);
    let m = v / base;
    let d = if m >= 5.0 * (1.0 - 1e-12) {
        5.0
    } else if m >= 2.0 * (1.0 - 1e-12) {
        2.0
    } else {
        1.0
    };
    // Rounded to a short decimal, so that the scene file says 2e-7, not 1.9999999999999998e-7.
    let r: f64 = format!("{:.0e}", d * base).parse().ok()?;
    Some(r)
}

/// What the modes beyond the last of `modal_tip` would add to the tip, m, from a power law
/// `c_k = C k^(−p)` fitted (least squares in logs) to the modes of the upper half that carry
/// more than 1e-6 of the largest: `Σ_{k>N} C k^(−p) ≈ C N^(1−p) / (p − 1)`. `None` where fewer
/// than two modes carry anything there or the fit does not decay faster than `1/k` (the sum
/// would not converge: no estimate rather than a wrong one). Modes a load leaves at rest by
/// symmetry (`c_k = 0`) are skipped, not fitted as zero.
pub fn tail_beyond(modal_tip: &[f64]) -> Option<(f64, f64)> {
    let n = modal_tip.len();
    let peak = modal_tip.iter().copied().fold(0.0, f64::max);
    let pts: Vec<(f64, f64)> = modal_tip
        .iter()
        .enumerate()
        .skip(n / 2)
        .filter(|(_, c)| **c > 1e-6 * peak)
        .map(|(k, c)| (((k + 1) as f64).ln(), c.ln()))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let m = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / m, sy / m);
    let sxx: f64 = pts.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let p = -sxy / sxx;
    if p.is_nan() || p <= 1.0 {
        return None;
    }
    let c = (my + p * mx).exp();
    // Half the modes carry the tip where the fit found them (a load at a symmetry point
    // excites every other mode): scale the sum by the share of the fitted modes that carry.
    let share = m / (n - n / 2) as f64;
    Some((share * c * (n as f64).powf(1.0 - p) / (p - 1.0), p))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A method with error exactly `C h^4`: Richardson from two steps gives the step that
    /// meets a budget, to the grid.
    #[test]
    fn richardson_recovers_the_step_of_an_exact_power_law() {
        let c = 3.0e5;
        let err = |h: f64| Errors::new(c * h.powi(4), 0.1 * c * h.powi(4));
        let (h1, h2) = (1e-2, 5e-3);
        let diff = Errors::new(
            err(h1).tip - err(h2).tip,
            err(h1).attitude - err(h2).attitude,
        );
        let m = StepModel::richardson(4, h2, diff);
        assert!((m.error.tip - err(h2).tip).abs() < 1e-12 * err(h2).tip);
        assert!((m.error_at(1e-3).tip - err(1e-3).tip).abs() < 1e-9 * err(1e-3).tip);
        // Budget 1e-6 on the tip: h = (1e-6 / c)^(1/4) = 1.35e-3, on the grid 0.01/k: 1/8 → 1.25e-3.
        let h = m.step_for(1e-6, Target::Tip, 1e-2, 1e-2).unwrap();
        assert!((h - 1.25e-3).abs() < 1e-15, "{h}");
        assert!(err(h).tip <= 1e-6 && err(0.01 / 7.0).tip > 1e-6);
        // The attitude is 10x smaller: a larger step.
        let ha = m.step_for(1e-6, Target::Attitude, 1e-2, 1e-2).unwrap();
        assert!((ha - 0.01 / 5.0).abs() < 1e-15, "{ha}");
        // Both: the tighter of the two.
        assert_eq!(m.step_for(1e-6, Target::Both, 1e-2, 1e-2), Some(h));
        // No measurable error: the largest step allowed.
        let zero = StepModel::richardson(4, h2, Errors::default());
        assert_eq!(zero.step_for(1e-9, Target::Tip, 1e-2, 1e-2), Some(1e-2));
    }

    #[test]
    fn the_step_grid_ends_on_the_output_times() {
        assert_eq!(on_grid(1e-2, 1e-2), Some(1e-2));
        assert_eq!(on_grid(0.011, 1e-2), Some(1e-2));
        assert_eq!(on_grid(0.004, 1e-2), Some(1e-2 / 3.0));
        assert_eq!(on_grid(0.0, 1e-2), None);
        assert_eq!(on_grid(f64::NAN, 1e-2), None);
        assert_eq!(on_grid(1e-12, 1e-2), None);
    }

    #[test]
    fn tolerances_are_chosen_from_the_ladder() {
        assert_eq!(one_two_five_below(3.7e-7), Some(2e-7));
        assert_eq!(one_two_five_below(5e-3), Some(5e-3));
        assert_eq!(one_two_five_below(1e-3), Some(1e-3));
        assert_eq!(one_two_five_below(9.99e-9), Some(5e-9));
        assert_eq!(one_two_five_below(0.0), None);
        // Error = 50 · rtol exactly: runs at 1e-5 and 1e-7 differ by 50 (1e-5 − 1e-7).
        let e = |r: f64| 50.0 * r;
        // Steps 1000 · (1e-7 / rtol)^(1/5): 398 at 1e-5.
        let s = |r: f64| 1000.0 * (1e-7 / r).powf(0.2);
        let m = TolModel::from_pair(
            1e-5,
            1e-7,
            Errors::new(e(1e-5) - e(1e-7), 0.0),
            [s(1e-5).round() as usize, 1000],
        );
        assert!((m.error.tip - e(1e-7)).abs() < 1e-15);
        // Budget 1e-6: rtol 2e-8 exactly, at 1000 · 5^(1/5) steps.
        assert_eq!(m.rtol_for(1e-6, Target::Tip, 1e-3), Some(2e-8));
        assert!((m.steps_at(2e-8) / s(2e-8) - 1.0).abs() < 1e-3);
        assert!((m.steps_at(1e-3) / s(1e-3) - 1.0).abs() < 1e-3);
        // Stability-limited: as many steps at every tolerance.
        let flat = TolModel::from_pair(1e-5, 1e-7, Errors::new(1e-9, 0.0), [1000, 1000]);
        assert_eq!(flat.steps_at(1e-3), 1000.0);
        assert_eq!(m.rtol_for(1e-20, Target::Tip, 1e-3), None);
    }

    /// An exact power law over every mode and over every other mode (a symmetric load).
    #[test]
    fn the_tail_of_a_power_law() {
        let c: Vec<f64> = (1..=32).map(|k| 2e-3 * (k as f64).powf(-3.0)).collect();
        let (tail, p) = tail_beyond(&c).unwrap();
        assert!((p - 3.0).abs() < 1e-9, "{p}");
        // Σ_{k>32} 2e-3 k^-3 = 9.5e-8 (to 1.6 %, the integral's error at N = 32).
        let exact: f64 = (33..200_000).map(|k| 2e-3 * (k as f64).powf(-3.0)).sum();
        assert!((tail / exact - 1.0).abs() < 0.05, "{tail} vs {exact}");
        let odd: Vec<f64> = c
            .iter()
            .enumerate()
            .map(|(k, v)| if k % 2 == 1 { *v } else { 0.0 })
            .collect();
        let (tail_odd, _) = tail_beyond(&odd).unwrap();
        let exact_odd: f64 = (33..200_000)
            .filter(|k| k % 2 == 0)
            .map(|k| 2e-3 * (k as f64).powf(-3.0))
            .sum();
        assert!(
            (tail_odd / exact_odd - 1.0).abs() < 0.1,
            "{tail_odd} vs {exact_odd}"
        );
        // No decay faster than 1/k, or nothing to fit: no estimate.
        assert_eq!(tail_beyond(&[1e-3; 16]), None);
        assert_eq!(tail_beyond(&[1.0, 0.0, 0.0, 0.0]), None);
    }

    #[test]
    fn stiffening_and_perturbation_estimates() {
        assert_eq!(stiffening_error(0.0, 3.8), 0.0);
        assert!((stiffening_error(0.38, 3.8) - 0.03).abs() < 1e-15);
        assert!(stiffening_error(1.0, 0.0).is_infinite());
        let e = perturbation_error(1e-5, Errors::new(2.5e-5, 1.0));
        assert!((e.attitude - 4e-10).abs() < 1e-24);
        assert!((e.tip - 1e-14).abs() < 1e-28);
        assert_eq!(Errors::new(1.0, 3.0).on(Target::Both), 3.0);
        assert_eq!(Errors::new(1.0, 3.0).on(Target::Tip), 1.0);
    }
}
