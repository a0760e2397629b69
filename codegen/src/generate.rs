//! From a derived planar model to one generated Rust module: constants, then the quasi-coordinate
//! functions the runtime integrates, then the inertial-coordinate functions the paper's
//! equations (17)–(23) are checked against.

use crate::body::BodyIntegrals;
use crate::emit::{Arg, EmitError, FnSpec, FnStats, OpCount, Output, RustModule, Shape};
use crate::expr::{Arena, Id, Sym};
use crate::glue::Naming;
use crate::lagrange::{Form, PlanarModel};
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};
use std::collections::BTreeMap;

/// Generated source plus what it costs.
#[derive(Clone, Debug)]
pub struct GeneratedModule {
    pub code: String,
    /// Operation count per emitted function, in emission order.
    pub ops: Vec<(String, OpCount)>,
    pub total: OpCount,
    /// Per emitted function: operations after and before sharing, bytes in `code`.
    pub functions: Vec<FnStats>,
}

fn vec_arg(name: &str, syms: &[Sym]) -> Arg {
    Arg {
        name: name.into(),
        shape: Shape::Vector(syms.len()),
        syms: syms.iter().map(|&s| Some(s)).collect(),
    }
}

fn lit(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

pub use crate::spec::Orders;

struct Ctx<'m> {
    arena: &'m Arena,
    module: RustModule,
    u: Arg,
    orders: Orders,
}

impl Ctx<'_> {
    fn f(
        &mut self,
        name: &str,
        doc: &str,
        args: Vec<Arg>,
        outputs: Vec<Output>,
    ) -> Result<(), EmitError> {
        let spec = FnSpec {
            name: name.into(),
            doc: doc.into(),
            args,
            outputs,
        };
        self.module.function(self.arena, &spec)?;
        Ok(())
    }

    fn mat(name: &str, r: usize, c: usize, e: &[Id]) -> Output {
        Output {
            name: name.into(),
            shape: Shape::Matrix(r, c),
            entries: e.to_vec(),
        }
    }

    fn vecout(name: &str, e: &[Id]) -> Output {
        Output {
            name: name.into(),
            shape: Shape::Vector(e.len()),
            entries: e.to_vec(),
        }
    }

    fn scalar(e: Id) -> Output {
        Output {
            name: "value".into(),
            shape: Shape::Scalar,
            entries: vec![e],
        }
    }

    /// The full, zero-order and first-order functions of one form.
    fn form(&mut self, form: &Form, prefix: &str, what: &str) -> Result<(), EmitError> {
        let s = &form.syms;
        let nx = s.x.len();
        let nx0 = form.zero.syms.x.len();
        let (ny1, nx1) = (form.first.syms.y.len(), form.first.syms.x.len());
        let (y, x, z, f) = (
            vec_arg("y", &s.y),
            vec_arg("x", &s.x),
            &form.zero.syms,
            &form.first.syms,
        );
        let (y0, x0, xd0) = (
            vec_arg("y0", &z.y),
            vec_arg("x0", &z.x),
            vec_arg("xd0", &z.xd),
        );
        let (y1, x1) = (vec_arg("y1", &f.y), vec_arg("x1", &f.x));
        let u = self.u.clone();
        let p = |n: &str| format!("{prefix}{n}");
        if self.orders.full {
            self.f(
                &p("full_mass"),
                &format!("Full model ({what}): mass matrix `M(y) = ∂E/∂ẋ`, so that `M ẋ = f`."),
                vec![y.clone()],
                vec![Self::mat("m", nx, nx, &form.mass)],
            )?;
            self.f(
                &p("full_forcing"),
                &format!("Full model ({what}): `f(y, x, u) = −E(y, x, ẋ = 0, u)`: loads minus velocity terms."),
                vec![y.clone(), x.clone(), u.clone()],
                vec![Self::vecout("f", &form.forcing)],
            )?;
            self.f(
                &p("full_kinematics"),
                &format!("Full model ({what}): `ẏ = S(y) x`."),
                vec![y.clone(), x.clone()],
                vec![Self::vecout("ydot", &form.kinematics)],
            )?;
        }
        if self.orders.zero {
            self.f(
                &p("zero_mass"),
                &format!("Zero order ({what}, eq. 15 / S4): rigid mass matrix `M0`."),
                vec![y0.clone()],
                vec![Self::mat("m", nx0, nx0, &form.zero.mass)],
            )?;
            self.f(
                &p("zero_forcing"),
                &format!("Zero order ({what}): `f0(y0, x0, u)` with `M0 ẋ0 = f0`."),
                vec![y0.clone(), x0.clone(), u.clone()],
                vec![Self::vecout("f", &form.zero.forcing)],
            )?;
            self.f(
                &p("zero_kinematics"),
                &format!("Zero order ({what}): `ẏ0 = S(y0) x0`."),
                vec![y0.clone(), x0.clone()],
                vec![Self::vecout("ydot", &form.zero.kinematics)],
            )?;
            self.f(
                &p("zero_elastic_load"),
                &format!("Zero order ({what}): `d_q = Q0 − f_in`, the modal load of the rigid motion (theory (P4)."),
                vec![y0.clone(), x0.clone(), xd0.clone(), u.clone()],
                vec![Self::vecout("d", &form.zero.elastic_load)],
            )?;
        }
        if self.orders.first {
            let first_args = vec![y0.clone(), x0.clone(), xd0.clone(), u.clone()];
            self.f(
                &p("first_mass"),
                &format!("First order ({what}, eq. 16): `∂E1/∂ẋ1` at the zero-order motion."),
                vec![y0.clone()],
                vec![Self::mat("m", nx1, nx1, &form.first.mass)],
            )?;
            self.f(
                &p("first_damping"),
                &format!(
                    "First order ({what}): velocity (gyroscopic and Coriolis) matrix `∂E1/∂x1`."
                ),
                first_args.clone(),
                vec![Self::mat("d", nx1, nx1, &form.first.damping)],
            )?;
            self.f(
                &p("first_stiffness"),
                &format!(
                    "First order ({what}): stiffness `∂E1/∂y1`: elastic, centrifugal and load terms."
                ),
                first_args.clone(),
                vec![Self::mat("k", nx1, ny1, &form.first.stiffness)],
            )?;
            self.f(
                &p("first_forcing"),
                &format!(
                    "First order ({what}): forcing `d` (rigid rows zero; elastic rows `d_q`)."
                ),
                first_args,
                vec![Self::vecout("f", &form.first.forcing)],
            )?;
            if let Some(acc) = &form.first.accel {
                self.f(
                    &p("first_accel"),
                    &format!(
                        "First order ({what}): `ẋ1 = M̂0⁻¹ (d − D x1 − K y1)` with the constant `M̂0` \
                         factored when this file was generated (sparse terms, no run-time factorisation)."
                    ),
                    vec![y0.clone(), x0.clone(), xd0.clone(), u.clone(), y1.clone(), x1.clone()],
                    vec![Self::vecout("xdot1", acc)],
                )?;
            }
            self.f(
                &p("first_kinematics"),
                &format!("First order ({what}): `ẏ1`, the linearised kinematics (theory (P11)."),
                vec![y0, x0, y1, x1],
                vec![Self::vecout("ydot", &form.first.kinematics)],
            )?;
        }
        Ok(())
    }
}

