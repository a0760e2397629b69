//! Re-linearisation of a spatial perturbation state (a toy rigid body, no spatial body is
//! generated in this crate).
use super::*;
use crate::attitude::{quat_mul, quat_normalise, quat_to_matrix, small_rotation_compose};
use nalgebra::Vector3;

/// A rigid body in the spatial layout, its first order by P11's kinematics alone.
#[derive(Clone, Copy)]
struct Toy;

const J: [f64; 3] = [300.0, 250.0, 350.0];

fn c_of(e: &[f64]) -> nalgebra::Matrix3<f64> {
    let c = quat_to_matrix(&[e[0], e[1], e[2], e[3]]);
    nalgebra::Matrix3::from_fn(|i, k| c[i][k])
}

impl ZeroOrderModel<7, 6> for Toy {
    fn kinematics(&self, y0: &SVector<f64, 7>, x0: &SVector<f64, 6>, yd: &mut SVector<f64, 7>) {
        let e = [y0[3], y0[4], y0[5], y0[6]];
        let r = c_of(&e) * Vector3::new(x0[0], x0[1], x0[2]);
        let q = quat_mul(&e, &[0.0, x0[3], x0[4], x0[5]]);
        for k in 0..3 {
            yd[k] = r[k];
        }
        for k in 0..4 {
            yd[3 + k] = 0.5 * q[k];
        }
    }
    fn mass_matrix(&self, m0: &mut SMatrix<f64, 6, 6>) {
        *m0 = SMatrix::from_diagonal(&SVector::from([10.0, 10.0, 10.0, J[0], J[1], J[2]]));
    }
    fn forcing(
        &self,
        _y0: &SVector<f64, 7>,
        x0: &SVector<f64, 6>,
        _u: &[f64],
        f0: &mut SVector<f64, 6>,
    ) {
        let w = Vector3::new(x0[3], x0[4], x0[5]);
        let v = Vector3::new(x0[0], x0[1], x0[2]);
        let jw = Vector3::new(J[0] * w[0], J[1] * w[1], J[2] * w[2]);
        let (fv, fw) = (-w.cross(&v) * 10.0, -w.cross(&jw));
        *f0 = SVector::from([fv[0], fv[1], fv[2], fw[0], fw[1], fw[2]]);
    }
}

