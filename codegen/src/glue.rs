//! The runtime glue of a generated planar body: its model types and their trait impls, the
//! driver type aliases with their concrete sizes, the split and reconstruction of theory §4.6,
//! the validity samples of 6.2, the stations and mode shapes for plots, and the
//! `quasiflex_runtime::Body` impl (as text: this crate does not depend on the runtime).
//!
//! Everything here is emitted with fully qualified paths, so a generated module needs nothing
//! from whoever includes it. Another motion kind emits its own glue beside this one; the runtime
//! and the command line see only `Body` and `BodyInfo`.

mod spatial;

pub use spatial::{deflection_tables, emit_spatial_glue};

use crate::body::BodyIntegrals;
use crate::emit::{EmitError, RustModule, float_lits};
use crate::generate::Orders;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

/// Evenly spaced stations along the line at which mode shapes are tabulated (for drawing the
/// deflected centre line; the tip is the last one).
pub const STATIONS: usize = 33;

/// How the generated module is named in its registry.
#[derive(Clone, Debug)]
pub struct Naming {
    /// Registry (module) name: the file stem, `_n<k>` for a mode-count variant, `_stiff` for
    /// the variant with geometric stiffening.
    pub module: String,
    /// Registry name of the declaration (the file stem).
    pub base: String,
    /// The body type's name: the declared name, `N<k>` appended for a variant.
    pub type_name: String,
    /// The `.body` file as the build named it.
    pub source: String,
    /// Whether the module carries geometric stiffening (theory §6.1).
    pub stiffened: bool,
}

fn lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// `ℓ = √(12 I_c / m)`: the length of the uniform rod with the body's central moment of inertia
/// (exact for a uniform line body, and independent of where the frame's origin is).
pub fn gyration_length(body: &BodyIntegrals) -> f64 {
    (12.0 * (body.i_o - body.s_o * body.s_o / body.m) / body.m).sqrt()
}

/// The mode shapes at [`STATIONS`] evenly spaced stations: `(X, φ[station][mode])`, the
/// functions exactly as the integrals used them.
pub fn mode_shapes(body: &BodyIntegrals) -> (Vec<f64>, Vec<Vec<f64>>) {
    let (a, b) = body.line;
    let x_o = body.origin_station;
    (0..STATIONS)
        .map(|s| {
            let x = a + (b - a) * s as f64 / (STATIONS - 1) as f64;
            (x - x_o, body.modes.eval(x).phi)
        })
        .unzip()
}

/// The mode slopes `∂φ/∂x` at the stations of [`mode_shapes`], `[station][mode]`.
pub fn mode_slopes(body: &BodyIntegrals) -> Vec<Vec<f64>> {
    let (a, b) = body.line;
    (0..STATIONS)
        .map(|s| {
            body.modes
                .eval(a + (b - a) * s as f64 / (STATIONS - 1) as f64)
                .dphi
        })
        .collect()
}

/// `√λ_min(K, M_qq)`, rad/s: the lowest elastic frequency with the rigid motion held (theory
/// 6.1's `ω1` in mean axes; the cantilever frequency for a root frame). Cholesky `M = L Lᵀ`,
/// then cyclic Jacobi on `L⁻¹ K L⁻ᵀ` (symmetric, at most `MAX_MODES` square: no library
/// needed). NaN if `M_qq` is not positive definite (the integrals refuse such a body first).
pub fn first_frequency(body: &BodyIntegrals) -> f64 {
    min_frequency(&body.m_qq, &body.k)
}

