//! Unit quaternions for the attitude of a spatial body (`y = (R, e, q)`, `e` scalar first).
//!
//! Scalar first, `e = (e0, e_v)`; `C(e)` maps body components to inertial ones,
//! `C = (e0² − e_v·e_v) I + 2 e_v e_vᵀ + 2 e0 ẽ_v`; the product is Hamilton's, so that
//! `C(a ⊗ b) = C(a) C(b)` and the kinematics reads `ė = ½ e ⊗ (0, ω)` with body-frame `ω`.
//! `exp(π/2) = (cos(|π|/2), sin(|π|/2) π/|π|)` is the quaternion of the rotation vector `π`
//! (`C(exp(π/2)) = exp(π̃)`), and the first-order model's small rotation composes on the right:
//! `C = C0 exp(π̃1)`, i.e. `e = e0 ⊗ exp(π1/2)`.

/// A quaternion, scalar first.
pub type Quat = [f64; 4];

/// The identity rotation.
pub const IDENTITY: Quat = [1.0, 0.0, 0.0, 0.0];

fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm3(a: &[f64; 3]) -> f64 {
    dot3(a, a).sqrt()
}

/// `C(e)`, the direction cosine matrix (body to inertial), row-major. Exact for a unit `e`;
/// for a non-unit one it is `|e|²` times a rotation.
pub fn quat_to_matrix(e: &Quat) -> [[f64; 3]; 3] {
    let [e0, e1, e2, e3] = *e;
    let s = e0 * e0 - (e1 * e1 + e2 * e2 + e3 * e3);
    [
        [
            s + 2.0 * e1 * e1,
            2.0 * (e1 * e2 - e0 * e3),
            2.0 * (e1 * e3 + e0 * e2),
        ],
        [
            2.0 * (e2 * e1 + e0 * e3),
            s + 2.0 * e2 * e2,
            2.0 * (e2 * e3 - e0 * e1),
        ],
        [
            2.0 * (e3 * e1 - e0 * e2),
            2.0 * (e3 * e2 + e0 * e1),
            s + 2.0 * e3 * e3,
        ],
    ]
}

/// Hamilton product `a ⊗ b = (a0 b0 − a_v·b_v, a0 b_v + b0 a_v + a_v × b_v)`.
pub fn quat_mul(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] + a[2] * b[0] + a[3] * b[1] - a[1] * b[3],
        a[0] * b[3] + a[3] * b[0] + a[1] * b[2] - a[2] * b[1],
    ]
}

/// The conjugate `e* = (e0, −e_v)`, the inverse of a unit quaternion.
pub fn quat_conj(e: &Quat) -> Quat {
    [e[0], -e[1], -e[2], -e[3]]
}

/// Scales the first four entries of `e` to unit norm in place and returns `| |e| − 1 |` before
/// (the integrators' `max_norm_error`). A zero or non-finite `e` is left as it is; the return
/// value is then `1` (zero) or NaN, and the integrator's finiteness check reports the state.
///
/// # Panics
/// If `e` has fewer than four entries.
pub fn quat_normalise(e: &mut [f64]) -> f64 {
    let e = &mut e[..4];
    let n2: f64 = e.iter().map(|v| v * v).sum();
    let n = n2.sqrt();
    if !(n > 0.0 && n.is_finite()) {
        return if n == 0.0 { 1.0 } else { f64::NAN };
    }
    for v in e.iter_mut() {
        *v /= n;
    }
    // `|e| − 1 = (|e|² − 1)/(|e| + 1)`: no cancellation in the difference of the norm.
    ((n2 - 1.0) / (n + 1.0)).abs()
}

/// `sin(x)/x`, accurate to round-off also near 0.
fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-4 {
        // The next term, x⁶/5040, is below 2e-28.
        let x2 = x * x;
        1.0 - x2 / 6.0 + x2 * x2 / 120.0
    } else {
        x.sin() / x
    }
}

