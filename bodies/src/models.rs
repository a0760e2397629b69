//! Runtime trait impls for the generated models, and the registry that maps a scene's
//! `body = "…"` to them.
//!
//! Every impl here only forwards to generated functions (THEORY 3.4, 4.4–4.6); the one piece of
//! arithmetic that is not generated is the reconstruction `z0 + z1` and the initial split of
//! THEORY P12 / 4.6, which is the same for every planar body.
//!
//! Adding a body: include its generated module in `lib.rs` and add one line to the
//! `planar_bodies!` invocation at the bottom of this file.

use nalgebra::{SMatrix, SVector};
use quasiflex_runtime::{
    FirstOrderModel, FullModel, Momentum, OperatingPoint, PerturbationParts, Reconstruct,
    ValiditySample, ZeroOrderModel,
};

/// Everything a planar generated body offers the runtime, with `NQ = 3 + N_MODES` coordinates.
///
/// One unit struct per body implements the four runtime traits in quasi-coordinates; the
/// associated [`PlanarBody::Inertial`] is the same body's full model in inertial coordinates.
pub trait PlanarBody<const NQ: usize>:
    FullModel<NQ, NQ>
    + ZeroOrderModel<3, 3>
    + FirstOrderModel<3, 3, NQ, NQ>
    + Reconstruct<3, 3, NQ, NQ, NQ, NQ>
    + Copy
    + Default
    + 'static
{
    /// The full model in inertial coordinates `x = (Ṙx, Ṙy, θ̇, q̇)`.
    type Inertial: FullModel<NQ, NQ> + Copy + Default;
    /// The registry name, the `.body` file stem (`planar_beam`).
    const NAME: &'static str;
    /// Number of elastic coordinates.
    const N_MODES: usize;
    /// Declared loads, in the order of the `u` slices.
    const LOAD_NAMES: &'static [&'static str];
    /// Characteristic length `ℓ` for the deflection ratio, m (see [`gyration_length`]).
    const LENGTH: f64;

    /// Tip deflection `Φ(x_tip) q` along body y, m, of a full state's coordinates `y`.
    fn tip_deflection(y: &SVector<f64, NQ>) -> f64;
}

/// `ℓ = √(12 I_c / m)`: the length of the uniform rod with the body's central moment of
/// inertia (exact for a uniform line body). The generator emits no body length, and `TIP_X` is
/// measured from the origin, so it would make the ratio depend on the choice of frame.
pub const fn gyration_length(m: f64, s_o: f64, i_o: f64) -> f64 {
    const_sqrt(12.0 * (i_o - s_o * s_o / m) / m)
}

/// The visitor that [`BodyKind::visit`] calls with the concrete model.
///
/// `NQ` is the number of coordinates, `NF = 2 NQ` the state size of the full (and rigid
/// `6`) model, `NP = 6 + 2 NQ` that of the perturbation model; stable Rust cannot compute them
/// from `NQ` in a generic context, so the registry supplies them.
pub trait BodyVisitor {
    /// What the visit returns.
    type Output;
    /// Called with the body's model.
    fn visit<const NQ: usize, const NF: usize, const NP: usize, B: PlanarBody<NQ>>(
        self,
        body: B,
    ) -> Self::Output;
}

