//! A small vector layer over the expression arena: 3-vectors of expressions, dot and cross
//! products, and matrix–vector products with a 3×3 matrix of expressions (Hamel's equations
//! are written once with these, whatever components a motion kind has).

use crate::expr::{Arena, Id};

/// Body or inertial components of a vector.
pub type V3 = [Id; 3];

pub fn dot(a: &mut Arena, x: &V3, y: &V3) -> Id {
    let t: Vec<Id> = (0..3).map(|c| a.mul2(x[c], y[c])).collect();
    a.add(&t)
}

/// `x × y`.
pub fn cross(a: &mut Arena, x: &V3, y: &V3) -> V3 {
    let comp = |a: &mut Arena, i: usize, j: usize| {
        let p = a.mul2(x[i], y[j]);
        let q = a.mul2(x[j], y[i]);
        a.sub(p, q)
    };
    [comp(a, 1, 2), comp(a, 2, 0), comp(a, 0, 1)]
}

/// `m v`.
pub fn mat_vec(a: &mut Arena, m: &[[Id; 3]; 3], v: &V3) -> V3 {
    [0, 1, 2].map(|r| dot(a, &m[r], v))
}

/// `mᵀ v`.
pub fn mat_t_vec(a: &mut Arena, m: &[[Id; 3]; 3], v: &V3) -> V3 {
    [0, 1, 2].map(|c| {
        let col = [m[0][c], m[1][c], m[2][c]];
        dot(a, &col, v)
    })
}

/// `x + y`.
pub fn add(a: &mut Arena, x: &V3, y: &V3) -> V3 {
    [0, 1, 2].map(|c| a.add2(x[c], y[c]))
}
