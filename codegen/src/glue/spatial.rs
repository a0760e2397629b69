//! The runtime glue of a generated spatial body (state layout `y = (R, e, q)`,
//! `x = (V, ω, p)`, first order `y1 = (R1, π1, q1)`): model types and trait impls with the
//! concrete sizes, the split and reconstruction of theory §4.6 with `C = C0 exp(π̃1)`, the
//! quaternion's projection, the validity samples, and the `Body` impl.

use super::{Naming, STATIONS, lit, min_frequency};
use crate::body::SpatialIntegrals;
use crate::emit::{EmitError, RustModule, float_lits};
use crate::generate::Orders;
use crate::spec::FieldKind;
use quote::{format_ident, quote};

/// Deflection tables of a spatial body: for each appendage and each body axis along which
/// one of its fields moves the line, [`STATIONS`] rows of `n` values (the displacement
/// component per coordinate); stations are the body-frame coordinate along the line's axis.
/// The tip is the first appendage's end, along the direction of its first field that moves
/// the line.
pub fn deflection_tables(body: &SpatialIntegrals) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = body.n_modes;
    let (mut stations, mut shapes, mut slopes) = (Vec::new(), Vec::new(), Vec::new());
    let mut tip = vec![0.0; n];
    for (ai, ap) in body.appendages.iter().enumerate() {
        let mut comps: Vec<usize> = Vec::new();
        for f in &ap.fields {
            if f.kind == FieldKind::Torsion {
                continue;
            }
            let c = (0..3).find(|&c| f.dir[c] != 0.0).unwrap_or(0);
            if !comps.contains(&c) {
                comps.push(c);
            }
        }
        let (a, b) = ap.line;
        for (ci, &c) in comps.iter().enumerate() {
            for s in 0..STATIONS {
                let x = a + (b - a) * s as f64 / (STATIONS - 1) as f64;
                let p = ap.point(x);
                let along = (0..3).map(|k| p[k] * ap.axis[k].abs()).sum::<f64>();
                stations.push(along);
                let mut row = vec![0.0; n];
                let mut srow = vec![0.0; n];
                for f in &ap.fields {
                    if f.kind == FieldKind::Torsion || f.dir[c] == 0.0 {
                        continue;
                    }
                    let v = f.modes.eval(x);
                    for (i, k) in f.coords.clone().enumerate() {
                        row[k] = f.dir[c] * v.phi[i];
                        srow[k] = f.dir[c] * v.dphi[i];
                    }
                }
                if ai == 0 && ci == 0 && s == STATIONS - 1 {
                    tip.clone_from(&row);
                }
                shapes.extend(row);
                slopes.extend(srow);
            }
        }
    }
    (stations, shapes, slopes, tip)
}

