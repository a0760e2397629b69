//! The quadratic foreshortening of a line body (theory §6.1, geometric stiffening).
//!
//! A point of the line at station `x` bends by `w = Σ φ_i q_i` and, because the line does not
//! stretch, moves back along it by `u(x) = −½ qᵀ G(x) q` with
//! `G_ij(x) = ∫_{x_o}^{x} φ_i'φ_j' dξ`, measured from the body-frame origin `x_o` (the point
//! that the frame holds). Carried through the kinetic energy, the rigid acceleration field
//! acting on this displacement is the axial pre-stress `N_0` of the zero-order motion, and its
//! coefficient of `q` in the elastic rows is exactly theory (G1): `K_G q` with `N_0` integrated
//! from each free end (from `b` for `x > x_o`, from `a` for `x < x_o`).

use super::{BodyIntegrals, LoadPointKind};
use crate::modes::ModeSet;
use crate::quadrature::GaussLegendre;

/// `G(x)` (n×n, row-major, symmetric) at every mass point and at every load station.
#[derive(Clone, Debug, PartialEq)]
pub struct Foreshortening {
    /// One per entry of [`BodyIntegrals::points`], in order.
    pub points: Vec<Vec<f64>>,
    /// One per load, in declaration order: `G` at a force's station (empty for a torque,
    /// which does no work on the axial displacement).
    pub loads: Vec<Vec<f64>>,
}

/// Panels and order of the rule for `G(x)`: as fine per unit length as the body's own rule.
const ORDER: usize = 8;

/// `G(x)` for line station `x` (line coordinate), by composite Gauss–Legendre from `x_o`.
fn g_at(
    modes: &ModeSet,
    rule: &GaussLegendre,
    panels_per_length: f64,
    x_o: f64,
    x: f64,
) -> Vec<f64> {
    let n = modes.len();
    let mut g = vec![0.0; n * n];
    if x == x_o {
        return g;
    }
    let panels = ((x - x_o).abs() * panels_per_length).ceil().max(1.0) as usize;
    // Orientation: ∫_{x_o}^{x}, negative weights when x < x_o.
    let (lo, hi, sign) = if x > x_o {
        (x_o, x, 1.0)
    } else {
        (x, x_o, -1.0)
    };
    for (xi, w) in rule.composite(lo, hi, panels) {
        let v = modes.eval(xi);
        for i in 0..n {
            for j in i..n {
                g[i * n + j] += sign * w * v.dphi[i] * v.dphi[j];
            }
        }
    }
    for i in 0..n {
        for j in 0..i {
            g[i * n + j] = g[j * n + i];
        }
    }
    g
}

impl BodyIntegrals {
    /// The foreshortening tables of this body (see the module notes). The origin must lie on
    /// the line: it is where the axial displacement is held at zero.
    pub fn foreshortening(&self) -> Result<Foreshortening, String> {
        let (a, b) = self.line;
        let x_o = self.origin_station;
        if !(a <= x_o && x_o <= b) {
            return Err(format!(
                "geometric stiffening holds the line axially at the body-frame origin, which must be \
                 on the line [{a}, {b}]; it is at {x_o}"
            ));
        }
        let n = self.n_modes;
        let rule = GaussLegendre::new(ORDER);
        // As fine as the integrals' own plan (4n + 8 panels over the line).
        let panels_per_length = (4 * n + 8) as f64 / (b - a);
        let at = |x: f64| g_at(&self.modes, &rule, panels_per_length, x_o, x);
        let points = self.points.iter().map(|p| at(p.x + x_o)).collect();
        let loads = self
            .loads
            .iter()
            .map(|l| match &l.kind {
                LoadPointKind::Force { x, .. } => at(x + x_o),
                LoadPointKind::Torque { .. } => Vec::new(),
            })
            .collect();
        Ok(Foreshortening { points, loads })
    }

    /// `(∫ X^k G_ij dm, ∫ |X^k G_ij| dm)` over the mass points (structural zeros as in
    /// [`BodyIntegrals::moment`]).
    pub fn fore_moment(
        &self,
        fore: &Foreshortening,
        x_power: u32,
        i: usize,
        j: usize,
    ) -> (f64, f64) {
        let n = self.n_modes;
        let (mut value, mut scale) = (0.0, 0.0);
        for (p, g) in self.points.iter().zip(&fore.points) {
            let f = p.x.powi(x_power as i32) * g[i * n + j] * p.mass;
            value += f;
            scale += f.abs();
        }
        if value.abs() <= super::STRUCTURAL_ZERO * scale {
            value = 0.0;
        }
        (value, scale)
    }
}
