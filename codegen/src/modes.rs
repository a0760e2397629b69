//! Admissible functions for a transverse field on a line [a, b] (L = b − a, ξ = x − a):
//! value and first two x-derivatives of every mode at a station.
//!
//! The beam families are the uniform-beam eigenfunctions written with decaying exponentials
//! e^{−βξ}, e^{−β(L−ξ)} instead of cosh/sinh, so that the values stay O(1) and keep full
//! relative accuracy for high modes (the textbook form cancels two terms of size e^{βL}).

use crate::spec::Family;
use std::f64::consts::PI;

/// Roots of the beam frequency equations, by Newton's method to machine precision.
///
/// `cos(z) cosh(z) = c` is solved as `cos(z) − c·sech(z) = 0`, whose terms stay O(1).
fn beam_roots(n: usize, c: f64, first_guess_index: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let mut z = (2 * (k + first_guess_index) + 1) as f64 * PI / 2.0;
            for _ in 0..100 {
                let e = (-z).exp();
                let sech = 2.0 * e / (1.0 + e * e);
                let tanh = (1.0 - e * e) / (1.0 + e * e);
                let f = z.cos() - c * sech;
                let df = -z.sin() + c * sech * tanh;
                let dz = f / df;
                z -= dz;
                if dz.abs() <= 2.0 * f64::EPSILON * z {
                    break;
                }
            }
            z
        })
        .collect()
}

/// The first `n` positive roots β_kL of `cos(βL) cosh(βL) = 1` other than 0 (free–free beam):
/// 4.730040744862704, 7.853204624095838, 10.99560783800167, …, ≈ (2k+1)π/2.
pub fn free_free_roots(n: usize) -> Vec<f64> {
    beam_roots(n, 1.0, 1)
}

/// The first `n` roots β_kL of `cos(βL) cosh(βL) = −1` (clamped–free beam):
/// 1.875104068711961, 4.694091132974175, 7.854757438237613, …, ≈ (2k−1)π/2.
pub fn clamped_free_roots(n: usize) -> Vec<f64> {
    beam_roots(n, -1.0, 0)
}

/// One beam mode in the stable form
/// φ(ξ) = A e^{−βξ} + B e^{−β(L−ξ)} + C cos βξ + D sin βξ.
#[derive(Clone, Debug, PartialEq)]
struct BeamMode {
    beta: f64,
    a: f64,
    b: f64,
    c: f64,
    d: f64,
}

impl BeamMode {
    /// Free–free: φ = cosh βξ + cos βξ − σ(sinh βξ + sin βξ),
    /// σ = (cosh βL − cos βL)/(sinh βL − sin βL); φ(0) = 2.
    fn free_free(root: f64, len: f64) -> Self {
        let (e, c, s) = ((-root).exp(), root.cos(), root.sin());
        let den = 1.0 - e * e - 2.0 * e * s;
        let sigma = (1.0 + e * e - 2.0 * e * c) / den;
        BeamMode {
            beta: root / len,
            a: 0.5 * (1.0 + sigma),
            // ½(1 − σ)e^{βL}, with 1 − σ = 2e^{−βL}(cos − sin − e^{−βL})/den.
            b: (c - s - e) / den,
            c: 1.0,
            d: -sigma,
        }
    }

    /// Clamped at ξ = 0, free at ξ = L: φ = cosh βξ − cos βξ − σ(sinh βξ − sin βξ),
    /// σ = (cosh βL + cos βL)/(sinh βL + sin βL); φ(L) = ±2.
    fn clamped_free(root: f64, len: f64) -> Self {
        let (e, c, s) = ((-root).exp(), root.cos(), root.sin());
        let den = 1.0 - e * e + 2.0 * e * s;
        let sigma = (1.0 + e * e + 2.0 * e * c) / den;
        BeamMode {
            beta: root / len,
            a: 0.5 * (1.0 + sigma),
            b: (s - c - e) / den,
            c: -1.0,
            d: sigma,
        }
    }

    /// (φ, φ', φ'') at ξ ∈ [0, L].
    fn eval(&self, xi: f64, len: f64) -> [f64; 3] {
        let u = (-self.beta * xi).exp();
        let v = (-self.beta * (len - xi)).exp();
        let (sn, cs) = (self.beta * xi).sin_cos();
        let (au, bv) = (self.a * u, self.b * v);
        let (cc, ds) = (self.c * cs, self.d * sn);
        [
            au + bv + cc + ds,
            self.beta * (-au + bv - self.c * sn + self.d * cs),
            self.beta * self.beta * (au + bv - cc - ds),
        ]
    }
}