/// `exp(π/2) = (cos(|π|/2), sin(|π|/2) π/|π|)`: the unit quaternion of the rotation vector `π`
/// (angle `|π|` about `π/|π|`), `C = exp(π̃)`.
pub fn quat_exp(pi: &[f64; 3]) -> Quat {
    let half = 0.5 * norm3(pi);
    let s = 0.5 * sinc(half);
    [half.cos(), s * pi[0], s * pi[1], s * pi[2]]
}

/// The rate of [`quat_exp`] along a path `π(t)`: `d/dt exp(π/2)` at `π` with `π̇`. With
/// `θ = |π|`, `exp = (cos(θ/2), s(θ) π)`, `s = sin(θ/2)/θ`: the scalar part moves at
/// `−½ s (π·π̇)` and the vector part at `s π̇ + (s'(θ)/θ)(π·π̇) π`; `s'/θ` by its series below
/// θ = 0.1, where the closed form would cancel.
pub fn quat_exp_rate(pi: &[f64; 3], pidot: &[f64; 3]) -> Quat {
    let theta = norm3(pi);
    let s = 0.5 * sinc(0.5 * theta);
    let ds = if theta < 0.1 {
        // Σ_k≥1 (−1)^k 2k θ^(2k−2) / (2^(2k+1) (2k+1)!); the next term is below 2e-18 of the
        // first here.
        let t2 = theta * theta;
        -1.0 / 24.0 + t2 * (1.0 / 960.0 + t2 * (-1.0 / 107_520.0 + t2 / 23_224_320.0))
    } else {
        (0.5 * theta * (0.5 * theta).cos() - (0.5 * theta).sin()) / (theta * theta * theta)
    };
    let pp = dot3(pi, pidot);
    [
        -0.5 * s * pp,
        s * pidot[0] + ds * pp * pi[0],
        s * pidot[1] + ds * pp * pi[1],
        s * pidot[2] + ds * pp * pi[2],
    ]
}

/// The rotation vector `π` of a unit `e`, with `|π| ≤ π` (the inverse of [`quat_exp`] up to the
/// sign of `e`, which both signs describe).
pub fn quat_log(e: &Quat) -> [f64; 3] {
    // The representative with e0 ≥ 0 has the angle in [0, π].
    let sign = if e[0] < 0.0 { -1.0 } else { 1.0 };
    let (c, v) = (sign * e[0], [sign * e[1], sign * e[2], sign * e[3]]);
    let s = norm3(&v);
    // π = v · angle/s with angle = 2 atan2(s, c); for s ≪ c the ratio is 2/c to O((s/c)²).
    let k = if s < 1e-8 * c {
        2.0 / c
    } else {
        2.0 * s.atan2(c) / s
    };
    [k * v[0], k * v[1], k * v[2]]
}

/// The unit quaternion of a rotation by `angle` (rad) about `axis` (normalised here; a zero
/// axis gives the identity).
pub fn quat_from_axis_angle(axis: &[f64; 3], angle: f64) -> Quat {
    let n = norm3(axis);
    if !(n > 0.0) {
        return IDENTITY;
    }
    let s = (0.5 * angle).sin() / n;
    [(0.5 * angle).cos(), s * axis[0], s * axis[1], s * axis[2]]
}

/// The angle of the rotation between two attitudes, rad in `[0, π]`:
/// `2 atan2(|vec(ea* ⊗ eb)|, |scalar(ea* ⊗ eb)|)`. Both signs of a quaternion give the same
/// angle, and the two-argument arctangent keeps full accuracy near 0 and near π (an arccos
/// of the scalar part loses half the digits at both ends).
pub fn rotation_angle_between(ea: &Quat, eb: &Quat) -> f64 {
    let d = quat_mul(&quat_conj(ea), eb);
    let s = norm3(&[d[1], d[2], d[3]]);
    2.0 * s.atan2(d[0].abs())
}

/// `e0 ⊗ exp(π1/2)`: the attitude of the first-order reconstruction `C = C0 exp(π̃1)`.
pub fn small_rotation_compose(e0: &Quat, pi1: &[f64; 3]) -> Quat {
    quat_mul(e0, &quat_exp(pi1))
}