/// Implements the runtime traits for one generated planar module.
macro_rules! planar_body {
    ($model:ident, $inertial:ident, $module:ident) => {
        #[doc = concat!(
            "The generated `", stringify!($module), "` body in quasi-coordinates ",
            "`y = (Rx, Ry, θ, q)`, `x = (Vx, Vy, ω, p)`: full, zero-order and first-order models."
        )]
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct $model;

        #[doc = concat!(
            "The generated `", stringify!($module), "` full model in inertial coordinates ",
            "`x = (Ṙx, Ṙy, θ̇, q̇)`, `ẏ = x` (reference for the quasi-coordinate model)."
        )]
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct $inertial;

        impl FullModel<{ crate::$module::NQ }, { crate::$module::NQ }> for $model {
            fn kinematics(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
                ydot: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                crate::$module::full_kinematics(y, x, ydot);
            }
            fn mass_matrix(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                m: &mut SMatrix<f64, { crate::$module::NQ }, { crate::$module::NQ }>,
            ) {
                crate::$module::full_mass(y, m);
            }
            fn forcing(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
                u: &[f64],
                f: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                crate::$module::full_forcing(y, x, u, f);
            }
            fn accelerations(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
                u: &[f64],
                xdot: &mut SVector<f64, { crate::$module::NQ }>,
            ) -> Option<bool> {
                Some(crate::$module::full_accel(y, x, u, xdot))
            }
            fn energy(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
            ) -> f64 {
                crate::$module::kinetic_energy(y, x) + crate::$module::potential_energy(y)
            }
            fn momentum(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
            ) -> Momentum {
                let mut out = SVector::<f64, 3>::zeros();
                crate::$module::momentum(y, x, &mut out);
                Momentum {
                    linear: [out[0], out[1], 0.0],
                    angular: [0.0, 0.0, out[2]],
                }
            }
        }

        impl FullModel<{ crate::$module::NQ }, { crate::$module::NQ }> for $inertial {
            fn kinematics(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
                ydot: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                crate::$module::inertial_full_kinematics(y, x, ydot);
            }
            fn mass_matrix(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                m: &mut SMatrix<f64, { crate::$module::NQ }, { crate::$module::NQ }>,
            ) {
                crate::$module::inertial_full_mass(y, m);
            }
            fn forcing(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
                u: &[f64],
                f: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                crate::$module::inertial_full_forcing(y, x, u, f);
            }
            fn energy(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
            ) -> f64 {
                let mut m = SMatrix::zeros();
                crate::$module::inertial_full_mass(y, &mut m);
                0.5 * x.dot(&(m * x)) + crate::$module::potential_energy(y)
            }
            /// From the generalised momenta `π = M(y) ẏ` (no separate generated function): the
            /// `Rx`, `Ry` momenta are `P_I` (T is a function of `Ṙ` through the inertial point
            /// velocities), the `θ` momentum is the angular momentum about the moving origin
            /// `o`, and `H_O = H_o + R × P_I`.
            fn momentum(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
            ) -> Momentum {
                let mut m = SMatrix::zeros();
                crate::$module::inertial_full_mass(y, &mut m);
                let pi = m * x;
                Momentum {
                    linear: [pi[0], pi[1], 0.0],
                    angular: [0.0, 0.0, pi[2] + y[0] * pi[1] - y[1] * pi[0]],
                }
            }
        }

        impl ZeroOrderModel<3, 3> for $model {
            fn kinematics(
                &self,
                y0: &SVector<f64, 3>,
                x0: &SVector<f64, 3>,
                ydot0: &mut SVector<f64, 3>,
            ) {
                crate::$module::zero_kinematics(y0, x0, ydot0);
            }
            fn mass_matrix(&self, m0: &mut SMatrix<f64, 3, 3>) {
                // Constant in quasi-coordinates; the argument is unused.
                crate::$module::zero_mass(&SVector::zeros(), m0);
            }
            fn forcing(
                &self,
                y0: &SVector<f64, 3>,
                x0: &SVector<f64, 3>,
                u: &[f64],
                f0: &mut SVector<f64, 3>,
            ) {
                crate::$module::zero_forcing(y0, x0, u, f0);
            }
        }

        impl FirstOrderModel<3, 3, { crate::$module::NQ }, { crate::$module::NQ }> for $model {
            fn mass_matrix(
                &self,
                m: &mut SMatrix<f64, { crate::$module::NQ }, { crate::$module::NQ }>,
            ) {
                crate::$module::first_mass(&SVector::zeros(), m);
            }
            fn damping(
                &self,
                at: &OperatingPoint<'_, 3, 3>,
                d: &mut SMatrix<f64, { crate::$module::NQ }, { crate::$module::NQ }>,
            ) {
                crate::$module::first_damping(at.y0, at.x0, at.xdot0, at.u, d);
            }
            fn stiffness(
                &self,
                at: &OperatingPoint<'_, 3, 3>,
                k: &mut SMatrix<f64, { crate::$module::NQ }, { crate::$module::NQ }>,
            ) {
                crate::$module::first_stiffness(at.y0, at.x0, at.xdot0, at.u, k);
            }
            fn forcing(
                &self,
                at: &OperatingPoint<'_, 3, 3>,
                d: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                crate::$module::first_forcing(at.y0, at.x0, at.xdot0, at.u, d);
            }
            fn accelerations(
                &self,
                at: &OperatingPoint<'_, 3, 3>,
                y1: &SVector<f64, { crate::$module::NQ }>,
                x1: &SVector<f64, { crate::$module::NQ }>,
                xdot1: &mut SVector<f64, { crate::$module::NQ }>,
            ) -> Option<()> {
                crate::$module::first_accel(at.y0, at.x0, at.xdot0, at.u, y1, x1, xdot1);
                Some(())
            }
            fn kinematics(
                &self,
                at: &OperatingPoint<'_, 3, 3>,
                y1: &SVector<f64, { crate::$module::NQ }>,
                x1: &SVector<f64, { crate::$module::NQ }>,
                ydot1: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                crate::$module::first_kinematics(at.y0, at.x0, y1, x1, ydot1);
            }
            fn perturbation_rates(
                &self,
                (y0, x0, y1, x1): &PerturbationParts<3, 3, { crate::$module::NQ }, { crate::$module::NQ }>,
                u: &[f64],
                (yd0, xd0, yd1, xd1): &mut PerturbationParts<
                    3,
                    3,
                    { crate::$module::NQ },
                    { crate::$module::NQ },
                >,
            ) -> Option<()> {
                crate::$module::perturbation_rates(y0, x0, y1, x1, u, yd0, xd0, yd1, xd1);
                Some(())
            }
        }

        impl
            Reconstruct<
                3,
                3,
                { crate::$module::NQ },
                { crate::$module::NQ },
                { crate::$module::NQ },
                { crate::$module::NQ },
            > for $model
        {
            fn reconstruct(
                &self,
                y0: &SVector<f64, 3>,
                x0: &SVector<f64, 3>,
                y1: &SVector<f64, { crate::$module::NQ }>,
                x1: &SVector<f64, { crate::$module::NQ }>,
                y: &mut SVector<f64, { crate::$module::NQ }>,
                x: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                reconstruct_planar(y0, x0, y1, x1, y, x);
            }
            fn split(
                &self,
                y: &SVector<f64, { crate::$module::NQ }>,
                x: &SVector<f64, { crate::$module::NQ }>,
                y0: &mut SVector<f64, 3>,
                x0: &mut SVector<f64, 3>,
                y1: &mut SVector<f64, { crate::$module::NQ }>,
                x1: &mut SVector<f64, { crate::$module::NQ }>,
            ) {
                split_planar(y, x, y0, x0, y1, x1);
            }
            fn validity(
                &self,
                _y0: &SVector<f64, 3>,
                x0: &SVector<f64, 3>,
                y1: &SVector<f64, { crate::$module::NQ }>,
                x1: &SVector<f64, { crate::$module::NQ }>,
            ) -> ValiditySample {
                ValiditySample {
                    omega0: x0[2].abs(),
                    omega1: x1[2].abs(),
                    rotation1: y1[2].abs(),
                    deflection_ratio: <Self as PlanarBody<{ crate::$module::NQ }>>::tip_deflection(
                        y1,
                    )
                    .abs()
                        / <Self as PlanarBody<{ crate::$module::NQ }>>::LENGTH,
                }
            }
        }

        impl PlanarBody<{ crate::$module::NQ }> for $model {
            type Inertial = $inertial;
            const NAME: &'static str = stringify!($module);
            const N_MODES: usize = crate::$module::N_MODES;
            const LOAD_NAMES: &'static [&'static str] = &crate::$module::LOAD_NAMES;
            const LENGTH: f64 = gyration_length(
                crate::$module::M_TOTAL,
                crate::$module::S_O,
                crate::$module::I_O,
            );
            fn tip_deflection(y: &SVector<f64, { crate::$module::NQ }>) -> f64 {
                crate::$module::PHI_TIP
                    .iter()
                    .zip(y.iter().skip(3))
                    .map(|(phi, q)| phi * q)
                    .sum()
            }
        }
    };
}