#[derive(Clone, Debug, PartialEq)]
enum Shapes {
    Beam(Vec<BeamMode>),
    /// φ_i = ξ^{i+1}/L^{i+1}, i = 1..=n.
    Polynomial(usize),
    /// φ_k = sin((2k − 1)π ξ / 2L), k = 1..=n: the fixed–free rod.
    Rod(usize),
    /// Values at nodes (a modal table): node positions, and per mode its values and the
    /// slopes estimated there; interpolated by cubic Hermite pieces. No nodes: zero.
    Nodes {
        s: Vec<f64>,
        values: Vec<Vec<f64>>,
        slopes: Vec<Vec<f64>>,
    },
}

/// The slope at `t` of the parabola through three nodes (Lagrange's form).
fn parabola_slope(x: [f64; 3], v: [f64; 3], t: f64) -> f64 {
    let l0 = ((t - x[1]) + (t - x[2])) / ((x[0] - x[1]) * (x[0] - x[2]));
    let l1 = ((t - x[0]) + (t - x[2])) / ((x[1] - x[0]) * (x[1] - x[2]));
    let l2 = ((t - x[0]) + (t - x[1])) / ((x[2] - x[0]) * (x[2] - x[1]));
    l0 * v[0] + l1 * v[1] + l2 * v[2]
}

/// Slopes at the nodes `s` (strictly increasing, two or more) of the values `v`: the
/// three-point parabola's (second order, exact for quadratics), the chord with two nodes.
fn node_slopes(s: &[f64], v: &[f64]) -> Vec<f64> {
    let n = s.len();
    if n == 2 {
        let d = (v[1] - v[0]) / (s[1] - s[0]);
        return vec![d, d];
    }
    (0..n)
        .map(|j| {
            let c = j.clamp(1, n - 2);
            parabola_slope([s[c - 1], s[c], s[c + 1]], [v[c - 1], v[c], v[c + 1]], s[j])
        })
        .collect()
}

/// Value and x-derivatives of every mode at one station.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ModeValues {
    pub phi: Vec<f64>,
    pub dphi: Vec<f64>,
    pub ddphi: Vec<f64>,
}

/// The admissible functions of one field on the line [a, b], each multiplied by a scale
/// factor (1 until [`ModeSet::set_scales`] is called; `body` uses it to mass-normalise).
#[derive(Clone, Debug, PartialEq)]
pub struct ModeSet {
    shapes: Shapes,
    start: f64,
    len: f64,
    scales: Vec<f64>,
}

impl ModeSet {
    /// The family's functions on [start, end]; requires start < end (checked by the caller).
    /// Free–free and clamped–free modes are the uniform-beam eigenfunctions (rigid modes
    /// excluded; clamped at `start`), unnormalised with max |φ| ≈ 2; polynomial modes are
    /// ((x − start)/L)^{i+1}, i = 1..=modes.
    pub fn new(family: Family, start: f64, end: f64) -> Self {
        let len = end - start;
        let shapes = match family {
            Family::FreeFreeBeam { modes } => Shapes::Beam(
                free_free_roots(modes)
                    .into_iter()
                    .map(|r| BeamMode::free_free(r, len))
                    .collect(),
            ),
            Family::ClampedFreeBeam { modes } => Shapes::Beam(
                clamped_free_roots(modes)
                    .into_iter()
                    .map(|r| BeamMode::clamped_free(r, len))
                    .collect(),
            ),
            Family::Polynomial { modes } => Shapes::Polynomial(modes),
            Family::ClampedFreeRod { modes } => Shapes::Rod(modes),
            // A table's shapes come from `ModeSet::tabulated`; without nodes they are zero.
            Family::Table { .. } => Shapes::Nodes {
                s: Vec::new(),
                values: vec![Vec::new(); family.modes()],
                slopes: vec![Vec::new(); family.modes()],
            },
        };
        ModeSet {
            shapes,
            start,
            len,
            scales: vec![1.0; family.modes()],
        }
    }

