//! Small dense linear algebra.

use super::{BodyIntegrals, PIVOT_TOL};

/// Cholesky factorisation A = LLᵀ of a symmetric matrix; None when a pivot falls below
/// `PIVOT_TOL` times its diagonal entry (not positive definite to working accuracy).
pub(crate) fn cholesky(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    for j in 0..n {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 0.0 || d <= PIVOT_TOL * a[j][j].abs() {
            return None;
        }
        let djj = d.sqrt();
        l[j][j] = djj;
        for i in j + 1..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / djj;
        }
    }
    Some(l)
}

/// The planar rigid-plus-elastic mass matrix M̂0 (theory §5.2) in body axes at q = 0, rows
/// (Rx, Ry, θ, q): [[m,0,0,0],[0,m,S_o,Φ̄],[0,S_o,I_o,Φ̃],[0,Φ̄ᵀ,Φ̃ᵀ,M]].
pub(super) fn planar_mass_matrix(b: &BodyIntegrals) -> Vec<Vec<f64>> {
    let n = b.n_modes;
    let mut a = vec![vec![0.0; 3 + n]; 3 + n];
    a[0][0] = b.m;
    a[1][1] = b.m;
    a[1][2] = b.s_o;
    a[2][1] = b.s_o;
    a[2][2] = b.i_o;
    for i in 0..n {
        a[1][3 + i] = b.phi_bar[i];
        a[3 + i][1] = b.phi_bar[i];
        a[2][3 + i] = b.phi_tilde[i];
        a[3 + i][2] = b.phi_tilde[i];
        for j in 0..n {
            a[3 + i][3 + j] = b.m_qq[i][j];
        }
    }
    a
}
