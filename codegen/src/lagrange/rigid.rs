//! The rigid motion of the body frame, per motion kind: its coordinates and quasi-velocities,
//! the rotation `C(y)` from body to inertial components, the kinematics `ẏ = S(y) x`, and what
//! the perturbation needs of the attitude (theory §4.6–4.7): the first-order coordinates, the
//! direction in which the attitude is varied, and the first-order kinematics.
//!
//! The plane is the spatial case with `V_z = ω_x = ω_y = 0` and the attitude a single angle:
//! `C = C0 exp(π̃1)` with `π1 = (0, 0, θ1)` is `θ = θ0 + θ1`, so the planar attitude is varied
//! additively and its kinematics linearise by calculus. In space the quaternion is varied along
//! `δe = ½ e0 ⊗ (0, π1)`, the derivative of `e0 ⊗ exp(π1/2)`, and the first-order kinematics
//! are `Ṙ1 = C0 (V1 + π1 × V0)`, `π̇1 = ω1 − ω0 × π1`.

use super::vector::{V3, cross, mat_vec};
use crate::expr::{Arena, Id, Sym};

/// How the body frame moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RigidMotion {
    /// `y = (Rx, Ry, θ)`, `x = (Vx, Vy, ω)`.
    Planar,
    /// `y = (R, e)` with `e` a unit quaternion, scalar first; `x = (V, ω)`.
    Spatial,
}

impl RigidMotion {
    /// Names of the rigid coordinates, quasi-velocities and their rates.
    pub fn names(
        self,
    ) -> (
        &'static [&'static str],
        &'static [&'static str],
        &'static [&'static str],
    ) {
        match self {
            RigidMotion::Planar => (
                &["rx", "ry", "theta"],
                &["vx", "vy", "omega"],
                &["dvx", "dvy", "domega"],
            ),
            RigidMotion::Spatial => (
                &["rx", "ry", "rz", "e_0", "e_1", "e_2", "e_3"],
                &["vx", "vy", "vz", "wx", "wy", "wz"],
                &["dvx", "dvy", "dvz", "dwx", "dwy", "dwz"],
            ),
        }
    }

    /// Number of rigid coordinates `y`.
    pub fn ny(self) -> usize {
        self.names().0.len()
    }

    /// Number of rigid quasi-velocities `x` (rows of the rigid equations).
    pub fn nx(self) -> usize {
        self.names().1.len()
    }

    /// Names of the first-order rigid coordinates `y1` (for the plane, those of the zero order
    /// with the suffix 1; in space `R1` and the small rotation `π1`).
    pub fn first_names(self) -> Option<&'static [&'static str]> {
        match self {
            RigidMotion::Planar => None,
            RigidMotion::Spatial => Some(&["rx1", "ry1", "rz1", "pix1", "piy1", "piz1"]),
        }
    }

    /// Body components of `V` and `ω` from the rigid quasi-velocities.
    pub fn velocities(self, a: &mut Arena, x: &[Id]) -> (V3, V3) {
        let z = a.zero();
        match self {
            RigidMotion::Planar => ([x[0], x[1], z], [z, z, x[2]]),
            RigidMotion::Spatial => ([x[0], x[1], x[2]], [x[3], x[4], x[5]]),
        }
    }

    /// Indices in `x` of `V`'s and `ω`'s components, `None` where the motion has none.
    pub fn components(self) -> ([Option<usize>; 3], [Option<usize>; 3]) {
        match self {
            RigidMotion::Planar => ([Some(0), Some(1), None], [None, None, Some(2)]),
            RigidMotion::Spatial => ([Some(0), Some(1), Some(2)], [Some(3), Some(4), Some(5)]),
        }
    }
}

/// `C(e)` of a quaternion (scalar first), row-major: body to inertial components.
pub fn quaternion_matrix(a: &mut Arena, e: &[Id]) -> [[Id; 3]; 3] {
    let sq: Vec<Id> = e.iter().map(|&v| a.pow(v, 2)).collect();
    let diag = |a: &mut Arena, plus: [usize; 2], minus: [usize; 2]| {
        let p = a.add2(sq[plus[0]], sq[plus[1]]);
        let m = a.add2(sq[minus[0]], sq[minus[1]]);
        a.sub(p, m)
    };
    let two = |a: &mut Arena, i: usize, j: usize, k: usize, l: usize, sign: f64| {
        let p = a.mul2(e[i], e[j]);
        let q = a.mul2(e[k], e[l]);
        let q = a.scaled(sign, q);
        let s = a.add2(p, q);
        a.scaled(2.0, s)
    };
    let c00 = diag(a, [0, 1], [2, 3]);
    let c11 = diag(a, [0, 2], [1, 3]);
    let c22 = diag(a, [0, 3], [1, 2]);
    let c01 = two(a, 1, 2, 0, 3, -1.0);
    let c02 = two(a, 1, 3, 0, 2, 1.0);
    let c10 = two(a, 1, 2, 0, 3, 1.0);
    let c12 = two(a, 2, 3, 0, 1, -1.0);
    let c20 = two(a, 1, 3, 0, 2, -1.0);
    let c21 = two(a, 2, 3, 0, 1, 1.0);
    [[c00, c01, c02], [c10, c11, c12], [c20, c21, c22]]
}

/// `ė = ½ e ⊗ (0, ω)`.
pub fn quaternion_rates(a: &mut Arena, e: &[Id], w: &V3) -> [Id; 4] {
    let ev = [e[1], e[2], e[3]];
    let dotv = super::vector::dot(a, &ev, w);
    let d0 = a.scaled(-0.5, dotv);
    let exw = cross(a, &ev, w);
    let mut out = [d0; 4];
    for c in 0..3 {
        let t = a.mul2(e[0], w[c]);
        let s = a.add2(t, exw[c]);
        out[1 + c] = a.scaled(0.5, s);
    }
    out
}

/// The direction `δe = ½ e0 ⊗ (0, π)` in which the quaternion moves for a small rotation `π`
/// of the body frame (`e = e0 ⊗ exp(π/2)` to first order).
pub fn quaternion_variation(a: &mut Arena, e0: &[Id], pi: &V3) -> [Id; 4] {
    quaternion_rates(a, e0, pi)
}

/// The spatial first-order kinematics `Ṙ1 = C0 (V1 + π1 × V0)`, `π̇1 = ω1 − ω0 × π1`.
pub fn spatial_first_kinematics(
    a: &mut Arena,
    c0: &[[Id; 3]; 3],
    v0: &V3,
    w0: &V3,
    pi1: &V3,
    v1: &V3,
    w1: &V3,
) -> [Id; 6] {
    let pxv = cross(a, pi1, v0);
    let vv: V3 = [0, 1, 2].map(|c| a.add2(v1[c], pxv[c]));
    let rd = mat_vec(a, c0, &vv);
    let wxp = cross(a, w0, pi1);
    let pd: V3 = [0, 1, 2].map(|c| a.sub(w1[c], wxp[c]));
    [rd[0], rd[1], rd[2], pd[0], pd[1], pd[2]]
}

/// Symbols `names` declared in the arena.
pub fn declare(a: &mut Arena, names: &[&str]) -> Vec<Sym> {
    names.iter().map(|n| a.symbol(n)).collect()
}