/// `full_schur` (the expressions of the block elimination) and `full_accel`, the solve that
/// uses it: see [`crate::lagrange::SchurSolve`].
fn emit_schur(
    cx: &mut Ctx,
    model: &PlanarModel,
    sc: &crate::lagrange::SchurSolve,
) -> Result<(), EmitError> {
    let q = &model.quasi;
    let n = model.n_modes;
    let nq = model.nq();
    let (y, x) = (vec_arg("y", &q.syms.y), vec_arg("x", &q.syms.x));
    let u = cx.u.clone();
    cx.f(
        "full_schur",
        "Block elimination of `M(y) ẋ = f` (quasi-coordinates): the 3×3 Schur complement `s`, \
         its right side `g` and `h = M_qq⁻¹ f_e`, with `M_qq⁻¹` and the coupling folded in at \
         build time (see [`full_accel`]).",
        vec![y, x, u],
        vec![
            Ctx::mat("s", 3, 3, &sc.s),
            Ctx::vecout("g", &sc.g),
            Ctx::vecout("h", &sc.h),
        ],
    )?;
    let rows: Vec<Vec<f64>> = sc.c1.iter().map(|r| r.to_vec()).collect();
    cx.module.const_table(
        "SCHUR_C1",
        &rows,
        "`C1 = M_qq⁻¹ M_reᵀ` (n×3): the elastic accelerations are `h − C1 a` for the rigid ones `a`.",
    )?;
    let (n_l, nq_l) = (lit(n), lit(nq));
    // `ẋ_e = h − C1 a`, with the structural zeros of `C1` left out (all of it for a body
    // whose modes do not couple to the rigid motion through the mass matrix).
    let rigid = [quote!(a0), quote!(a1), quote!(a2)];
    let elastic: Vec<TokenStream> = sc
        .c1
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let (il, ol) = (lit(i), lit(3 + i));
            let terms: Vec<TokenStream> = (0..3)
                .filter(|&k| row[k] != 0.0)
                .map(|k| {
                    let (kl, ak) = (lit(k), &rigid[k]);
                    quote!(- SCHUR_C1[#il][#kl] * #ak)
                })
                .collect();
            quote!(xdot[#ol] = h[#il] #(#terms)*;)
        })
        .collect();
    cx.module.item(quote! {
        /// Full model (quasi-coordinates): `ẋ = M(y)⁻¹ f(y, x, u)` by block elimination. The
        /// elastic block `M_qq` and the rigid–elastic coupling are constant, so their inverse
        /// and products were computed when this file was generated and only a 3×3 Schur
        /// complement is factored per call: O(n) work instead of a dense (3+n)² solve.
        /// Returns `false` (and leaves `xdot` unspecified) if that complement is not positive
        /// definite.
        #[inline]
        pub fn full_accel(y: &SVector<f64, #nq_l>, x: &SVector<f64, #nq_l>, u: &[f64], xdot: &mut SVector<f64, #nq_l>) -> bool {
            let mut s = SMatrix::<f64, 3, 3>::zeros();
            let mut g = SVector::<f64, 3>::zeros();
            let mut h = SVector::<f64, #n_l>::zeros();
            full_schur(y, x, u, &mut s, &mut g, &mut h);
            // Cholesky of the 3×3 complement, unrolled (a generic factorisation costs more
            // than everything else here).
            let d0 = s[(0, 0)];
            if d0 <= 0.0 || d0.is_nan() {
                return false;
            }
            let l00 = d0.sqrt();
            let (l10, l20) = (s[(1, 0)] / l00, s[(2, 0)] / l00);
            let d1 = s[(1, 1)] - l10 * l10;
            if d1 <= 0.0 || d1.is_nan() {
                return false;
            }
            let l11 = d1.sqrt();
            let l21 = (s[(2, 1)] - l20 * l10) / l11;
            let d2 = s[(2, 2)] - l20 * l20 - l21 * l21;
            if d2 <= 0.0 || d2.is_nan() {
                return false;
            }
            let l22 = d2.sqrt();
            let z0 = g[0] / l00;
            let z1 = (g[1] - l10 * z0) / l11;
            let z2 = (g[2] - l20 * z0 - l21 * z1) / l22;
            let a2 = z2 / l22;
            let a1 = (z1 - l21 * a2) / l11;
            let a0 = (z0 - l10 * a1 - l20 * a2) / l00;
            xdot[0] = a0;
            xdot[1] = a1;
            xdot[2] = a2;
            #(#elastic)*
            // Non-finite values have the all-ones exponent; a branch-free OR vectorises.
            !xdot.iter().fold(false, |bad, v| bad | (v.to_bits() & 0x7ff0_0000_0000_0000 == 0x7ff0_0000_0000_0000))
        }
    });
    Ok(())
}

/// The full model's Jacobian blocks ([`crate::lagrange::FullJacobian`]): three functions, so
/// that each stays small enough to compile quickly and an implicit integrator calls only what
/// it needs.
fn emit_jacobian(
    cx: &mut Ctx,
    q: &Form,
    j: &crate::lagrange::FullJacobian,
) -> Result<(), EmitError> {
    let (ny, nx) = (q.syms.y.len(), q.syms.x.len());
    let (y, x, xd) = (
        vec_arg("y", &q.syms.y),
        vec_arg("x", &q.syms.x),
        vec_arg("xd", &q.syms.xd),
    );
    let u = cx.u.clone();
    cx.f(
        "full_jacobian_y",
        "Full model (quasi-coordinates): `∂E/∂y` of the residual `E = M(y) ẋ − f(y, x, u)` \
         (NX×NY), `∂M/∂y · ẋ` included; for implicit integrators.",
        vec![y.clone(), x.clone(), xd, u.clone()],
        vec![Ctx::mat("j", nx, ny, &j.residual_y)],
    )?;
    cx.f(
        "full_jacobian_x",
        "Full model (quasi-coordinates): `∂E/∂x = −∂f/∂x` (NX×NX); `∂E/∂ẋ` is [`full_mass`].",
        vec![y.clone(), x.clone(), u],
        vec![Ctx::mat("j", nx, nx, &j.residual_x)],
    )?;
    cx.f(
        "full_kinematics_jacobian",
        "Full model (quasi-coordinates): `∂(S(y) x)/∂y` (NY×NY); `∂(S x)/∂x = S(y)`.",
        vec![y, x],
        vec![Ctx::mat("j", ny, ny, &j.kinematics_y)],
    )?;
    Ok(())
}

/// What [`emit_energies`] writes: the energies, their ε expansion, the momenta and the fused
/// perturbation rates of a quasi-coordinate form.
struct Energetics<'a> {
    quasi: &'a Form,
    potential: Id,
    energies: &'a crate::lagrange::Energies,
    momentum: &'a [Id],
    momentum_1: &'a [Id],
    momentum_doc: &'a str,
    rates: Option<&'a [Id]>,
}

/// Energies, momenta and the fused perturbation right-hand side (quasi-coordinates).
fn emit_energies(cx: &mut Ctx, e: &Energetics) -> Result<(), EmitError> {
    let q = e.quasi;
    let (y, x) = (vec_arg("y", &q.syms.y), vec_arg("x", &q.syms.x));
    let (z, f) = (&q.zero.syms, &q.first.syms);
    let pert_args = vec![
        vec_arg("y0", &z.y),
        vec_arg("x0", &z.x),
        vec_arg("y1", &f.y),
        vec_arg("x1", &f.x),
    ];
    cx.f(
        "kinetic_energy",
        "Kinetic energy `T = ½ xᵀ M(q) x`, J.",
        vec![y.clone(), x.clone()],
        vec![Ctx::scalar(q.kinetic_energy)],
    )?;
    cx.f(
        "potential_energy",
        "Strain energy `V = ½ qᵀ K q`, J.",
        vec![y.clone()],
        vec![Ctx::scalar(e.potential)],
    )?;
    let first = cx.orders.first;
    for (k, label) in ["0", "1", "2"].iter().enumerate().filter(|_| first) {
        cx.f(
            &format!("kinetic_energy_{label}"),
            &format!(
                "`T{label}`: the ε^{label} part of `T(z0 + ε z1)` with `q0 = p0 = 0` (theory §4.2)."
            ),
            pert_args.clone(),
            vec![Ctx::scalar(e.energies.t[k])],
        )?;
        cx.f(
            &format!("potential_energy_{label}"),
            &format!("`V{label}`: the ε^{label} part of `V(z0 + ε z1)`."),
            pert_args.clone(),
            vec![Ctx::scalar(e.energies.v[k])],
        )?;
    }
    cx.f(
        "momentum",
        e.momentum_doc,
        vec![y.clone(), x],
        vec![Ctx::vecout("out", e.momentum)],
    )?;
    if first {
        cx.f(
            "momentum_1",
            "First-order part of [`momentum`] about the zero-order motion (theory (C2): for a free \
         body, invariants of the first-order system.",
            pert_args,
            vec![Ctx::vecout("out", e.momentum_1)],
        )?;
    }
    if let Some(rates) = e.rates.filter(|_| first) {
        let (z, f) = (&q.zero.syms, &q.first.syms);
        let (n0y, n0x, n1y) = (z.y.len(), z.x.len(), f.y.len());
        let (r0y, rest) = rates.split_at(n0y);
        let (r0x, rest) = rest.split_at(n0x);
        let (r1y, r1x) = rest.split_at(n1y);
        cx.f(
            "perturbation_rates",
            "The perturbation model's whole right-hand side (theory §4.10): `ẏ0`, `ẋ0 = M0⁻¹ f0` \
             and `ẏ1`, `ẋ1 = M̂0⁻¹ (d − D x1 − K y1)` at that `ẋ0`, both constant mass matrices \
             factored when this file was generated, in one function so that the two orders \
             share their subexpressions.",
            vec![
                vec_arg("y0", &z.y),
                vec_arg("x0", &z.x),
                vec_arg("y1", &f.y),
                vec_arg("x1", &f.x),
                cx.u.clone(),
            ],
            vec![
                Ctx::vecout("ydot0", r0y),
                Ctx::vecout("xdot0", r0x),
                Ctx::vecout("ydot1", r1y),
                Ctx::vecout("xdot1", r1x),
            ],
        )?;
    }
    Ok(())
}

/// The constant tables the equations name (full data, also for users of the model).
fn constants(m: &mut RustModule, body: &BodyIntegrals) -> Result<(), EmitError> {
    m.const_scalar("M_TOTAL", body.m, "Mass `m = ∫dm`, kg.")?;
    m.const_scalar(
        "S_O",
        body.s_o,
        "First moment `S_o = ∫X dm` about the origin, kg m.",
    )?;
    m.const_scalar(
        "I_O",
        body.i_o,
        "Moment of inertia `I_o = ∫X² dm` (+ hub) about the origin, kg m².",
    )?;
    m.const_array("PHI_BAR", &body.phi_bar, "`Φ̄ = ∫φ dm` (1×n).")?;
    m.const_array("PHI_TILDE", &body.phi_tilde, "`Φ̃ = ∫Xφ dm` (1×n).")?;
    m.const_table("M_QQ", &body.m_qq, "Modal mass `M = ∫φᵀφ dm` (n×n).")?;
    m.const_table("K", &body.k, "Stiffness `K` from the strain energy (n×n).")?;
    m.const_scalar(
        "TIP_X",
        body.tip.0,
        "Body-frame station X of the line's end, m.",
    )?;
    m.const_array(
        "PHI_TIP",
        &body.tip.1,
        "Mode values at the line's end: tip deflection = `PHI_TIP · q`.",
    )?;
    for lp in &body.loads {
        let up = lp.name.to_uppercase();
        let (what, x) = match &lp.kind {
            crate::body::LoadPointKind::Force { phi, x, .. } => {
                let doc = format!("Mode values at the point of load `{}`.", lp.name);
                m.const_array(&format!("PHI_AT_{up}"), phi, &doc)?;
                ("load", *x)
            }
            crate::body::LoadPointKind::Torque {
                at: Some((x, dphi)),
                ..
            } => {
                let doc = format!("Mode slopes at the point of couple `{}`.", lp.name);
                m.const_array(&format!("DPHI_AT_{up}"), dphi, &doc)?;
                ("couple", *x)
            }
            crate::body::LoadPointKind::Torque { at: None, .. } => continue,
        };
        let doc = format!("Body-frame station X of {what} `{}`, m.", lp.name);
        m.const_scalar(&format!("X_{up}"), x, &doc)?;
    }
    Ok(())
}

/// Emits the module of a derived planar body.
pub fn emit_planar(
    model: &PlanarModel,
    body: &BodyIntegrals,
    header: &[String],
    naming: &Naming,
    orders: Orders,
) -> Result<GeneratedModule, EmitError> {
    let mut module = RustModule::new(header);
    // The module is self-contained: its only names from outside come through the runtime.
    module.item(quote! {
        use ::quasiflex_runtime::nalgebra::{SMatrix, SVector};
    });
    let n = model.n_modes;
    let nq = model.nq();
    let nl = model.load_names.len();
    let name = &model.name;
    let load_names = &model.load_names;
    let (nl_l, n_l, nq_l) = (lit(nl), lit(n), lit(nq));
    module.item(quote! {
        /// The body's name as declared.
        pub const NAME: &str = #name;
        /// Number of elastic coordinates.
        pub const N_MODES: usize = #n_l;
        /// Number of generalised coordinates (3 rigid + elastic).
        pub const NQ: usize = #nq_l;
        /// Declared loads, in the order of the `u` slices.
        pub const LOAD_NAMES: [&str; #nl_l] = [#(#load_names),*];
    });
    constants(&mut module, body)?;
    // Bind each constant symbol to its table entry.
    let standard = ["M_TOTAL", "S_O", "I_O", "PHI_BAR", "PHI_TILDE", "M_QQ", "K"];
    let mut extra: BTreeMap<String, f64> = BTreeMap::new();
    for bc in &model.consts {
        let table = &bc.table;
        let is_load_table = table.starts_with("PHI_AT_") || table.starts_with("DPHI_AT_");
        let path: TokenStream = if standard.contains(&table.as_str()) || is_load_table {
            let t = format_ident!("{}", table);
            let idx: Vec<Literal> = bc.index.iter().map(|&i| lit(i)).collect();
            quote!(#t #([#idx])*)
        } else {
            let sname = model.arena.sym_name(bc.sym).to_string();
            extra.insert(sname.clone(), bc.value);
            let t = format_ident!("{}", sname);
            quote!(#t)
        };
        module.bind_const(bc.sym, path);
    }
    for (k, v) in &extra {
        module.const_scalar(k, *v, "A further inertia integral of the body.")?;
    }

    let u = Arg {
        name: "u".into(),
        shape: Shape::Slice(nl),
        syms: model.load_syms.iter().map(|&s| Some(s)).collect(),
    };
    let mut cx = Ctx {
        arena: &model.arena,
        module,
        u,
        orders,
    };
    cx.form(
        &model.quasi,
        "",
        "quasi-coordinates: y = (Rx, Ry, θ, q), x = (Vx, Vy, ω, p)",
    )?;
    // The inertial form: its full model is a second full model (`InertialOde`), its zero and
    // first orders the reference the check compares against (`inertial_residuals`, which needs
    // every order).
    cx.orders = Orders {
        zero: orders == Orders::ALL,
        first: orders == Orders::ALL,
        full: orders.full,
    };
    cx.form(
        &model.inertial,
        "inertial_",
        "inertial coordinates: y = (Rx, Ry, θ, q), x = (Ṙx, Ṙy, θ̇, q̇)",
    )?;
    cx.orders = orders;

    if orders.full {
        if let Some(sc) = &model.schur {
            emit_schur(&mut cx, model, sc)?;
        }
        emit_jacobian(&mut cx, &model.quasi, &model.full_jacobian)?;
    }

    emit_energies(
        &mut cx,
        &Energetics {
            quasi: &model.quasi,
            potential: model.potential,
            energies: &model.energies,
            momentum: &model.momentum,
            momentum_1: &model.momentum_1,
            momentum_doc: "Inertial linear momentum (X, Y), N s, and angular momentum about O (z), N m s.",
            rates: model.perturbation_rates.as_deref(),
        },
    )?;
    let mut module = cx.module;
    crate::glue::emit_planar_glue(&mut module, naming, body, nl, model.schur.is_some(), orders)?;
    let code = module.render()?;
    Ok(GeneratedModule {
        code,
        ops: module.op_counts().to_vec(),
        total: module.total_ops(),
        functions: module.function_stats(),
    })
}

/// The derived equations as readable text (what `quasiflex expand` prints before the code).
pub fn describe_planar(model: &PlanarModel, body: &BodyIntegrals) -> String {
    use std::fmt::Write as _;
    let a = &model.arena;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "body {}: {} elastic modes, loads [{}]",
        model.name,
        model.n_modes,
        model.load_names.join(", ")
    );
    let _ = writeln!(
        s,
        "  m = {:?}, S_o = {:?}, I_o = {:?}",
        body.m, body.s_o, body.i_o
    );
    let _ = writeln!(
        s,
        "  PHI_BAR = {:?}\n  PHI_TILDE = {:?}",
        body.phi_bar, body.phi_tilde
    );
    let _ = writeln!(
        s,
        "  constants named in the equations: {}",
        model.consts.len()
    );
    let _ = writeln!(
        s,
        "\nenergies (quasi-coordinates):\n  T = {}\n  V = {}",
        a.display(model.quasi.kinetic_energy),
        a.display(model.potential)
    );
    for (k, (t, v)) in model.energies.t.iter().zip(&model.energies.v).enumerate() {
        let _ = writeln!(s, "  T{k} = {}\n  V{k} = {}", a.display(*t), a.display(*v));
    }
    for (form, title) in [
        (&model.quasi, "quasi-coordinates (Vx, Vy, omega, p)"),
        (&model.inertial, "inertial coordinates (Rx, Ry, theta, q)"),
    ] {
        let _ = writeln!(s, "\n== {title} ==");
        let _ = writeln!(s, "full equations E = 0:");
        for (k, r) in form.residual.iter().enumerate() {
            let _ = writeln!(s, "  E[{k}] = {}", a.display(*r));
        }
        let _ = writeln!(s, "zero order (rigid rows at q = p = 0):  M0 xd0 = f0");
        for (k, f) in form.zero.forcing.iter().enumerate() {
            let row: Vec<String> = (0..3)
                .map(|c| a.display(form.zero.mass[k * 3 + c]))
                .collect();
            let _ = writeln!(
                s,
                "  M0[{k}] = [{}]   f0[{k}] = {}",
                row.join(", "),
                a.display(*f)
            );
        }
        let _ = writeln!(s, "elastic load of the rigid motion d = Q0 - f_in:");
        for (k, d) in form.zero.elastic_load.iter().enumerate() {
            let _ = writeln!(s, "  d[{k}] = {}", a.display(*d));
        }
        let _ = writeln!(s, "first order E1 = DE(z0)[z1] = d:");
        for (k, r) in form.first.residual.iter().enumerate() {
            let _ = writeln!(s, "  E1[{k}] = {}", a.display(*r));
        }
    }
    s
}

/// Emits the module of a derived spatial body: each body constant a named `const`, the
/// quasi-coordinate functions (full, zero and first order), the Jacobian, energies and momenta,
/// then the glue.
pub fn emit_spatial(
    model: &crate::lagrange::SpatialModel,
    body: &crate::body::SpatialIntegrals,
    header: &[String],
    naming: &Naming,
    orders: Orders,
) -> Result<GeneratedModule, EmitError> {
    let mut module = RustModule::new(header);
    module.item(quote! {
        use ::quasiflex_runtime::nalgebra::{SMatrix, SVector};
    });
    let n = model.n_modes;
    let nl = model.load_names.len();
    let name = &model.name;
    let load_names = &model.load_names;
    let (nl_l, n_l) = (lit(nl), lit(n));
    module.item(quote! {
        /// The body's name as declared.
        pub const NAME: &str = #name;
        /// Number of elastic coordinates.
        pub const N_MODES: usize = #n_l;
        /// Declared loads, in the order of the `u` slices.
        pub const LOAD_NAMES: [&str; #nl_l] = [#(#load_names),*];
    });
    for bc in &model.consts {
        let sname = model.arena.sym_name(bc.sym).to_string();
        let doc = match bc.table.as_str() {
            "M_TOTAL" => "Mass `m = ∫dm`, kg.".to_string(),
            "S_O" => "First moment `∫ s dm` about the origin (component), kg m.".to_string(),
            "SS_O" => "Second moment `∫ s_i s_j dm` (hub's tensor included), kg m².".to_string(),
            "PHI_BAR" => "`∫ φ_k dm`.".to_string(),
            "PHI_S" => "`∫ s_c φ_k dm`.".to_string(),
            "M_PP" => "`∫ φ_k φ_l dm` (before the directions' dot product).".to_string(),
            "K" => "Stiffness entry from the strain energy.".to_string(),
            t if t.starts_with("JP_") => {
                "An integral over the sections' polar mass moment `dJ_p`.".to_string()
            }
            t if t.starts_with("PHI_AT_") => "A mode value at a load's point.".to_string(),
            _ => "A further inertia integral of the body.".to_string(),
        };
        module.const_scalar(&sname, bc.value, &doc)?;
        let t = format_ident!("{}", sname);
        module.bind_const(bc.sym, quote!(#t));
    }
    let u = Arg {
        name: "u".into(),
        shape: Shape::Slice(nl),
        syms: model.load_syms.iter().map(|&s| Some(s)).collect(),
    };
    let mut cx = Ctx {
        arena: &model.arena,
        module,
        u,
        orders,
    };
    cx.form(
        &model.quasi,
        "",
        "quasi-coordinates: y = (R, e, q), x = (V, ω, p)",
    )?;
    if orders.full {
        emit_jacobian(&mut cx, &model.quasi, &model.full_jacobian)?;
    }
    emit_energies(
        &mut cx,
        &Energetics {
            quasi: &model.quasi,
            potential: model.potential,
            energies: &model.energies,
            momentum: &model.momentum,
            momentum_1: &model.momentum_1,
            momentum_doc: "Inertial linear momentum `P_I` (3), N s, then the angular momentum about \
                           the inertial origin `H_O = R × P_I + C H_b` (3), N m s.",
            rates: model.perturbation_rates.as_deref(),
        },
    )?;
    let mut module = cx.module;
    crate::glue::emit_spatial_glue(
        &mut module,
        naming,
        body,
        nl,
        model.quasi.first.accel.is_some(),
        model.perturbation_rates.is_some(),
        orders,
    )?;
    let code = module.render()?;
    Ok(GeneratedModule {
        code,
        ops: module.op_counts().to_vec(),
        total: module.total_ops(),
        functions: module.function_stats(),
    })
}