    /// Shapes known at nodes (a modal table's): `values[k][j]` is mode k at `s[j]` (two or
    /// more nodes, strictly increasing, spanning `[start, end]`). Between nodes a cubic
    /// Hermite piece through the nodes' values with three-point slopes: values exact at the
    /// nodes, slopes to second order in the spacing.
    pub fn tabulated(start: f64, end: f64, s: Vec<f64>, values: Vec<Vec<f64>>) -> Self {
        let slopes = values.iter().map(|v| node_slopes(&s, v)).collect();
        let n = values.len();
        ModeSet {
            shapes: Shapes::Nodes { s, values, slopes },
            start,
            len: end - start,
            scales: vec![1.0; n],
        }
    }

    /// Number of modes n.
    pub fn len(&self) -> usize {
        self.scales.len()
    }

    /// True when the set has no modes.
    pub fn is_empty(&self) -> bool {
        self.scales.is_empty()
    }

    /// Multiply mode i by `scales[i]` (replacing earlier factors). `scales.len()` must be n.
    pub fn set_scales(&mut self, scales: Vec<f64>) {
        debug_assert_eq!(scales.len(), self.scales.len());
        self.scales = scales;
    }

    /// The wavenumbers β_i = (β_iL)/L of the beam families (empty for polynomials).
    pub fn wavenumbers(&self) -> Vec<f64> {
        match &self.shapes {
            Shapes::Beam(m) => m.iter().map(|m| m.beta).collect(),
            Shapes::Polynomial(_) | Shapes::Nodes { .. } => Vec::new(),
            Shapes::Rod(n) => (1..=*n)
                .map(|k| (2 * k - 1) as f64 * std::f64::consts::PI / (2.0 * self.len))
                .collect(),
        }
    }

