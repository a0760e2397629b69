//! The generated Jacobian of the full quasi-coordinate model (`full_jacobian_y`,
//! `full_jacobian_x`, `full_kinematics_jacobian`, and the ODE Jacobian the runtime assembles
//! from them) equals central differences of the generated `full_mass`, `full_forcing` and
//! `full_kinematics` (and of the ODE's right-hand side) at random states, to 1e-6 relative.

use nalgebra::{SMatrix, SVector};
use quasiflex_bodies::hand::witness::Rng;
use quasiflex_runtime::{LoadProfile, LoadSet, OdeSystem};

/// `|a − b| ≤ 1e-6 (|a| + |b|) + 1e-9 ‖a‖_max`, entry by entry; the worst ratio is returned.
fn worst<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    let scale = a.amax().max(b.amax()).max(1e-300);
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs() / (1e-6 * (x.abs() + y.abs()) + 1e-9 * scale))
        .fold(0.0, f64::max)
}

/// `∂g/∂v` at `v` by fourth-order central differences: exact for polynomials of degree 4 (the
/// residual is a polynomial of low degree in `q` and `x`), so the step can be large enough that
/// round-off in the large elastic terms `K q` (~1e3 at n = 16) stays below 1e-6 of an entry.
fn fd<const R: usize, const C: usize>(
    v: &SVector<f64, C>,
    step: impl Fn(f64) -> f64,
    mut g: impl FnMut(&SVector<f64, C>) -> SVector<f64, R>,
) -> SMatrix<f64, R, C> {
    let mut j = SMatrix::<f64, R, C>::zeros();
    for c in 0..C {
        let d = step(v[c]);
        let at = |k: f64| {
            let mut w = *v;
            w[c] += k * d;
            w
        };
        let col = (g(&at(-2.0)) - g(&at(2.0)) + (g(&at(1.0)) - g(&at(-1.0))) * 8.0) / (12.0 * d);
        j.set_column(c, &col);
    }
    j
}

macro_rules! check {
    ($m:path) => {{
        use $m as m;
        const NQ: usize = m::NQ;
        let mut rng = Rng(0x1ac0_b1a2_0000_0011);
        let mut worst_seen = 0.0_f64;
        let poly = |v: f64| 1e-2 * v.abs().max(1.0);
        for _ in 0..50 {
            let vq = |rng: &mut Rng, s: f64| SVector::<f64, NQ>::from_fn(|_, _| rng.uniform(-s, s));
            let (mut y, x, xd) = (vq(&mut rng, 1.0), vq(&mut rng, 2.0), vq(&mut rng, 3.0));
            // Deflections as a body runs, mode k about as energetic as the first (ω_k ~ k²):
            // larger ones in the stiff modes would put the round-off of `K q` above 1e-6.
            for k in 3..NQ {
                y[k] *= 1e-2 / ((k - 2) * (k - 2)) as f64;
            }
            let u = rng.vector(m::LOAD_NAMES.len(), 3.0);
            let residual = |y: &SVector<f64, NQ>, x: &SVector<f64, NQ>| {
                let (mut mm, mut f) =
                    (SMatrix::<f64, NQ, NQ>::zeros(), SVector::<f64, NQ>::zeros());
                m::full_mass(y, &mut mm);
                m::full_forcing(y, x, &u, &mut f);
                mm * xd - f
            };
            let (mut jy, mut jx, mut ky) = (
                SMatrix::<f64, NQ, NQ>::zeros(),
                SMatrix::<f64, NQ, NQ>::zeros(),
                SMatrix::<f64, NQ, NQ>::zeros(),
            );
            m::full_jacobian_y(&y, &x, &xd, &u, &mut jy);
            m::full_jacobian_x(&y, &x, &u, &mut jx);
            m::full_kinematics_jacobian(&y, &x, &mut ky);
            let fy = fd(&y, poly, |y| residual(y, &x));
            let fx = fd(&x, poly, |x| residual(&y, x));
            let fk = fd(&y, poly, |y| {
                let mut k = SVector::<f64, NQ>::zeros();
                m::full_kinematics(y, &x, &mut k);
                k
            });
            for (what, a, b) in [
                ("∂E/∂y", &jy, &fy),
                ("∂E/∂x", &jx, &fx),
                ("∂(Sx)/∂y", &ky, &fk),
            ] {
                let w = worst(a, b);
                if w > 1.0 {
                    let k = (0..NQ * NQ)
                        .max_by(|&i, &j| ((a[i] - b[i]).abs()).total_cmp(&(a[j] - b[j]).abs()))
                        .unwrap();
                    panic!(
                        "{}: {what} differs from differences ({w}): entry ({}, {}) {} vs {}",
                        stringify!($m),
                        k % NQ,
                        k / NQ,
                        a[k],
                        b[k]
                    );
                }
                worst_seen = worst_seen.max(w);
            }
        }
        worst_seen
    }};
}

#[test]
fn residual_and_kinematics_jacobians_equal_differences() {
    for w in [
        check!(quasiflex_bodies::planar_beam),
        check!(quasiflex_bodies::planar_beam_end),
        check!(quasiflex_bodies::planar_beam_n16),
    ] {
        assert!(w <= 1.0, "{w}");
    }
}

/// The ODE Jacobian `∂F/∂z` that `FullOde` assembles (the `M⁻¹` blocks included) against
/// differences of `FullOde::rhs`.
macro_rules! ode_check {
    ($m:path) => {{
        use $m as m;
        const NQ: usize = m::NQ;
        let mut rng = Rng(0x0de0_0000_0000_0022);
        let loads = LoadSet::new(vec![
            LoadProfile::Constant { value: 0.7 };
            m::LOAD_NAMES.len()
        ]);
        let mut ode = m::FullOde::new(m::Model, loads, None).unwrap();
        for _ in 0..20 {
            let mut z = SVector::<f64, { 2 * NQ }>::from_fn(|_, _| rng.uniform(-1.0, 1.0));
            for k in 3..NQ {
                z[k] *= 1e-2 / ((k - 2) * (k - 2)) as f64;
            }
            let mut j = SMatrix::<f64, { 2 * NQ }, { 2 * NQ }>::zeros();
            assert!(
                ode.jacobian(0.0, &z, &mut j).unwrap(),
                "a generated model has a Jacobian"
            );
            // `M⁻¹ f` is rational in `q`: a smaller step.
            let f = fd(
                &z,
                |v: f64| 1e-3 * v.abs().max(1e-2),
                |z| {
                    let mut dz = SVector::zeros();
                    ode.rhs(0.0, z, &mut dz).unwrap();
                    dz
                },
            );
            let w = worst(&j, &f);
            assert!(
                w <= 1.0,
                "{}: ∂F/∂z differs from differences ({w})",
                stringify!($m)
            );
        }
    }};
}

#[test]
fn the_assembled_ode_jacobian_equals_differences() {
    ode_check!(quasiflex_bodies::planar_beam);
    ode_check!(quasiflex_bodies::planar_beam_end);
}