/// `√λ_min(K, M)` of a modal mass and stiffness, rad/s (see [`first_frequency`]).
pub fn min_frequency(m: &[Vec<f64>], k: &[Vec<f64>]) -> f64 {
    let n = m.len();
    if n == 0 {
        return f64::INFINITY;
    }
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s = m[i][j] - (0..j).map(|r| l[i][r] * l[j][r]).sum::<f64>();
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return f64::NAN;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    // X = L⁻¹ K (forward substitution per column), then A = X L⁻ᵀ, i.e. (L⁻¹ Xᵀ)ᵀ.
    let lower_solve = |b: &[f64]| {
        let mut x = vec![0.0; n];
        for i in 0..n {
            x[i] = (b[i] - (0..i).map(|r| l[i][r] * x[r]).sum::<f64>()) / l[i][i];
        }
        x
    };
    let cols: Vec<Vec<f64>> = (0..n)
        .map(|c| lower_solve(&(0..n).map(|r| k[r][c]).collect::<Vec<_>>()))
        .collect(); // cols[c][r] = (L⁻¹ K)[r][c]
    let mut a: Vec<Vec<f64>> = (0..n)
        .map(|r| lower_solve(&(0..n).map(|c| cols[c][r]).collect::<Vec<_>>()))
        .collect(); // a[r] = L⁻¹ (row r of L⁻¹K)ᵀ = row r of L⁻¹ K L⁻ᵀ (symmetric)
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                // The smaller root of t² + 2θt − 1 = 0 zeroes a[p][q] (stable rotation).
                let sign = if theta >= 0.0 { 1.0 } else { -1.0 };
                let t = sign / (theta.abs() + (theta * theta + 1.0).sqrt());
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for row in a.iter_mut() {
                    let (arp, arq) = (row[p], row[q]);
                    row[p] = c * arp - s * arq;
                    row[q] = s * arp + c * arq;
                }
                let (rp, rq) = (a[p].clone(), a[q].clone());
                for (r, (apr, aqr)) in rp.into_iter().zip(rq).enumerate() {
                    a[p][r] = c * apr - s * aqr;
                    a[q][r] = s * apr + c * aqr;
                }
            }
        }
    }
    (0..n).map(|i| a[i][i]).fold(f64::INFINITY, f64::min).sqrt()
}

