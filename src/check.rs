//! `quasiflex check [BODY]`: the three witnesses of the paper's planar example side by side.
//!
//! At random states it evaluates the generated equations (the generator's symbolic result
//! and, for shipped bodies, the compiled functions), the hand-derived equations of theory §5
//! and the equations as printed in the paper, and reports per equation (17)–(23): generated
//! versus hand (agree or differ, largest difference relative to the size of the terms), and
//! printed versus derived, naming each printed term that is missing, extra or of the wrong
//! sign. It fails (non-zero exit) only if generated and hand-derived disagree. A spatial body
//! is refused: its witness is the 3-D d'Alembert sum of `bodies/tests/spatial_full.rs`.

use anyhow::{Context, bail};
use quasiflex_codegen::body::{BodyIntegrals, LoadPointKind};
use quasiflex_codegen::lagrange::PlanarModel;
use quasiflex_codegen::pipeline::{self, Source};
use quasiflex_codegen::spec::ForceDir;
use quasiflex_runtime::{Body, Registry};
use quasiflex_witnesses::printed::{TermDiff, compare};
use quasiflex_witnesses::witness::{self, ForceDirection, PointLoad, Rng, Sample, planar_loads};
use quasiflex_witnesses::{PlanarBeamData, Term};
use std::collections::BTreeSet;
use std::path::Path;

/// Relative agreement required between generated and hand-derived equations.
const AGREE: f64 = 1e-12;

pub fn run(registry: &Registry, path: &Path, states: usize) -> anyhow::Result<()> {
    let source = Source::read(path).with_context(|| format!("reading {}", path.display()))?;
    // The witnesses are the planar equations (17)–(23); a spatial body's witness is the 3-D
    // d'Alembert sum, run by a test rather than by this command.
    if let quasiflex_codegen::spec::Declared::Spatial(spec) = source.parse_declared()? {
        bail!(
            "{}: `{}` is spatial, and `check` compares the planar equations (17)–(23) only; the \
             spatial full model is checked against the 3-D d'Alembert witness by `cargo test \
             --release -p quasiflex-bodies --test spatial_full`",
            path.display(),
            spec.name
        );
    }
    let derived = pipeline::derive(source, None)?;
    let compiled = compiled_body(registry, path, derived.integrals());
    let report = check(derived.integrals(), &derived.model, states, compiled);
    print!("{}", report.text);
    if !report.generated_agrees {
        bail!("generated and hand-derived equations differ (see above)");
    }
    Ok(())
}

/// The registry's compiled body generated from this file, if it is the same declaration (its
/// mode values at the tip and its loads agree bit for bit with the ones just integrated).
fn compiled_body(
    registry: &Registry,
    path: &Path,
    integrals: &BodyIntegrals,
) -> Option<&'static dyn Body> {
    let body = registry.by_source(&quasiflex_codegen::module_name(path))?;
    let info = body.info();
    let same = info.tip_modes == integrals.tip.1.as_slice()
        && info
            .loads
            .iter()
            .copied()
            .eq(integrals.loads.iter().map(|l| l.name.as_str()));
    same.then_some(body)
}

/// The declared loads in the form the hand derivation takes.
pub fn point_loads(body: &BodyIntegrals) -> Vec<PointLoad> {
    body.loads
        .iter()
        .map(|lp| match &lp.kind {
            LoadPointKind::Torque { at, .. } => PointLoad::Torque {
                dphi: at.as_ref().map(|(_, d)| d.clone()).unwrap_or_default(),
            },
            LoadPointKind::Force { dir, x, phi, .. } => PointLoad::Force {
                dir: match dir {
                    ForceDir::InertialX => ForceDirection::InertialX,
                    ForceDir::InertialY => ForceDirection::InertialY,
                    ForceDir::BodyX => ForceDirection::BodyX,
                    ForceDir::BodyY => ForceDirection::BodyY,
                    // The planar integrals refuse forces out of the plane.
                    ForceDir::BodyZ | ForceDir::InertialZ => {
                        unreachable!("an out-of-plane force on a planar body")
                    }
                },
                x: *x,
                phi: phi.clone(),
            },
        })
        .collect()
}