/// The rotation vector `π` with `e = e0 ⊗ exp(π/2)` (body components of `e0`'s frame), of the
/// shorter of the two rotations: the split of a full attitude into zero and first order.
pub fn rotation_vector_between(e0: &Quat, e: &Quat) -> [f64; 3] {
    quat_log(&quat_mul(&quat_conj(e0), e))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1) (a 64-bit LCG; no dependency).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
        fn quat(&mut self) -> Quat {
            let mut e = [self.next(), self.next(), self.next(), self.next()];
            quat_normalise(&mut e);
            e
        }
    }

    fn matmul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    }

    fn det(a: &[[f64; 3]; 3]) -> f64 {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    }

    fn max_diff(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
        (0..9)
            .map(|k| (a[k / 3][k % 3] - b[k / 3][k % 3]).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn direction_cosines_are_orthonormal_with_det_one() {
        let mut rng = Lcg(1);
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..1000 {
            let c = quat_to_matrix(&rng.quat());
            let mut ct = c;
            for (i, row) in ct.iter_mut().enumerate() {
                for (j, v) in row.iter_mut().enumerate() {
                    *v = c[j][i];
                }
            }
            let eye = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
            worst.0 = worst.0.max(max_diff(&matmul(&ct, &c), &eye));
            worst.1 = worst.1.max((det(&c) - 1.0).abs());
        }
        eprintln!("|CᵀC − I| ≤ {:.1e}, |det C − 1| ≤ {:.1e}", worst.0, worst.1);
        // A few ulps: the unit quaternion is unit to round-off, and C is quadratic in it.
        assert!(
            worst.0 < 8.0 * f64::EPSILON && worst.1 < 8.0 * f64::EPSILON,
            "{worst:?}"
        );
    }

    #[test]
    fn matrix_of_a_product_is_the_product_of_the_matrices() {
        let mut rng = Lcg(2);
        for _ in 0..1000 {
            let (a, b) = (rng.quat(), rng.quat());
            let lhs = quat_to_matrix(&quat_mul(&a, &b));
            let rhs = matmul(&quat_to_matrix(&a), &quat_to_matrix(&b));
            assert!(max_diff(&lhs, &rhs) < 4.0 * f64::EPSILON);
        }
    }

    #[test]
    fn axis_angle_matrix_is_rodrigues() {
        // A quarter turn about z takes the body x axis to the inertial y axis.
        let c = quat_to_matrix(&quat_from_axis_angle(
            &[0.0, 0.0, 2.0],
            0.5 * std::f64::consts::PI,
        ));
        let expect = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        assert!(max_diff(&c, &expect) < 2.0 * f64::EPSILON);
        // C(exp(π/2)) = I + sin|π| π̂~ + (1 − cos|π|) π̂~², at a generic vector.
        let pi = [0.3, -1.1, 0.7];
        let n = norm3(&pi);
        let k = [pi[0] / n, pi[1] / n, pi[2] / n];
        let kt = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
        let kt2 = matmul(&kt, &kt);
        let mut rod = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                rod[i][j] =
                    f64::from(u8::from(i == j)) + n.sin() * kt[i][j] + (1.0 - n.cos()) * kt2[i][j];
            }
        }
        assert!(max_diff(&quat_to_matrix(&quat_exp(&pi)), &rod) < 4.0 * f64::EPSILON);
    }

    #[test]
    fn angle_of_an_axis_angle_rotation_round_trips() {
        let mut rng = Lcg(3);
        let angles = [
            0.0,
            1e-12,
            1e-8,
            1e-4,
            0.3,
            1.0,
            2.5,
            3.0,
            3.1,
            std::f64::consts::PI - 1e-9,
        ];
        for &angle in &angles {
            for _ in 0..50 {
                let axis = [rng.next(), rng.next(), rng.next()];
                let e0 = rng.quat();
                let d = quat_from_axis_angle(&axis, angle);
                let e = quat_mul(&e0, &d);
                let got = rotation_angle_between(&e0, &e);
                // Composing with a random e0 rounds at 1e-16 absolute; alone, `d`'s angle is
                // exact to round-off relative to the angle even at 1e-12 rad (an arccos of
                // the scalar part would be off by 1e-8 there).
                assert!((got - angle).abs() <= 1e-15, "angle {angle}: got {got}");
                let alone = rotation_angle_between(&IDENTITY, &d);
                assert!(
                    (alone - angle).abs() <= 1e-15 * angle,
                    "angle {angle}: got {alone}"
                );
                // Either sign of a quaternion is the same attitude.
                let neg = e.map(|v| -v);
                assert!((rotation_angle_between(&e0, &neg) - got).abs() <= 1e-16);
            }
        }
    }

    #[test]
    fn exp_and_log_round_trip() {
        let mut rng = Lcg(4);
        for scale in [0.0, 1e-14, 1e-9, 1e-5, 1e-2, 0.5, 2.0, 3.1] {
            for _ in 0..200 {
                let pi = [rng.next() * scale, rng.next() * scale, rng.next() * scale];
                let pi = if norm3(&pi) > std::f64::consts::PI {
                    pi.map(|v| v * 3.0 / norm3(&pi))
                } else {
                    pi
                };
                let back = quat_log(&quat_exp(&pi));
                let err = norm3(&[back[0] - pi[0], back[1] - pi[1], back[2] - pi[2]]);
                assert!(
                    err <= 1e-15 * norm3(&pi).max(1.0),
                    "|π| = {}: error {err:e}",
                    norm3(&pi)
                );
                let e = quat_exp(&pi);
                let n = (e.iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs();
                assert!(n < 3e-16, "|exp| − 1 = {n:e}");
            }
        }
        // log ∘ exp on the quaternion side, through the split and the reconstruction.
        for _ in 0..200 {
            let (e0, e) = (rng.quat(), rng.quat());
            let pi = rotation_vector_between(&e0, &e);
            let back = small_rotation_compose(&e0, &pi);
            assert!(rotation_angle_between(&back, &e) < 1e-15);
            let d: f64 = (0..4)
                .map(|k| (back[k] - e[k]).abs().min((back[k] + e[k]).abs()))
                .fold(0.0, f64::max);
            assert!(d < 1e-15, "{d:e}");
        }
    }

    #[test]
    fn rate_of_the_exponential_is_its_derivative() {
        // Against a fourth-order central difference of quat_exp, across the series' edge.
        let mut rng = Lcg(5);
        for scale in [0.0, 1e-6, 0.05, 0.099, 0.101, 0.5, 2.0, 3.0] {
            for _ in 0..100 {
                let pi = [rng.next() * scale, rng.next() * scale, rng.next() * scale];
                let pd = [rng.next(), rng.next(), rng.next()];
                let at =
                    |h: f64| quat_exp(&[pi[0] + h * pd[0], pi[1] + h * pd[1], pi[2] + h * pd[2]]);
                let h = 1e-3;
                let (p1, m1, p2, m2) = (at(h), at(-h), at(2.0 * h), at(-2.0 * h));
                let rate = quat_exp_rate(&pi, &pd);
                for k in 0..4 {
                    let fd = (8.0 * (p1[k] - m1[k]) - (p2[k] - m2[k])) / (12.0 * h);
                    assert!(
                        (rate[k] - fd).abs() < 1e-11,
                        "|π| = {}: {} vs {fd}",
                        norm3(&pi),
                        rate[k]
                    );
                }
            }
        }
    }

    #[test]
    fn normalisation_reports_the_norm_error() {
        let mut e = [2.0, 0.0, 0.0, 0.0, 7.0];
        assert_eq!(quat_normalise(&mut e), 1.0);
        assert_eq!(e, [1.0, 0.0, 0.0, 0.0, 7.0]);
        let mut e = [0.6, 0.8 * (1.0 + 1e-10), 0.0, 0.0];
        let err = quat_normalise(&mut e);
        assert!((err - 0.64e-10).abs() < 1e-15, "{err:e}");
        let mut z = [0.0; 4];
        assert_eq!(quat_normalise(&mut z), 1.0);
        assert_eq!(z, [0.0; 4]);
    }
}