impl FirstOrderModel<7, 6, 6, 6> for Toy {
    fn mass_matrix(&self, m: &mut SMatrix<f64, 6, 6>) {
        *m = SMatrix::identity();
    }
    fn damping(&self, _at: &OperatingPoint<'_, 7, 6>, _d: &mut SMatrix<f64, 6, 6>) {}
    fn stiffness(&self, _at: &OperatingPoint<'_, 7, 6>, _k: &mut SMatrix<f64, 6, 6>) {}
    fn forcing(&self, _at: &OperatingPoint<'_, 7, 6>, _d: &mut SVector<f64, 6>) {}
    /// P11: `Ṙ1 = C0 (V1 + π1 × V0)`, `π̇1 = ω1 − ω0 × π1`.
    fn kinematics(
        &self,
        at: &OperatingPoint<'_, 7, 6>,
        y1: &SVector<f64, 6>,
        x1: &SVector<f64, 6>,
        yd1: &mut SVector<f64, 6>,
    ) {
        let (y0, x0) = (at.y0, at.x0);
        let pi = Vector3::new(y1[3], y1[4], y1[5]);
        let v0 = Vector3::new(x0[0], x0[1], x0[2]);
        let w0 = Vector3::new(x0[3], x0[4], x0[5]);
        let r = c_of(&y0.as_slice()[3..7]) * (Vector3::new(x1[0], x1[1], x1[2]) + pi.cross(&v0));
        let p = Vector3::new(x1[3], x1[4], x1[5]) - w0.cross(&pi);
        for k in 0..3 {
            yd1[k] = r[k];
            yd1[3 + k] = p[k];
        }
    }
}

impl Reconstruct<7, 6, 6, 6, 7, 6> for Toy {
    fn reconstruct(
        &self,
        y0: &SVector<f64, 7>,
        x0: &SVector<f64, 6>,
        y1: &SVector<f64, 6>,
        x1: &SVector<f64, 6>,
        y: &mut SVector<f64, 7>,
        x: &mut SVector<f64, 6>,
    ) {
        let e = small_rotation_compose(&[y0[3], y0[4], y0[5], y0[6]], &[y1[3], y1[4], y1[5]]);
        for k in 0..3 {
            y[k] = y0[k] + y1[k];
        }
        y.as_mut_slice()[3..7].copy_from_slice(&e);
        *x = x0 + x1;
    }
    fn split(
        &self,
        y: &SVector<f64, 7>,
        x: &SVector<f64, 6>,
        y0: &mut SVector<f64, 7>,
        x0: &mut SVector<f64, 6>,
        y1: &mut SVector<f64, 6>,
        x1: &mut SVector<f64, 6>,
    ) {
        *y0 = *y;
        *x0 = *x;
        y1.fill(0.0);
        x1.fill(0.0);
    }
    fn validity(
        &self,
        _y0: &SVector<f64, 7>,
        _x0: &SVector<f64, 6>,
        y1: &SVector<f64, 6>,
        _x1: &SVector<f64, 6>,
    ) -> ValiditySample {
        ValiditySample {
            rotation1: (y1[3] * y1[3] + y1[4] * y1[4] + y1[5] * y1[5]).sqrt(),
            ..Default::default()
        }
    }
}

#[test]
fn spatial_relinearisation_keeps_the_total_state_and_its_rates() {
    let info = BodyInfo {
        name: "toy",
        base: "toy",
        declared: "Toy",
        source: "toy.body",
        motion: MotionKind::Spatial,
        n_modes: 0,
        rigid_coordinates: 7,
        rigid_velocities: 6,
        coordinates: &[],
        velocities: &[],
        loads: &[],
        length: 1.0,
        stations: &[],
        mode_shapes: &[],
        tip_modes: &[],
        mode_slopes: &[],
        first_frequency: 1e3,
        stiffening: false,
    };
    let mut spectra =
        Spectra::<Toy, 6, 6>::new::<7, 6>(Toy, &LoadSet::new(Vec::new()), &info, 0.0).unwrap();
    let mut e0 = [0.8, 0.3, -0.4, 0.2];
    quat_normalise(&mut e0);
    let y0 = SVector::<f64, 7>::from([1.0, -2.0, 0.5, e0[0], e0[1], e0[2], e0[3]]);
    let x0 = SVector::<f64, 6>::from([0.4, -0.1, 0.2, 0.05, 0.3, -0.02]);
    // A large first-order rotation (0.25 rad), where π1 and the attitude's rate differ most.
    let y1 = SVector::<f64, 6>::from([0.01, 0.02, -0.03, 0.15, -0.1, 0.17]);
    let x1 = SVector::<f64, 6>::from([0.01, -0.02, 0.005, 0.004, -0.003, 0.01]);
    let old = (y0, x0, y1, x1);
    let (ny0, nx0, ny1, nx1) =
        relinearise::<Toy, 7, 6, 6, 6, 7, 6>(&mut spectra, 0.0, &old).expect("a restart");
    assert!(ny1.iter().chain(nx1.iter()).all(|v| *v == 0.0));
    // The total attitude and position are those of before.
    let total = |y0: &SVector<f64, 7>, y1: &SVector<f64, 6>| {
        let (mut y, mut x) = (SVector::<f64, 7>::zeros(), SVector::<f64, 6>::zeros());
        Toy.reconstruct(y0, &x0, y1, &x1, &mut y, &mut x);
        y
    };
    assert!((total(&ny0, &ny1) - total(&y0, &y1)).norm() < 1e-15);
    // The new zero order's coordinate rates are the old total motion's: d/dt of the
    // reconstruction along the old rates, by a fourth-order central difference.
    let (mut yd0, mut yd1) = (SVector::<f64, 7>::zeros(), SVector::<f64, 6>::zeros());
    ZeroOrderModel::kinematics(&Toy, &y0, &x0, &mut yd0);
    let at = OperatingPoint {
        t: 0.0,
        y0: &y0,
        x0: &x0,
        xdot0: &SVector::zeros(),
        u: &[],
    };
    FirstOrderModel::kinematics(&Toy, &at, &y1, &x1, &mut yd1);
    let along = |h: f64| total(&(y0 + yd0 * h), &(y1 + yd1 * h));
    let h = 1e-3;
    let fd = ((along(h) - along(-h)) * 8.0 - (along(2.0 * h) - along(-2.0 * h))) / (12.0 * h);
    let mut new_rates = SVector::<f64, 7>::zeros();
    ZeroOrderModel::kinematics(&Toy, &ny0, &nx0, &mut new_rates);
    let err = (new_rates - fd).norm();
    eprintln!("restart: rates of the new zero order off the total motion's by {err:.1e}");
    assert!(err < 1e-11, "{err:e}");
    // Not the sum of the velocities: at |π1| = 0.25 the body-frame ω0 + ω1 is off by far more.
    let mut naive = SVector::<f64, 7>::zeros();
    ZeroOrderModel::kinematics(&Toy, &ny0, &(x0 + x1), &mut naive);
    assert!((naive - fd).norm() > 1e3 * err.max(1e-15));
}