/// The hand derivation's view of the body integrals (theory (S1).
pub fn data_of(b: &BodyIntegrals) -> PlanarBeamData {
    PlanarBeamData {
        m: b.m,
        s_o: b.s_o,
        i_o: b.i_o,
        phi_bar: b.phi_bar.clone(),
        phi_tilde: b.phi_tilde.clone(),
        m_qq: b.m_qq.clone(),
        k: b.k.clone(),
    }
}

/// Residual rows (17)–(19) then (20)–(23) from the generator's symbolic result (inertial
/// coordinates), at a sample.
pub fn symbolic_rows(model: &PlanarModel, s: &Sample) -> Vec<f64> {
    let a = &model.arena;
    let form = &model.inertial;
    let (zs, fs) = (&form.zero.syms, &form.first.syms);
    let mut env = vec![0.0; a.n_syms()];
    for c in &model.consts {
        env[c.sym.index()] = c.value;
    }
    for (k, &u) in s.u.iter().enumerate() {
        env[model.load_syms[k].index()] = u;
    }
    let (y0, yd0, ydd0) = s.zero_inertial();
    for k in 0..3 {
        env[zs.y[k].index()] = y0[k];
        env[zs.x[k].index()] = yd0[k];
        env[zs.xd[k].index()] = ydd0[k];
    }
    let (y1, yd1, ydd1) = s.first_inertial();
    for k in 0..model.nq() {
        env[fs.y[k].index()] = y1[k];
        env[fs.x[k].index()] = yd1[k];
        env[fs.xd[k].index()] = ydd1[k];
    }
    // Every symbol is bound above, so evaluation cannot fail; an empty result would show as
    // a disagreement rather than a panic.
    let ev = |ids: &[quasiflex_codegen::expr::Id]| a.eval_many(ids, &env).unwrap_or_default();
    let (zm, zf) = (ev(&form.zero.mass), ev(&form.zero.forcing));
    let (res, force) = (ev(&form.first.residual), ev(&form.first.forcing));
    let mut out = Vec::with_capacity(3 + model.nq());
    for r in 0..3 {
        out.push(
            (0..3)
                .map(|c| zm.get(r * 3 + c).copied().unwrap_or(f64::NAN) * ydd0[c])
                .sum::<f64>()
                - zf.get(r).copied().unwrap_or(f64::NAN),
        );
    }
    for r in 0..model.nq() {
        out.push(
            res.get(r).copied().unwrap_or(f64::NAN) - force.get(r).copied().unwrap_or(f64::NAN),
        );
    }
    out
}

/// The same rows from the compiled generated functions of a registry body.
fn compiled_rows(body: &dyn Body, s: &Sample) -> Option<Vec<f64>> {
    let (y0, yd0, ydd0) = s.zero_inertial();
    let (y1, yd1, ydd1) = s.first_inertial();
    body.inertial_residuals([&y0, &yd0, &ydd0], [&y1, &yd1, &ydd1], &s.u)
}

/// What `check` found.
pub struct Report {
    pub text: String,
    pub generated_agrees: bool,
}

/// Per equation: worst generated-vs-hand differences and the printed slips seen.
#[derive(Default)]
struct EqStats {
    symbolic: f64,
    compiled: Option<f64>,
    slips: BTreeSet<(String, String)>,
}

fn rel(got: f64, terms: &[Term]) -> f64 {
    let want: f64 = terms.iter().map(|t| t.value).sum();
    let d = (got - want).abs() / witness::magnitude(terms).max(f64::MIN_POSITIVE);
    if d.is_nan() { f64::INFINITY } else { d }
}