/// Emits the glue of a planar body with `body.n_modes` modes and `loads` loads.
pub fn emit_planar_glue(
    module: &mut RustModule,
    naming: &Naming,
    body: &BodyIntegrals,
    n_loads: usize,
    structured_solve: bool,
    orders: Orders,
) -> Result<(), EmitError> {
    let n = body.n_modes;
    let nq = 3 + n;
    let ty = format_ident!("{}", naming.type_name);
    let inertial = format_ident!("{}Inertial", naming.type_name);
    let (n_l, nq_l, nf_l, np_l, nl_l) =
        (lit(n), lit(nq), lit(2 * nq), lit(6 + 2 * nq), lit(n_loads));
    let coords: Vec<String> = ["Rx", "Ry", "theta"]
        .iter()
        .map(|s| s.to_string())
        .chain((0..n).map(|k| format!("q_{k}")))
        .collect();
    let vels: Vec<String> = ["Vx", "Vy", "omega"]
        .iter()
        .map(|s| s.to_string())
        .chain((0..n).map(|k| format!("p_{k}")))
        .collect();
    let (stations, shapes) = mode_shapes(body);
    let flat: Vec<f64> = shapes.concat();
    let slopes = float_lits("MODE_SLOPES", &mode_slopes(body).concat())?;
    let omega1 = float_lits("FIRST_FREQUENCY", &[first_frequency(body)])?.remove(0);
    let st_l = lit(stations.len());
    let flat_l = lit(flat.len());
    let stations = float_lits("STATIONS", &stations)?;
    let flat = float_lits("MODE_SHAPES", &flat)?;
    let length = float_lits("LENGTH", &[gyration_length(body)])?.remove(0);
    let (module_name, base, declared, source) =
        (&naming.module, &naming.base, &body.name, &naming.source);
    let stiffening = naming.stiffened;
    let rt = quote!(::quasiflex_runtime);
    let sv = quote!(#rt::nalgebra::SVector);
    let sm = quote!(#rt::nalgebra::SMatrix);
    // Without the structured solve (the rigid-elastic coupling depends on the state, as with
    // the foreshortening) the driver factors the mass matrix.
    let accelerations = if structured_solve {
        quote! {
            fn accelerations(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>, u: &[f64], xdot: &mut #sv<f64, #nq_l>) -> Option<bool> {
                Some(full_accel(y, x, u, xdot))
            }
        }
    } else {
        quote! {}
    };
    let declared_items = quote! {
        /// Names of the full model's coordinates `y` (CSV columns).
        pub const COORDINATE_NAMES: [&str; #nq_l] = [#(#coords),*];
        /// Names of the full model's quasi-velocities `x`.
        pub const VELOCITY_NAMES: [&str; #nq_l] = [#(#vels),*];
        /// Characteristic length `ℓ = √(12 I_c / m)` of the deflection ratio (theory §6.2), m.
        pub const LENGTH: f64 = #length;
        /// Body-frame stations along the line at which [`MODE_SHAPES`] are tabulated, m.
        pub const STATIONS: [f64; #st_l] = [#(#stations),*];
        /// Mode shapes at [`STATIONS`], row-major: `N_MODES` values per station.
        pub const MODE_SHAPES: [f64; #flat_l] = [#(#flat),*];
        /// Mode slopes `∂φ/∂x` at [`STATIONS`], laid out as [`MODE_SHAPES`].
        pub const MODE_SLOPES: [f64; #flat_l] = [#(#slopes),*];
        /// Lowest elastic frequency with the rigid motion held, `√λ_min(K, M_qq)`, rad/s.
        pub const FIRST_FREQUENCY: f64 = #omega1;
        /// What this body declares, for the runtime and the command line.
        pub const INFO: #rt::BodyInfo = #rt::BodyInfo {
            name: #module_name,
            base: #base,
            declared: #declared,
            source: #source,
            motion: #rt::MotionKind::Planar,
            n_modes: N_MODES,
            rigid_coordinates: 3,
            rigid_velocities: 3,
            coordinates: &COORDINATE_NAMES,
            velocities: &VELOCITY_NAMES,
            loads: &LOAD_NAMES,
            length: LENGTH,
            stations: &STATIONS,
            mode_shapes: &MODE_SHAPES,
            tip_modes: &PHI_TIP,
            mode_slopes: &MODE_SLOPES,
            first_frequency: FIRST_FREQUENCY,
            stiffening: #stiffening,
        };

        /// The body in quasi-coordinates `y = (Rx, Ry, θ, q)`, `x = (Vx, Vy, ω, p)`: full,
        /// zero-order and first-order models, and the [`quasiflex_runtime::Body`] the command
        /// line runs.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct #ty;

    };
    let inertial_type = if orders.full {
        quote! {
        /// The full model in inertial coordinates `x = (Ṙx, Ṙy, θ̇, q̇)`, `ẏ = x` (the reference
        /// the quasi-coordinate model is checked against).
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct #inertial;

        }
    } else {
        quote! {}
    };
    let model_alias = quote! {
        /// This module's body type (and its value) under the name every generated module gives
        /// it, for code written over modules.
        pub use self::#ty as Model;

    };
    let full_aliases = if orders.full {
        quote! {
        /// The full model as an ODE, state `[y; x]`.
        pub type FullOde<L> = #rt::FullOde<#ty, L, #nq_l, #nq_l, #nf_l>;
        /// The inertial-coordinate full model as an ODE, state `[y; ẏ]`.
        pub type InertialOde<L> = #rt::FullOde<#inertial, L, #nq_l, #nq_l, #nf_l>;
        }
    } else {
        quote! {}
    };
    let rigid_alias = if orders.zero {
        quote! {
        /// The zero-order (rigid) model as an ODE, state `[y0; x0]`.
        pub type RigidOde<L> = #rt::RigidOde<#ty, L, 3, 3, 6>;
        }
    } else {
        quote! {}
    };
    let first_alias = if orders.first {
        quote! {
        /// The perturbation model as an ODE, state `[y0; x0; y1; x1]`.
        pub type PerturbationOde<L> = #rt::PerturbationOde<#ty, #ty, L, 3, 3, #nq_l, #nq_l, #np_l>;

        }
    } else {
        quote! {}
    };
    let full_impls = if orders.full {
        quote! {
        impl #rt::FullModel<#nq_l, #nq_l> for #ty {
            fn kinematics(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>, ydot: &mut #sv<f64, #nq_l>) {
                full_kinematics(y, x, ydot);
            }
            fn mass_matrix(&self, y: &#sv<f64, #nq_l>, m: &mut #sm<f64, #nq_l, #nq_l>) {
                full_mass(y, m);
            }
            fn forcing(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>, u: &[f64], f: &mut #sv<f64, #nq_l>) {
                full_forcing(y, x, u, f);
            }
            #accelerations
            fn residual_jacobian(
                &self,
                y: &#sv<f64, #nq_l>,
                x: &#sv<f64, #nq_l>,
                xdot: &#sv<f64, #nq_l>,
                u: &[f64],
                jy: &mut #sm<f64, #nq_l, #nq_l>,
                jx: &mut #sm<f64, #nq_l, #nq_l>,
            ) -> Option<()> {
                full_jacobian_y(y, x, xdot, u, jy);
                full_jacobian_x(y, x, u, jx);
                Some(())
            }
            fn kinematics_jacobian(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>, jy: &mut #sm<f64, #nq_l, #nq_l>) -> Option<()> {
                full_kinematics_jacobian(y, x, jy);
                Some(())
            }
            fn energy(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>) -> f64 {
                kinetic_energy(y, x) + potential_energy(y)
            }
            fn momentum(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>) -> #rt::Momentum {
                let mut out = #sv::<f64, 3>::zeros();
                momentum(y, x, &mut out);
                #rt::Momentum { linear: [out[0], out[1], 0.0], angular: [0.0, 0.0, out[2]] }
            }
        }

        impl #rt::FullModel<#nq_l, #nq_l> for #inertial {
            fn kinematics(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>, ydot: &mut #sv<f64, #nq_l>) {
                inertial_full_kinematics(y, x, ydot);
            }
            fn mass_matrix(&self, y: &#sv<f64, #nq_l>, m: &mut #sm<f64, #nq_l, #nq_l>) {
                inertial_full_mass(y, m);
            }
            fn forcing(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>, u: &[f64], f: &mut #sv<f64, #nq_l>) {
                inertial_full_forcing(y, x, u, f);
            }
            fn energy(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>) -> f64 {
                let mut m = #sm::<f64, #nq_l, #nq_l>::zeros();
                inertial_full_mass(y, &mut m);
                0.5 * x.dot(&(m * x)) + potential_energy(y)
            }
            /// From the generalised momenta `π = M(y) ẏ`: the `Rx`, `Ry` momenta are `P_I`, the
            /// `θ` momentum is the angular momentum about the moving origin `o`, and
            /// `H_O = H_o + R × P_I`.
            fn momentum(&self, y: &#sv<f64, #nq_l>, x: &#sv<f64, #nq_l>) -> #rt::Momentum {
                let mut m = #sm::<f64, #nq_l, #nq_l>::zeros();
                inertial_full_mass(y, &mut m);
                let pi = m * x;
                #rt::Momentum {
                    linear: [pi[0], pi[1], 0.0],
                    angular: [0.0, 0.0, pi[2] + y[0] * pi[1] - y[1] * pi[0]],
                }
            }
        }

        }
    } else {
        quote! {}
    };
    let zero_impl = if orders.zero {
        quote! {
        impl #rt::ZeroOrderModel<3, 3> for #ty {
            fn kinematics(&self, y0: &#sv<f64, 3>, x0: &#sv<f64, 3>, ydot0: &mut #sv<f64, 3>) {
                zero_kinematics(y0, x0, ydot0);
            }
            fn mass_matrix(&self, m0: &mut #sm<f64, 3, 3>) {
                // Constant in quasi-coordinates; the argument is unused.
                zero_mass(&#sv::zeros(), m0);
            }
            fn forcing(&self, y0: &#sv<f64, 3>, x0: &#sv<f64, 3>, u: &[f64], f0: &mut #sv<f64, 3>) {
                zero_forcing(y0, x0, u, f0);
            }
        }

        }
    } else {
        quote! {}
    };
    let first_impl = if orders.first {
        quote! {
        impl #rt::FirstOrderModel<3, 3, #nq_l, #nq_l> for #ty {
            fn mass_matrix(&self, m: &mut #sm<f64, #nq_l, #nq_l>) {
                first_mass(&#sv::zeros(), m);
            }
            fn damping(&self, at: &#rt::OperatingPoint<'_, 3, 3>, d: &mut #sm<f64, #nq_l, #nq_l>) {
                first_damping(at.y0, at.x0, at.xdot0, at.u, d);
            }
            fn stiffness(&self, at: &#rt::OperatingPoint<'_, 3, 3>, k: &mut #sm<f64, #nq_l, #nq_l>) {
                first_stiffness(at.y0, at.x0, at.xdot0, at.u, k);
            }
            fn forcing(&self, at: &#rt::OperatingPoint<'_, 3, 3>, d: &mut #sv<f64, #nq_l>) {
                first_forcing(at.y0, at.x0, at.xdot0, at.u, d);
            }
            fn accelerations(
                &self,
                at: &#rt::OperatingPoint<'_, 3, 3>,
                y1: &#sv<f64, #nq_l>,
                x1: &#sv<f64, #nq_l>,
                xdot1: &mut #sv<f64, #nq_l>,
            ) -> Option<()> {
                first_accel(at.y0, at.x0, at.xdot0, at.u, y1, x1, xdot1);
                Some(())
            }
            fn kinematics(
                &self,
                at: &#rt::OperatingPoint<'_, 3, 3>,
                y1: &#sv<f64, #nq_l>,
                x1: &#sv<f64, #nq_l>,
                ydot1: &mut #sv<f64, #nq_l>,
            ) {
                first_kinematics(at.y0, at.x0, y1, x1, ydot1);
            }
            fn perturbation_rates(
                &self,
                (y0, x0, y1, x1): &#rt::PerturbationParts<3, 3, #nq_l, #nq_l>,
                u: &[f64],
                (yd0, xd0, yd1, xd1): &mut #rt::PerturbationParts<3, 3, #nq_l, #nq_l>,
            ) -> Option<()> {
                perturbation_rates(y0, x0, y1, x1, u, yd0, xd0, yd1, xd1);
                Some(())
            }
        }

        }
    } else {
        quote! {}
    };
    let full_arm = if orders.full {
        quote! {
            #rt::ModelKind::Full => {
                #rt::simulate::full::<Self, #nq_l, #nq_l, #nf_l>(*self, &INFO, #nl_l, run, observer)
            }
        }
    } else {
        not_generated(quote!(Full))
    };
    let rigid_arm = if orders.zero {
        quote! {
            #rt::ModelKind::Rigid => #rt::simulate::rigid::<Self, 3, 3, 6, #nq_l, #nq_l, #nq_l, #nq_l>(
                *self, #nl_l, run, observer,
            ),
        }
    } else {
        not_generated(quote!(Rigid))
    };
    let perturbation_arm = if orders.first {
        quote! {
            #rt::ModelKind::Perturbation => #rt::simulate::perturbation::<
                Self, 3, 3, #nq_l, #nq_l, #nq_l, #nq_l, #np_l, #nf_l,
            >(*self, &INFO, #nl_l, run, observer),
        }
    } else {
        not_generated(quote!(Perturbation))
    };
    let generated = generated_models(orders);
    let momentum_of_state = if orders.full {
        quote! { #rt::FullModel::momentum(self, &y, &x) }
    } else {
        quote! {
            let mut out = #sv::<f64, 3>::zeros();
            momentum(&y, &x, &mut out);
            #rt::Momentum { linear: [out[0], out[1], 0.0], angular: [0.0, 0.0, out[2]] }
        }
    };
    // The inertial form (the check's reference) comes with every order.
    let residuals = if orders == Orders::ALL {
        quote! {
            fn inertial_residuals(&self, zero: [&[f64]; 3], first: [&[f64]; 3], u: &[f64]) -> Option<Vec<f64>> {
                let [g0, gd0, gdd0] = zero.map(#sv::<f64, 3>::from_column_slice);
                let [g1, gd1, gdd1] = first.map(#sv::<f64, #nq_l>::from_column_slice);
                let (mut m0, mut f0) = (#sm::<f64, 3, 3>::zeros(), #sv::<f64, 3>::zeros());
                inertial_zero_mass(&g0, &mut m0);
                inertial_zero_forcing(&g0, &gd0, u, &mut f0);
                let r0 = m0 * gdd0 - f0;
                let (mut m1, mut d1, mut k1) = (
                    #sm::<f64, #nq_l, #nq_l>::zeros(),
                    #sm::<f64, #nq_l, #nq_l>::zeros(),
                    #sm::<f64, #nq_l, #nq_l>::zeros(),
                );
                let mut f1 = #sv::<f64, #nq_l>::zeros();
                inertial_first_mass(&g0, &mut m1);
                inertial_first_damping(&g0, &gd0, &gdd0, u, &mut d1);
                inertial_first_stiffness(&g0, &gd0, &gdd0, u, &mut k1);
                inertial_first_forcing(&g0, &gd0, &gdd0, u, &mut f1);
                let r1 = m1 * gdd1 + d1 * gd1 + k1 * g1 - f1;
                Some(r0.iter().chain(r1.iter()).copied().collect())
            }
        }
    } else {
        quote! {
            fn inertial_residuals(&self, _zero: [&[f64]; 3], _first: [&[f64]; 3], _u: &[f64]) -> Option<Vec<f64>> {
                None
            }
        }
    };
    let body_impls = quote! {
        /// theory (P12) and 4.6, planar: `R = R0 + R1`, `θ = θ0 + θ1`, `q = q1` (and the same for
        /// the velocities); the split sends the rigid part to zero order and starts the
        /// first-order rigid perturbations at zero.
        impl #rt::Reconstruct<3, 3, #nq_l, #nq_l, #nq_l, #nq_l> for #ty {
            fn reconstruct(
                &self,
                y0: &#sv<f64, 3>,
                x0: &#sv<f64, 3>,
                y1: &#sv<f64, #nq_l>,
                x1: &#sv<f64, #nq_l>,
                y: &mut #sv<f64, #nq_l>,
                x: &mut #sv<f64, #nq_l>,
            ) {
                y.copy_from(y1);
                x.copy_from(x1);
                for i in 0..3 {
                    y[i] += y0[i];
                    x[i] += x0[i];
                }
            }
            fn split(
                &self,
                y: &#sv<f64, #nq_l>,
                x: &#sv<f64, #nq_l>,
                y0: &mut #sv<f64, 3>,
                x0: &mut #sv<f64, 3>,
                y1: &mut #sv<f64, #nq_l>,
                x1: &mut #sv<f64, #nq_l>,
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
            fn validity(
                &self,
                _y0: &#sv<f64, 3>,
                x0: &#sv<f64, 3>,
                y1: &#sv<f64, #nq_l>,
                x1: &#sv<f64, #nq_l>,
            ) -> #rt::ValiditySample {
                let (deflection, slope) = INFO.deformation(&y1.as_slice()[3..]);
                #rt::ValiditySample {
                    omega0: x0[2].abs(),
                    omega1: x1[2].abs(),
                    rotation1: y1[2].abs(),
                    deflection_ratio: deflection / LENGTH,
                    slope,
                }
            }
        }

        impl #rt::Body for #ty {
            fn info(&self) -> &'static #rt::BodyInfo {
                &INFO
            }
            fn initial_state(&self, initial: &#rt::scene::Initial, q: &[f64], p: &[f64]) -> (Vec<f64>, Vec<f64>) {
                let (mut y, mut x) = (vec![0.0; #nq_l], vec![0.0; #nq_l]);
                for (k, v) in initial.r.iter().take(2).enumerate() {
                    y[k] = *v;
                }
                for (k, v) in initial.v.iter().take(2).enumerate() {
                    x[k] = *v;
                }
                y[2] = initial.theta;
                x[2] = initial.omega;
                for (k, (q, p)) in q.iter().zip(p).take(#n_l).enumerate() {
                    y[3 + k] = *q;
                    x[3 + k] = *p;
                }
                (y, x)
            }
            fn simulate(
                &self,
                run: #rt::Run<'_>,
                observer: &mut #rt::Observer<'_>,
            ) -> Result<#rt::RunOutcome, #rt::SimulateError> {
                match run.model {
                    #full_arm
                    #rigid_arm
                    #perturbation_arm
                }
            }
            #generated
            fn state_energy(&self, y: &[f64], x: &[f64]) -> f64 {
                let (y, x) = (#sv::<f64, #nq_l>::from_column_slice(y), #sv::<f64, #nq_l>::from_column_slice(x));
                kinetic_energy(&y, &x) + potential_energy(&y)
            }
            fn state_momentum(&self, y: &[f64], x: &[f64]) -> #rt::Momentum {
                let (y, x) = (#sv::<f64, #nq_l>::from_column_slice(y), #sv::<f64, #nq_l>::from_column_slice(x));
                #momentum_of_state
            }
            fn attitude(&self, y: &[f64]) -> f64 {
                y[2]
            }
            #residuals
        }
    };
    module.item(quote! {
        #declared_items #inertial_type #model_alias #full_aliases #rigid_alias #first_alias
        #full_impls #zero_impl #first_impl #body_impls
    });
    Ok(())
}

/// The `simulate` match arm of a model the module's `orders:` leave out.
pub(crate) fn not_generated(kind: TokenStream) -> TokenStream {
    let rt = quote!(::quasiflex_runtime);
    quote! { #rt::ModelKind::#kind => Err(#rt::SimulateError::NotGenerated(#rt::ModelKind::#kind)), }
}

/// `Body::generated` of a module with only some orders; a module with every order keeps the
/// trait's default (every model generated).
pub(crate) fn generated_models(orders: Orders) -> TokenStream {
    if orders == Orders::ALL {
        return quote! {};
    }
    let rt = quote!(::quasiflex_runtime);
    let (full, zero, first) = (orders.full, orders.zero, orders.first);
    quote! {
        fn generated(&self, model: #rt::ModelKind) -> bool {
            match model {
                #rt::ModelKind::Full => #full,
                #rt::ModelKind::Rigid => #zero,
                #rt::ModelKind::Perturbation => #first,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::Source;

    fn integrated(name: &str, modes: Option<usize>) -> BodyIntegrals {
        let path = format!("{}/../bodies/{name}.body", env!("CARGO_MANIFEST_DIR"));
        let i = Source::read(path)
            .unwrap()
            .parse()
            .unwrap()
            .with_modes(modes);
        i.integrate().unwrap().integrals
    }

    /// The tabulated functions are the φ the integrals were computed with (at the generator's
    /// own quadrature points, where `integrate` scaled them separately), and the table's ends
    /// carry the closed-form end values of mass-normalised free-free modes, |φ_i(±L/2)| =
    /// 2/√m for a uniform beam.
    #[test]
    fn shapes_are_the_integrated_modes() {
        for (name, modes) in [
            ("planar_beam", None),
            ("planar_beam", Some(8)),
            ("planar_beam_end", None),
        ] {
            let ints = integrated(name, modes);
            for p in &ints.points {
                let v = ints.modes.eval(p.x + ints.origin_station).phi;
                for (u, w) in v.iter().zip(&p.phi) {
                    assert!((u - w).abs() < 1e-12, "{name}: {u} vs {w}");
                }
            }
            let (a, b) = ints.line;
            let (x, phi) = mode_shapes(&ints);
            assert_eq!((x.len(), phi.len()), (STATIONS, STATIONS));
            assert_eq!(x[0], a - ints.origin_station);
            assert_eq!(*x.last().unwrap(), b - ints.origin_station);
            if name == "planar_beam" {
                let end = 2.0 / ints.m.sqrt();
                for v in phi[0].iter().chain(phi.last().unwrap()) {
                    assert!(
                        (v.abs() - end).abs() < 1e-9,
                        "{name}: |φ(end)| = {v}, {end}"
                    );
                }
            }
        }
    }

    /// `ω1` against closed forms: the uniform free-free beam's `(4.7300)² √(EI/(ρA L⁴))` in
    /// mean axes, and the clamped-free `(1.8751)² √(EI/(ρA L⁴))` for the end-origin beam (its
    /// polynomial Ritz basis is the cantilever's, an upper bound within 1e-4 at 4 functions);
    /// the slopes are the derivatives of the tabulated shapes (central differences).
    #[test]
    fn first_frequency_and_slopes() {
        let scale = (700.0_f64 / (2.7 * 16.0)).sqrt();
        let free = 4.730_040_744_862_704_f64.powi(2) * scale;
        let clamped = 1.875_104_068_711_961_f64.powi(2) * scale;
        let w = first_frequency(&integrated("planar_beam", None));
        assert!((w / free - 1.0).abs() < 1e-8, "{w} vs {free}");
        let w = first_frequency(&integrated("planar_beam_end", None));
        assert!(w >= clamped && w / clamped - 1.0 < 1e-4, "{w} vs {clamped}");
        let ints = integrated("planar_beam_end", None);
        let (x, phi) = mode_shapes(&ints);
        let dphi = mode_slopes(&ints);
        for s in 1..STATIONS - 1 {
            for m in 0..ints.n_modes {
                let fd = (phi[s + 1][m] - phi[s - 1][m]) / (x[s + 1] - x[s - 1]);
                assert!(
                    (fd - dphi[s][m]).abs() < 2e-2 * (1.0 + dphi[s][m].abs()),
                    "{fd} vs {}",
                    dphi[s][m]
                );
            }
        }
    }

    /// `ℓ` of a uniform rod is its length, wherever the origin is.
    #[test]
    fn gyration_length_of_the_uniform_beam() {
        for name in ["planar_beam", "planar_beam_end"] {
            let ints = integrated(name, None);
            assert!((gyration_length(&ints) - 2.0).abs() < 1e-12, "{name}");
        }
    }
}