/// `√a` for `a > 0` in a const context (Newton's iteration to a fixed point).
const fn const_sqrt(a: f64) -> f64 {
    let mut x = if a > 1.0 { a } else { 1.0 };
    let mut i = 0;
    while i < 200 {
        let next = 0.5 * (x + a / x);
        if next == x {
            break;
        }
        x = next;
        i += 1;
    }
    x
}

/// THEORY P12, planar: `R = R0 + R1`, `θ = θ0 + θ1`, `q = q1`; `V = V0 + V1`, `ω = ω0 + ω1`,
/// `p = p1`.
fn reconstruct_planar<const NQ: usize>(
    y0: &SVector<f64, 3>,
    x0: &SVector<f64, 3>,
    y1: &SVector<f64, NQ>,
    x1: &SVector<f64, NQ>,
    y: &mut SVector<f64, NQ>,
    x: &mut SVector<f64, NQ>,
) {
    y.copy_from(y1);
    x.copy_from(x1);
    for i in 0..3 {
        y[i] += y0[i];
        x[i] += x0[i];
    }
}

/// THEORY 4.6: the rigid part of the state goes to zero order, the deformation and elastic
/// velocity to first order; the first-order rigid perturbations start at zero.
fn split_planar<const NQ: usize>(
    y: &SVector<f64, NQ>,
    x: &SVector<f64, NQ>,
    y0: &mut SVector<f64, 3>,
    x0: &mut SVector<f64, 3>,
    y1: &mut SVector<f64, NQ>,
    x1: &mut SVector<f64, NQ>,
) {
    y1.copy_from(y);
    x1.copy_from(x);
    for i in 0..3 {
        y0[i] = y[i];
        x0[i] = x[i];
        y1[i] = 0.0;
        x1[i] = 0.0;
    }
}