/// Runs the comparison at `states` random states.
pub fn check(
    body: &BodyIntegrals,
    model: &PlanarModel,
    states: usize,
    compiled: Option<&dyn Body>,
) -> Report {
    let n = body.n_modes;
    let data = data_of(body);
    let loads = point_loads(body);
    let mut rng = Rng(0x5151_cafe_f00d_0001);
    let mut eqs: Vec<EqStats> = (0..7).map(|_| EqStats::default()).collect();
    let eq_of = |row: usize| if row < 3 { row } else { (row - 3).min(3) + 3 };
    for _ in 0..states {
        let s = Sample::random(&mut rng, n, loads.len());
        let l = planar_loads(&loads, s.z.theta, s.f.theta, &s.u, n);
        let hand = witness::hand_rows(&data, &s, &l);
        let printed = witness::printed_rows(&data, &s, &l);
        let hand_all: Vec<&Vec<Term>> = hand.zero.iter().chain(hand.first.iter()).collect();
        let printed_all: Vec<&Vec<Term>> =
            printed.zero.iter().chain(printed.first.iter()).collect();
        let sym = symbolic_rows(model, &s);
        let comp = compiled.and_then(|b| compiled_rows(b, &s));
        for (row, terms) in hand_all.iter().enumerate() {
            let e = &mut eqs[eq_of(row)];
            e.symbolic = e.symbolic.max(rel(sym[row], terms));
            if let Some(c) = &comp {
                let v = rel(c[row], terms);
                e.compiled = Some(e.compiled.map_or(v, |w: f64| w.max(v)));
            }
            // A slip on a term that is zero for this body (mean axes, no such load) is
            // invisible: report only differences of a visible size.
            let visible = 1e-9 * witness::magnitude(terms).max(1.0);
            for d in compare(terms, printed_all[row], 1e-9) {
                let size = match &d {
                    TermDiff::Missing { hand_value, .. } => hand_value.abs(),
                    TermDiff::Extra { printed_value, .. } => printed_value.abs(),
                    TermDiff::WrongSign { hand, .. } | TermDiff::WrongValue { hand, .. } => {
                        hand.abs()
                    }
                };
                if size > visible {
                    let (kind, key) = d.kind_key();
                    e.slips.insert((kind.to_string(), key.to_string()));
                }
            }
        }
    }
    let mut text = String::new();
    let mut agrees = true;
    text.push_str(&format!(
        "quasiflex check: body `{}` ({} modes, loads: {}), {} random states\n",
        body.name,
        n,
        if model.load_names.is_empty() {
            "none".into()
        } else {
            model.load_names.join(", ")
        },
        states
    ));
    text.push_str("generated = the generator's derived equations (symbolic) and the compiled generated code;\n");
    text.push_str("hand = theory §5.4 written by hand; printed = the paper as printed. Differences are relative\n");
    text.push_str("to the sum of the magnitudes of the equation's terms.\n\n");
    text.push_str(&format!(
        "{:<6}{:<42}{}\n",
        "eq.", "generated vs hand: symbolic / compiled", "printed vs derived"
    ));
    for (k, e) in eqs.iter().enumerate() {
        let ok = e.symbolic <= AGREE && e.compiled.is_none_or(|c| c <= AGREE);
        agrees &= ok;
        let comp = e.compiled.map_or("-".to_string(), |c| format!("{c:.1e}"));
        let verdict = if ok { "agree" } else { "DIFFER" };
        let left = format!("{verdict:<7}{:.1e} / {comp}", e.symbolic);
        let slips: Vec<String> = if e.slips.is_empty() {
            vec!["agrees".to_string()]
        } else {
            e.slips
                .iter()
                .map(|(kind, key)| {
                    let what = match kind.as_str() {
                        "Missing" => "missing",
                        "Extra" => "extra",
                        "WrongSign" => "wrong sign",
                        _ => "wrong factor",
                    };
                    format!("{what}: {key}")
                })
                .collect()
        };
        for (i, slip) in slips.iter().enumerate() {
            let label = if i == 0 {
                format!("({})", 17 + k)
            } else {
                String::new()
            };
            let l = if i == 0 { left.as_str() } else { "" };
            text.push_str(&format!("{label:<6}{l:<42}{slip}\n"));
        }
    }
    Report {
        text,
        generated_agrees: agrees,
    }
}