    /// φ_i, dφ_i/dx, d²φ_i/dx² at the line coordinate x (meant for x in [a, b]).
    pub fn eval(&self, x: f64) -> ModeValues {
        let n = self.len();
        let mut out = ModeValues {
            phi: Vec::with_capacity(n),
            dphi: Vec::with_capacity(n),
            ddphi: Vec::with_capacity(n),
        };
        let xi = x - self.start;
        match &self.shapes {
            Shapes::Beam(modes) => {
                for (m, s) in modes.iter().zip(&self.scales) {
                    let [p, dp, ddp] = m.eval(xi, self.len);
                    out.phi.push(s * p);
                    out.dphi.push(s * dp);
                    out.ddphi.push(s * ddp);
                }
            }
            Shapes::Polynomial(_) => {
                let t = xi / self.len;
                for (i, s) in (1..=n).zip(&self.scales) {
                    let k = i as i32 + 1;
                    let kf = k as f64;
                    out.phi.push(s * t.powi(k));
                    out.dphi.push(s * kf * t.powi(k - 1) / self.len);
                    out.ddphi
                        .push(s * kf * (kf - 1.0) * t.powi(k - 2) / (self.len * self.len));
                }
            }
            Shapes::Rod(_) => {
                for (beta, s) in self.wavenumbers().into_iter().zip(&self.scales) {
                    let (sn, cs) = (beta * xi).sin_cos();
                    out.phi.push(s * sn);
                    out.dphi.push(s * beta * cs);
                    out.ddphi.push(-s * beta * beta * sn);
                }
            }
            Shapes::Nodes { s, values, slopes } => {
                if s.len() < 2 {
                    out.phi = vec![0.0; n];
                    out.dphi = vec![0.0; n];
                    out.ddphi = vec![0.0; n];
                    return out;
                }
                let j = s.partition_point(|&sj| sj <= x).clamp(1, s.len() - 1) - 1;
                let h = s[j + 1] - s[j];
                let t = (x - s[j]) / h;
                let (t2, t3) = (t * t, t * t * t);
                let basis = [
                    [
                        2.0 * t3 - 3.0 * t2 + 1.0,
                        6.0 * t2 - 6.0 * t,
                        12.0 * t - 6.0,
                    ],
                    [t3 - 2.0 * t2 + t, 3.0 * t2 - 4.0 * t + 1.0, 6.0 * t - 4.0],
                    [-2.0 * t3 + 3.0 * t2, -6.0 * t2 + 6.0 * t, -12.0 * t + 6.0],
                    [t3 - t2, 3.0 * t2 - 2.0 * t, 6.0 * t - 2.0],
                ];
                for ((v, d), sc) in values.iter().zip(slopes).zip(&self.scales) {
                    let c = [v[j], h * d[j], v[j + 1], h * d[j + 1]];
                    let at = |r: usize| (0..4).map(|k| basis[k][r] * c[k]).sum::<f64>();
                    out.phi.push(sc * at(0));
                    out.dphi.push(sc * at(1) / h);
                    out.ddphi.push(sc * at(2) / (h * h));
                }
            }
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // index loops read like the formulas
mod tests {
    use super::*;
    use crate::quadrature::GaussLegendre;

    #[test]
    fn roots_match_published_values() {
        let ff = free_free_roots(4);
        let ff_ref = [4.7300407449, 7.8532046241, 10.9956078380, 14.1371654913];
        let cf = clamped_free_roots(4);
        let cf_ref = [1.8751040687, 4.6940911330, 7.8547574382, 10.9955407349];
        for k in 0..4 {
            assert!((ff[k] - ff_ref[k]).abs() < 1e-10, "ff {k}: {}", ff[k]);
            assert!((cf[k] - cf_ref[k]).abs() < 1e-10, "cf {k}: {}", cf[k]);
        }
        // The roots satisfy their equations to the rounding of z itself (|d cos/dz| ≈ 1):
        // cos·cosh ∓ 1 evaluated as cos ∓ sech.
        for z in free_free_roots(40) {
            assert!(
                (z.cos() - 1.0 / z.cosh()).abs() < 4.0 * f64::EPSILON * z,
                "{z}"
            );
        }
        for z in clamped_free_roots(40) {
            assert!(
                (z.cos() + 1.0 / z.cosh()).abs() < 4.0 * f64::EPSILON * z,
                "{z}"
            );
        }
    }

    /// The stable form equals the textbook cosh/sinh form to the latter's own rounding error,
    /// which grows like ε·cosh(βL) (the cancellation the stable form avoids).
    #[test]
    fn stable_form_equals_textbook_form_for_low_modes() {
        let len = 1.7;
        let ff = ModeSet::new(Family::FreeFreeBeam { modes: 3 }, 0.3, 0.3 + len);
        let cf = ModeSet::new(Family::ClampedFreeBeam { modes: 3 }, 0.3, 0.3 + len);
        let rff = free_free_roots(3);
        let rcf = clamped_free_roots(3);
        for j in 0..=10 {
            let xi = len * j as f64 / 10.0;
            let vf = ff.eval(0.3 + xi);
            let vc = cf.eval(0.3 + xi);
            for i in 0..3 {
                let tol = 1e-15 * rff[i].cosh();
                let (z, b) = (rff[i], rff[i] / len);
                let sg = (z.cosh() - z.cos()) / (z.sinh() - z.sin());
                let t = (b * xi).cosh() + (b * xi).cos() - sg * ((b * xi).sinh() + (b * xi).sin());
                let tdd = b
                    * b
                    * ((b * xi).cosh() - (b * xi).cos() - sg * ((b * xi).sinh() - (b * xi).sin()));
                assert!(
                    (vf.phi[i] - t).abs() < tol,
                    "ff {i} at {xi}: {:e}",
                    vf.phi[i] - t
                );
                assert!((vf.ddphi[i] - tdd).abs() < tol * b * b, "ff'' {i} at {xi}");
                let tol = 1e-15 * rcf[i].cosh();
                let (z, b) = (rcf[i], rcf[i] / len);
                let sg = (z.cosh() + z.cos()) / (z.sinh() + z.sin());
                let t = (b * xi).cosh() - (b * xi).cos() - sg * ((b * xi).sinh() - (b * xi).sin());
                let td = b
                    * ((b * xi).sinh() + (b * xi).sin() - sg * ((b * xi).cosh() - (b * xi).cos()));
                assert!((vc.phi[i] - t).abs() < tol, "cf {i} at {xi}");
                assert!((vc.dphi[i] - td).abs() < tol * b, "cf' {i} at {xi}");
            }
        }
    }

    #[test]
    fn boundary_conditions_hold() {
        let (a, b) = (-1.0, 2.0);
        let ff = ModeSet::new(Family::FreeFreeBeam { modes: 40 }, a, b);
        let cf = ModeSet::new(Family::ClampedFreeBeam { modes: 40 }, a, b);
        let beta = ff.wavenumbers();
        for x in [a, b] {
            let v = ff.eval(x);
            for i in 0..40 {
                // Free ends: φ'' = φ''' = 0; φ'' is O(β²), so compare relative to that.
                assert!(
                    v.ddphi[i].abs() < 1e-12 * beta[i] * beta[i],
                    "ff {i} at {x}"
                );
                assert!(
                    (v.phi[i].abs() - 2.0).abs() < 1e-12,
                    "ff |φ| = 2 at the ends"
                );
            }
        }
        let v = cf.eval(a);
        let beta = cf.wavenumbers();
        for i in 0..40 {
            assert!(v.phi[i].abs() < 1e-14 && v.dphi[i].abs() < 1e-13 * beta[i]);
        }
        let v = cf.eval(b);
        for i in 0..40 {
            assert!(v.ddphi[i].abs() < 1e-12 * beta[i] * beta[i]);
        }
    }

    /// High modes stay O(1) and orthogonal: ∫φ_iφ_j dx = L δ_ij for free–free and
    /// clamped–free modes up to mode 40 (βL ≈ 127, where cosh βL ≈ 1e55).
    #[test]
    fn mode_40_is_orthogonal_and_bounded() {
        let (a, b) = (0.0, 3.0);
        let rule = GaussLegendre::new(8).composite(a, b, 4 * 40 + 8);
        for family in [
            Family::FreeFreeBeam { modes: 40 },
            Family::ClampedFreeBeam { modes: 40 },
        ] {
            let set = ModeSet::new(family, a, b);
            let vals: Vec<ModeValues> = rule.iter().map(|(x, _)| set.eval(*x)).collect();
            let mut max_abs: f64 = 0.0;
            for v in &vals {
                max_abs = max_abs.max(v.phi[39].abs());
            }
            assert!(max_abs <= 2.0 + 1e-12, "{family:?}: max |φ_40| = {max_abs}");
            for i in [0, 20, 37, 38, 39] {
                for j in [0, 20, 37, 38, 39] {
                    let g: f64 = rule
                        .iter()
                        .zip(&vals)
                        .map(|((_, w), v)| w * v.phi[i] * v.phi[j])
                        .sum();
                    let exact = if i == j { b - a } else { 0.0 };
                    assert!((g - exact).abs() < 1e-11, "{family:?} ({i},{j}): {g}");
                }
            }
        }
    }

    #[test]
    fn polynomial_modes_and_derivatives() {
        let set = ModeSet::new(Family::Polynomial { modes: 3 }, 1.0, 3.0);
        let v = set.eval(2.0); // ξ/L = 1/2
        assert_eq!(v.phi, vec![0.25, 0.125, 0.0625]);
        assert_eq!(v.dphi, vec![0.5, 0.375, 0.25]);
        assert_eq!(v.ddphi, vec![0.5, 0.75, 0.75]);
    }

    /// Tabulated shapes: the nodes' values exactly; a quadratic (on uneven nodes) exactly
    /// everywhere, value, slope and curvature, since the three-point slopes are exact for it;
    /// sin at third order between nodes.
    #[test]
    fn tabulated_shapes_interpolate() {
        let s = vec![0.0, 0.3, 0.5, 1.1, 1.6, 2.0];
        let q = |x: f64| 1.0 - 2.0 * x + 0.75 * x * x;
        let set = ModeSet::tabulated(0.0, 2.0, s.clone(), vec![s.iter().map(|&x| q(x)).collect()]);
        for &x in &s {
            assert_eq!(set.eval(x).phi[0], q(x));
        }
        for k in 0..=40 {
            let x = 2.0 * k as f64 / 40.0;
            let v = set.eval(x);
            assert!((v.phi[0] - q(x)).abs() < 1e-14, "{x}");
            assert!((v.dphi[0] - (-2.0 + 1.5 * x)).abs() < 1e-13, "{x}");
            assert!((v.ddphi[0] - 1.5).abs() < 1e-12, "{x}");
        }
        let err = |n: usize| {
            let s: Vec<f64> = (0..=n).map(|j| 2.0 * j as f64 / n as f64).collect();
            let set = ModeSet::tabulated(
                0.0,
                2.0,
                s.clone(),
                vec![s.iter().map(|x| x.sin()).collect()],
            );
            (0..200)
                .map(|k| 2.0 * (k as f64 + 0.5) / 200.0)
                .map(|x| (set.eval(x).phi[0] - x.sin()).abs())
                .fold(0.0, f64::max)
        };
        let order = (err(10) / err(40)).log(4.0);
        assert!((2.8..3.3).contains(&order), "{order}");
        // A table family without nodes is zero.
        let none = ModeSet::new(Family::Table { modes: Some(2) }, 0.0, 1.0);
        assert_eq!(none.eval(0.5).phi, vec![0.0, 0.0]);
    }
}