/// Declares the registry: one `Model, InertialModel, module;` line per body.
macro_rules! planar_bodies {
    ($($model:ident, $inertial:ident, $module:ident;)+) => {
        $(planar_body!($model, $inertial, $module);)+

        /// The shipped bodies, by registry name.
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        pub enum BodyKind {
            $(
                #[doc = concat!("`", stringify!($module), "`")]
                $model,
            )+
        }

        /// Registry names of all shipped bodies, in declaration order.
        pub const BODY_NAMES: &[&str] = &[$(stringify!($module)),+];

        /// The body named by a scene's `body = "…"` (the `.body` file stem).
        pub fn lookup(name: &str) -> Option<BodyKind> {
            match name {
                $(stringify!($module) => Some(BodyKind::$model),)+
                _ => None,
            }
        }

        impl BodyKind {
            /// Registry name.
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$model => stringify!($module),)+
                }
            }

            /// Call `v` with the concrete model.
            pub fn visit<V: BodyVisitor>(self, v: V) -> V::Output {
                match self {
                    $(Self::$model => v.visit::<
                        { crate::$module::NQ },
                        { 2 * crate::$module::NQ },
                        { 6 + 2 * crate::$module::NQ },
                        $model,
                    >($model),)+
                }
            }
        }
    };
}

planar_bodies! {
    PlanarBeam, PlanarBeamInertial, planar_beam;
    PlanarBeamEnd, PlanarBeamEndInertial, planar_beam_end;
    PlanarBeamN1, PlanarBeamN1Inertial, planar_beam_n1;
    PlanarBeamN2, PlanarBeamN2Inertial, planar_beam_n2;
    PlanarBeamN8, PlanarBeamN8Inertial, planar_beam_n8;
    PlanarBeamN16, PlanarBeamN16Inertial, planar_beam_n16;
    PlanarBeamEndN1, PlanarBeamEndN1Inertial, planar_beam_end_n1;
    PlanarBeamEndN2, PlanarBeamEndN2Inertial, planar_beam_end_n2;
    PlanarBeamEndN8, PlanarBeamEndN8Inertial, planar_beam_end_n8;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registry_round_trips() {
        for name in BODY_NAMES {
            assert_eq!(lookup(name).unwrap().name(), *name);
        }
        assert_eq!(lookup("nope"), None);
    }

    #[test]
    fn length_is_the_beam_length() {
        // Both shipped bodies are the same uniform 2 m beam.
        assert!((<PlanarBeam as PlanarBody<7>>::LENGTH - 2.0).abs() < 1e-12);
        assert!((<PlanarBeamEnd as PlanarBody<7>>::LENGTH - 2.0).abs() < 1e-12);
    }

    #[test]
    fn split_then_reconstruct_is_identity() {
        let y = SVector::<f64, 7>::from_fn(|i, _| 0.1 * i as f64 + 0.3);
        let x = SVector::<f64, 7>::from_fn(|i, _| -0.2 * i as f64 + 1.0);
        let (mut y0, mut x0) = (SVector::zeros(), SVector::zeros());
        let (mut y1, mut x1) = (SVector::zeros(), SVector::zeros());
        let b = PlanarBeamEnd;
        b.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
        assert_eq!(y1.fixed_rows::<3>(0).norm(), 0.0);
        let (mut yr, mut xr) = (SVector::zeros(), SVector::zeros());
        b.reconstruct(&y0, &x0, &y1, &x1, &mut yr, &mut xr);
        assert_eq!((yr, xr), (y, x));
    }

    #[test]
    fn inertial_energy_and_momentum_match_quasi() {
        // Same physical state in both coordinate sets: V = Cᵀ Ṙ.
        let y = SVector::<f64, 7>::from_column_slice(&[0.3, -0.2, 0.7, 0.01, -0.02, 0.005, 0.001]);
        let xq = SVector::<f64, 7>::from_column_slice(&[0.4, -0.1, 1.3, 0.2, -0.1, 0.3, 0.05]);
        let (s, c) = y[2].sin_cos();
        let mut xi = xq;
        xi[0] = c * xq[0] - s * xq[1];
        xi[1] = s * xq[0] + c * xq[1];
        let (eq, ei) = (
            PlanarBeamEnd.energy(&y, &xq),
            PlanarBeamEndInertial.energy(&y, &xi),
        );
        assert!((eq - ei).abs() < 1e-12 * eq.abs(), "{eq} {ei}");
        let (mq, mi) = (
            PlanarBeamEnd.momentum(&y, &xq),
            PlanarBeamEndInertial.momentum(&y, &xi),
        );
        for k in 0..3 {
            assert!((mq.linear[k] - mi.linear[k]).abs() < 1e-12);
            assert!((mq.angular[k] - mi.angular[k]).abs() < 1e-12);
        }
    }
}