/// Emits the glue of a spatial body.
pub fn emit_spatial_glue(
    module: &mut RustModule,
    naming: &Naming,
    body: &SpatialIntegrals,
    n_loads: usize,
    has_accel1: bool,
    has_rates: bool,
    orders: Orders,
) -> Result<(), EmitError> {
    let n = body.n_modes;
    let (ny, nx) = (7 + n, 6 + n);
    let (ny1, nx1) = (6 + n, 6 + n);
    let ty = format_ident!("{}", naming.type_name);
    let (n_l, ny_l, nx_l, ny1_l, nx1_l) = (lit(n), lit(ny), lit(nx), lit(ny1), lit(nx1));
    let (nf_l, np_l, nl_l) = (lit(ny + nx), lit(13 + ny1 + nx1), lit(n_loads));
    // The split schemes' first-order size `N1 = NY1 + NX1` (one less than `NY + NX`: π1 has
    // three components where e has four).
    let n1_l = lit(ny1 + nx1);
    let coords: Vec<String> = ["Rx", "Ry", "Rz", "e0", "e1", "e2", "e3"]
        .iter()
        .map(|s| s.to_string())
        .chain(body.coord_names.iter().map(|c| format!("q_{c}")))
        .collect();
    let vels: Vec<String> = ["Vx", "Vy", "Vz", "wx", "wy", "wz"]
        .iter()
        .map(|s| s.to_string())
        .chain(body.coord_names.iter().map(|c| format!("p_{c}")))
        .collect();
    let (stations, shapes, slopes, tip) = deflection_tables(body);
    let st_l = lit(stations.len());
    let flat_l = lit(shapes.len());
    let stations = float_lits("STATIONS", &stations)?;
    let shapes = float_lits("MODE_SHAPES", &shapes)?;
    let slopes = float_lits("MODE_SLOPES", &slopes)?;
    let tip = float_lits("PHI_TIP", &tip)?;
    let omega1 = float_lits("FIRST_FREQUENCY", &[min_frequency(&body.m_qq, &body.k)])?.remove(0);
    let length = float_lits("LENGTH", &[body.length()])?.remove(0);
    let (module_name, base, declared, source) =
        (&naming.module, &naming.base, &body.name, &naming.source);
    let rt = quote!(::quasiflex_runtime);
    let sv = quote!(#rt::nalgebra::SVector);
    let sm = quote!(#rt::nalgebra::SMatrix);
    let first_accel = if has_accel1 {
        quote! {
            fn accelerations(
                &self,
                at: &#rt::OperatingPoint<'_, 7, 6>,
                y1: &#sv<f64, #ny1_l>,
                x1: &#sv<f64, #nx1_l>,
                xdot1: &mut #sv<f64, #nx1_l>,
            ) -> Option<()> {
                first_accel(at.y0, at.x0, at.xdot0, at.u, y1, x1, xdot1);
                Some(())
            }
        }
    } else {
        quote! {}
    };
    let rates = if has_rates {
        quote! {
            fn perturbation_rates(
                &self,
                (y0, x0, y1, x1): &#rt::PerturbationParts<7, 6, #ny1_l, #nx1_l>,
                u: &[f64],
                (yd0, xd0, yd1, xd1): &mut #rt::PerturbationParts<7, 6, #ny1_l, #nx1_l>,
            ) -> Option<()> {
                perturbation_rates(y0, x0, y1, x1, u, yd0, xd0, yd1, xd1);
                Some(())
            }
        }
    } else {
        quote! {}
    };
    let declared_items = quote! {
        /// Number of coordinates `y = (R, e, q)`.
        pub const NY: usize = #ny_l;
        /// Number of quasi-velocities `x = (V, ω, p)`.
        pub const NX: usize = #nx_l;
        /// Names of the full model's coordinates `y` (CSV columns).
        pub const COORDINATE_NAMES: [&str; #ny_l] = [#(#coords),*];
        /// Names of the full model's quasi-velocities `x`.
        pub const VELOCITY_NAMES: [&str; #nx_l] = [#(#vels),*];
        /// Characteristic length `ℓ` of the deflection ratio (the longest appendage), m.
        pub const LENGTH: f64 = #length;
        /// Body-frame coordinate along each appendage's axis of the rows of [`MODE_SHAPES`], m.
        pub const STATIONS: [f64; #st_l] = [#(#stations),*];
        /// Displacement component per coordinate at [`STATIONS`], row-major (`N_MODES` per
        /// row): each appendage, each axis its fields move it along.
        pub const MODE_SHAPES: [f64; #flat_l] = [#(#shapes),*];
        /// The slopes of the rows of [`MODE_SHAPES`] along the line.
        pub const MODE_SLOPES: [f64; #flat_l] = [#(#slopes),*];
        /// The first appendage's tip displacement along its first field's direction, per coordinate.
        pub const PHI_TIP: [f64; #n_l] = [#(#tip),*];
        /// Lowest elastic frequency with the rigid motion held, `√λ_min(K, M_qq)`, rad/s.
        pub const FIRST_FREQUENCY: f64 = #omega1;
        /// What this body declares, for the runtime and the command line.
        pub const INFO: #rt::BodyInfo = #rt::BodyInfo {
            name: #module_name,
            base: #base,
            declared: #declared,
            source: #source,
            motion: #rt::MotionKind::Spatial,
            n_modes: N_MODES,
            rigid_coordinates: 7,
            rigid_velocities: 6,
            coordinates: &COORDINATE_NAMES,
            velocities: &VELOCITY_NAMES,
            loads: &LOAD_NAMES,
            length: LENGTH,
            stations: &STATIONS,
            mode_shapes: &MODE_SHAPES,
            tip_modes: &PHI_TIP,
            mode_slopes: &MODE_SLOPES,
            first_frequency: FIRST_FREQUENCY,
            stiffening: false,
        };

        /// The body in quasi-coordinates `y = (R, e, q)` (`e` a unit quaternion, scalar first),
        /// `x = (V, ω, p)`: full, zero-order and first-order models, and the
        /// [`quasiflex_runtime::Body`] the command line runs.
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct #ty;

        /// This module's body type under the name every generated module gives it.
        pub use self::#ty as Model;

    };
    let full_aliases = if orders.full {
        quote! {
        /// The full model as an ODE, state `[y; x]`.
        pub type FullOde<L> = #rt::FullOde<#ty, L, #ny_l, #nx_l, #nf_l>;
        }
    } else {
        quote! {}
    };
    let rigid_alias = if orders.zero {
        quote! {
        /// The zero-order (rigid) model as an ODE, state `[y0; x0]`.
        pub type RigidOde<L> = #rt::RigidOde<#ty, L, 7, 6, 13>;
        }
    } else {
        quote! {}
    };
    let first_alias = if orders.first {
        quote! {
        /// The perturbation model as an ODE, state `[y0; x0; y1; x1]`.
        pub type PerturbationOde<L> = #rt::PerturbationOde<#ty, #ty, L, 7, 6, #ny1_l, #nx1_l, #np_l>;

        }
    } else {
        quote! {}
    };
    let full_impls = if orders.full {
        quote! {
        impl #rt::FullModel<#ny_l, #nx_l> for #ty {
            fn kinematics(&self, y: &#sv<f64, #ny_l>, x: &#sv<f64, #nx_l>, ydot: &mut #sv<f64, #ny_l>) {
                full_kinematics(y, x, ydot);
            }
            fn mass_matrix(&self, y: &#sv<f64, #ny_l>, m: &mut #sm<f64, #nx_l, #nx_l>) {
                full_mass(y, m);
            }
            fn forcing(&self, y: &#sv<f64, #ny_l>, x: &#sv<f64, #nx_l>, u: &[f64], f: &mut #sv<f64, #nx_l>) {
                full_forcing(y, x, u, f);
            }
            fn residual_jacobian(
                &self,
                y: &#sv<f64, #ny_l>,
                x: &#sv<f64, #nx_l>,
                xdot: &#sv<f64, #nx_l>,
                u: &[f64],
                jy: &mut #sm<f64, #nx_l, #ny_l>,
                jx: &mut #sm<f64, #nx_l, #nx_l>,
            ) -> Option<()> {
                full_jacobian_y(y, x, xdot, u, jy);
                full_jacobian_x(y, x, u, jx);
                Some(())
            }
            fn kinematics_jacobian(&self, y: &#sv<f64, #ny_l>, x: &#sv<f64, #nx_l>, jy: &mut #sm<f64, #ny_l, #ny_l>) -> Option<()> {
                full_kinematics_jacobian(y, x, jy);
                Some(())
            }
            fn energy(&self, y: &#sv<f64, #ny_l>, x: &#sv<f64, #nx_l>) -> f64 {
                kinetic_energy(y, x) + potential_energy(y)
            }
            fn momentum(&self, y: &#sv<f64, #ny_l>, x: &#sv<f64, #nx_l>) -> #rt::Momentum {
                let mut out = #sv::<f64, 6>::zeros();
                momentum(y, x, &mut out);
                #rt::Momentum { linear: [out[0], out[1], out[2]], angular: [out[3], out[4], out[5]] }
            }
            fn project(&self, y: &mut #sv<f64, #ny_l>) -> f64 {
                #rt::attitude::quat_normalise(&mut y.as_mut_slice()[3..7])
            }
        }

        }
    } else {
        quote! {}
    };
    let zero_impl = if orders.zero {
        quote! {
        impl #rt::ZeroOrderModel<7, 6> for #ty {
            fn kinematics(&self, y0: &#sv<f64, 7>, x0: &#sv<f64, 6>, ydot0: &mut #sv<f64, 7>) {
                zero_kinematics(y0, x0, ydot0);
            }
            fn mass_matrix(&self, m0: &mut #sm<f64, 6, 6>) {
                // Constant in quasi-coordinates; the argument is unused.
                zero_mass(&#sv::zeros(), m0);
            }
            fn forcing(&self, y0: &#sv<f64, 7>, x0: &#sv<f64, 6>, u: &[f64], f0: &mut #sv<f64, 6>) {
                zero_forcing(y0, x0, u, f0);
            }
            fn project(&self, y0: &mut #sv<f64, 7>) -> f64 {
                #rt::attitude::quat_normalise(&mut y0.as_mut_slice()[3..7])
            }
        }

        }
    } else {
        quote! {}
    };
    let first_impl = if orders.first {
        quote! {
        impl #rt::FirstOrderModel<7, 6, #ny1_l, #nx1_l> for #ty {
            fn mass_matrix(&self, m: &mut #sm<f64, #nx1_l, #nx1_l>) {
                first_mass(&#sv::zeros(), m);
            }
            fn damping(&self, at: &#rt::OperatingPoint<'_, 7, 6>, d: &mut #sm<f64, #nx1_l, #nx1_l>) {
                first_damping(at.y0, at.x0, at.xdot0, at.u, d);
            }
            fn stiffness(&self, at: &#rt::OperatingPoint<'_, 7, 6>, k: &mut #sm<f64, #nx1_l, #ny1_l>) {
                first_stiffness(at.y0, at.x0, at.xdot0, at.u, k);
            }
            fn forcing(&self, at: &#rt::OperatingPoint<'_, 7, 6>, d: &mut #sv<f64, #nx1_l>) {
                first_forcing(at.y0, at.x0, at.xdot0, at.u, d);
            }
            #first_accel
            fn kinematics(
                &self,
                at: &#rt::OperatingPoint<'_, 7, 6>,
                y1: &#sv<f64, #ny1_l>,
                x1: &#sv<f64, #nx1_l>,
                ydot1: &mut #sv<f64, #ny1_l>,
            ) {
                first_kinematics(at.y0, at.x0, y1, x1, ydot1);
            }
            #rates
        }

        }
    } else {
        quote! {}
    };
    let full_arm = if orders.full {
        quote! {
            #rt::ModelKind::Full => {
                #rt::simulate::full::<Self, #ny_l, #nx_l, #nf_l>(*self, &INFO, #nl_l, run, observer)
            }
        }
    } else {
        crate::glue::not_generated(quote!(Full))
    };
    let rigid_arm = if orders.zero {
        quote! {
            #rt::ModelKind::Rigid => #rt::simulate::rigid::<Self, 7, 6, 13, #ny1_l, #nx1_l, #ny_l, #nx_l>(
                *self, #nl_l, run, observer,
            ),
        }
    } else {
        crate::glue::not_generated(quote!(Rigid))
    };
    let perturbation_arm = if orders.first {
        quote! {
            #rt::ModelKind::Perturbation => #rt::simulate::perturbation::<
                Self, 7, 6, #ny1_l, #nx1_l, #ny_l, #nx_l, #np_l, #n1_l,
            >(*self, &INFO, #nl_l, run, observer),
        }
    } else {
        crate::glue::not_generated(quote!(Perturbation))
    };
    let generated = crate::glue::generated_models(orders);
    let momentum_of_state = if orders.full {
        quote! { #rt::FullModel::momentum(self, &y, &x) }
    } else {
        quote! {
            let mut out = #sv::<f64, 6>::zeros();
            momentum(&y, &x, &mut out);
            #rt::Momentum { linear: [out[0], out[1], out[2]], angular: [out[3], out[4], out[5]] }
        }
    };
    let body_impls = quote! {
        /// theory (P12) and 4.6 in space: `R = R0 + R1`, `e = e0 ⊗ exp(π1/2)` (that is
        /// `C = C0 exp(π̃1)`), `q = q1`, `x = x0 + x1`; the split sends the rigid part to zero
        /// order and starts the first-order rigid perturbations at zero.
        impl #rt::Reconstruct<7, 6, #ny1_l, #nx1_l, #ny_l, #nx_l> for #ty {
            fn reconstruct(
                &self,
                y0: &#sv<f64, 7>,
                x0: &#sv<f64, 6>,
                y1: &#sv<f64, #ny1_l>,
                x1: &#sv<f64, #nx1_l>,
                y: &mut #sv<f64, #ny_l>,
                x: &mut #sv<f64, #nx_l>,
            ) {
                for k in 0..3 {
                    y[k] = y0[k] + y1[k];
                }
                let e = #rt::attitude::small_rotation_compose(
                    &[y0[3], y0[4], y0[5], y0[6]],
                    &[y1[3], y1[4], y1[5]],
                );
                y.as_mut_slice()[3..7].copy_from_slice(&e);
                for k in 0..#n_l {
                    y[7 + k] = y1[6 + k];
                }
                x.copy_from(x1);
                for k in 0..6 {
                    x[k] += x0[k];
                }
            }
            fn split(
                &self,
                y: &#sv<f64, #ny_l>,
                x: &#sv<f64, #nx_l>,
                y0: &mut #sv<f64, 7>,
                x0: &mut #sv<f64, 6>,
                y1: &mut #sv<f64, #ny1_l>,
                x1: &mut #sv<f64, #nx1_l>,
            ) {
                for k in 0..7 {
                    y0[k] = y[k];
                }
                y1.fill(0.0);
                for k in 0..#n_l {
                    y1[6 + k] = y[7 + k];
                }
                x1.copy_from(x);
                for k in 0..6 {
                    x0[k] = x[k];
                    x1[k] = 0.0;
                }
            }
            fn validity(
                &self,
                _y0: &#sv<f64, 7>,
                x0: &#sv<f64, 6>,
                y1: &#sv<f64, #ny1_l>,
                x1: &#sv<f64, #nx1_l>,
            ) -> #rt::ValiditySample {
                let norm = |a: f64, b: f64, c: f64| (a * a + b * b + c * c).sqrt();
                let (deflection, slope) = INFO.deformation(&y1.as_slice()[6..]);
                #rt::ValiditySample {
                    omega0: norm(x0[3], x0[4], x0[5]),
                    omega1: norm(x1[3], x1[4], x1[5]),
                    rotation1: norm(y1[3], y1[4], y1[5]),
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
                #rt::scene::spatial_initial(initial, #n_l, q, p)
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
                let (y, x) = (#sv::<f64, #ny_l>::from_column_slice(y), #sv::<f64, #nx_l>::from_column_slice(x));
                kinetic_energy(&y, &x) + potential_energy(&y)
            }
            fn state_momentum(&self, y: &[f64], x: &[f64]) -> #rt::Momentum {
                let (y, x) = (#sv::<f64, #ny_l>::from_column_slice(y), #sv::<f64, #nx_l>::from_column_slice(x));
                #momentum_of_state
            }
            /// The rotation angle from the inertial axes, rad.
            fn attitude(&self, y: &[f64]) -> f64 {
                let v = (y[4] * y[4] + y[5] * y[5] + y[6] * y[6]).sqrt();
                2.0 * v.atan2(y[3].abs())
            }
            fn attitude_error(&self, ya: &[f64], yb: &[f64]) -> f64 {
                #rt::attitude::rotation_angle_between(&[ya[3], ya[4], ya[5], ya[6]], &[yb[3], yb[4], yb[5], yb[6]])
            }
            fn inertial_residuals(&self, _zero: [&[f64]; 3], _first: [&[f64]; 3], _u: &[f64]) -> Option<Vec<f64>> {
                None
            }
        }
    };
    module.item(quote! {
        #declared_items #full_aliases #rigid_alias #first_alias
        #full_impls #zero_impl #first_impl #body_impls
    });
    Ok(())
}
