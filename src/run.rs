//! `quasiflex run SCENE.toml`: integrate a scene and write its CSV.
//!
//! The scene names a body of the registry (`quasiflex_bodies::models::lookup`), the model
//! (`rigid`, `perturbation`, `full`) and the integrator. Every model's output is written in the
//! full model's coordinates (the perturbation solution reconstructed as `z0 + z1`, THEORY P12;
//! the rigid one with `q = p = 0`), so energy and momentum are always the exact functions of the
//! full model (THEORY 7.3). The CSV is written only after the run succeeded, through a
//! temporary file and a rename, so a failed run never leaves a half-written file.
use anyhow::{Context, anyhow};
use nalgebra::SVector;
use quasiflex_bodies::models::{self, BodyKind, BodyVisitor, PlanarBody};
use quasiflex_runtime::split::SplitTrapezoid;
use quasiflex_runtime::{
    ConservationMonitor, FullOde, IntegratorSpec, LoadSet, ModelKind, OdeSystem, PerturbationOde,
    RigidOde, Scene, Stats, ValidityMonitor,
};
use std::fs;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct RunArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Where to write the CSV (default: the scene's name with `.csv` beside it).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also draw charts (attitude, tip, modes, drift, deformed shapes) as SVG and PNG into DIR.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

/// Reads and parses a scene file and finds its body in the registry.
pub fn load_scene(file: &Path) -> anyhow::Result<(Scene, BodyKind, String)> {
    let path = file.display().to_string();
    let text = fs::read_to_string(file).with_context(|| format!("reading scene {path}"))?;
    let scene = Scene::from_toml_str(&text, &path)?;
    let kind = models::lookup(&scene.body).ok_or_else(|| {
        anyhow!(
            "{path}: `body`: unknown body `{}`; the shipped bodies are: {}",
            scene.body,
            models::BODY_NAMES.join(", ")
        )
    })?;
    Ok((scene, kind, path))
}

pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let (scene, kind, path) = load_scene(&args.scene)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.scene.with_extension("csv"));
    let start = Instant::now();
    let mut rec = Recorder::default();
    let sim = simulate(
        &scene,
        &path,
        kind,
        scene.model,
        Scheme::Spec(scene.integrator),
        &mut rec,
    )?;
    let wall = start.elapsed();
    let result = rec.finish()?;
    write_atomic(&out, &result.csv).with_context(|| format!("writing {}", out.display()))?;
    if let Some(dir) = &args.plot {
        let written = crate::plots::write_run_plots(&scene, kind, &rec, dir)?;
        eprintln!("charts: {} files in {}", written, dir.display());
    }
    for w in &sim.warnings {
        eprintln!("warning: {w}");
    }
    println!(
        "{} {:?}: t = {} s, {}, max|tip| = {:.3e} m, max drift E/P/H = {:.1e}/{:.1e}/{:.1e}, \
         steps = {} ({} rejected), rhs = {}, wall = {:.1} ms -> {}",
        scene.body,
        scene.model,
        sim.t_end,
        result.final_state,
        result.max_tip,
        result.max_drift[0],
        result.max_drift[1],
        result.max_drift[2],
        sim.stats.steps,
        sim.stats.rejected,
        sim.stats.rhs_evals,
        wall.as_secs_f64() * 1e3,
        out.display()
    );
    Ok(())
}

/// How a scene is integrated: its own integrator spec, or the split scheme of the
/// perturbation model (RK4 zero order + trapezoidal first order, `runtime::split`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scheme {
    /// RK4 or Dormand–Prince, as in a scene file.
    Spec(IntegratorSpec),
    /// `SplitTrapezoid { h }` (perturbation model only).
    Split {
        /// Step, s.
        h: f64,
    },
}

/// Receives the motion at each output time, always in the full model's coordinates.
pub trait Sink {
    /// Called once per output time with the body and its state `(y, x)`.
    fn record<const NQ: usize, B: PlanarBody<NQ>>(
        &mut self,
        body: &B,
        t: f64,
        y: &SVector<f64, NQ>,
        x: &SVector<f64, NQ>,
    ) -> anyhow::Result<()>;
}

/// What a successful integration reports besides the recorded states.
pub struct Simulation {
    pub t_end: f64,
    pub stats: Stats,
    pub warnings: Vec<String>,
}

/// Integrates `scene` on the body `kind` with `model` and `scheme` (overriding the scene's
/// own), handing every output state to `sink`.
pub fn simulate<S: Sink>(
    scene: &Scene,
    path: &str,
    kind: BodyKind,
    model: ModelKind,
    scheme: Scheme,
    sink: &mut S,
) -> anyhow::Result<Simulation> {
    kind.visit(Runner {
        scene,
        path,
        model,
        scheme,
        sink,
    })
}

/// What a successful run produced.
struct RunResult {
    csv: Vec<u8>,
    final_state: String,
    max_tip: f64,
    max_drift: [f64; 3],
}

struct Runner<'a, S> {
    scene: &'a Scene,
    path: &'a str,
    model: ModelKind,
    scheme: Scheme,
    sink: &'a mut S,
}

impl<S: Sink> BodyVisitor for Runner<'_, S> {
    type Output = anyhow::Result<Simulation>;

    fn visit<const NQ: usize, const NF: usize, const NP: usize, B: PlanarBody<NQ>>(
        self,
        body: B,
    ) -> Self::Output {
        let (scene, path, sink) = (self.scene, self.path, self.sink);
        scene.validate(path, B::N_MODES, B::LOAD_NAMES)?;
        let loads = scene.load_set(B::LOAD_NAMES);
        let n_loads = Some(B::LOAD_NAMES.len());
        let (y, x) = initial_state::<NQ>(scene, B::N_MODES);
        let t_out = scene.output_times();
        let mut warnings = Vec::new();
        let spec = match (self.model, self.scheme) {
            (_, Scheme::Spec(spec)) => Some(spec),
            (ModelKind::Perturbation, Scheme::Split { .. }) => None,
            (m, Scheme::Split { .. }) => {
                anyhow::bail!(
                    "{path}: the split scheme applies to the perturbation model only, not {m:?}"
                )
            }
        };

        let outcome = match self.model {
            ModelKind::Full => {
                let mut ode = FullOde::<B, LoadSet, NQ, NQ, NF>::new(body, loads, n_loads)?;
                let z0 = FullOde::<B, LoadSet, NQ, NQ, NF>::state(&y, &x);
                let spec = spec.expect("checked above");
                integrate(&spec, &mut ode, z0, &t_out, |t, z| {
                    let (y, x) = FullOde::<B, LoadSet, NQ, NQ, NF>::parts(z);
                    sink.record(&body, t, &y, &x)
                })
                .map(|o| (o.t, o.stats))
            }
            ModelKind::Rigid => {
                if y.iter().skip(3).chain(x.iter().skip(3)).any(|v| *v != 0.0) {
                    warnings.push(format!(
                        "{path}: the rigid model ignores `initial.q` and `initial.p`"
                    ));
                }
                let mut ode = RigidOde::<B, LoadSet, 3, 3, 6>::new(body, loads, n_loads)?;
                let z0 = RigidOde::<B, LoadSet, 3, 3, 6>::state(
                    &y.fixed_rows::<3>(0).into_owned(),
                    &x.fixed_rows::<3>(0).into_owned(),
                );
                let spec = spec.expect("checked above");
                integrate(&spec, &mut ode, z0, &t_out, |t, z| {
                    let (y0, x0) = RigidOde::<B, LoadSet, 3, 3, 6>::parts(z);
                    let mut y = SVector::<f64, NQ>::zeros();
                    let mut x = SVector::<f64, NQ>::zeros();
                    y.fixed_rows_mut::<3>(0).copy_from(&y0);
                    x.fixed_rows_mut::<3>(0).copy_from(&x0);
                    sink.record(&body, t, &y, &x)
                })
                .map(|o| (o.t, o.stats))
            }
            ModelKind::Perturbation => {
                type P<B, const NQ: usize, const NP: usize> =
                    PerturbationOde<B, B, LoadSet, 3, 3, NQ, NQ, NP>;
                let mut ode = P::<B, NQ, NP>::new(body, body, loads, n_loads)?;
                let (mut y0, mut x0) = (SVector::zeros(), SVector::zeros());
                let (mut y1, mut x1) = (SVector::zeros(), SVector::zeros());
                body.split(&y, &x, &mut y0, &mut x0, &mut y1, &mut x1);
                let z0 = P::<B, NQ, NP>::state(&y0, &x0, &y1, &x1);
                let mut validity = ValidityMonitor::new(scene.validity);
                let record = |t: f64, z: &SVector<f64, NP>| {
                    let (y0, x0, y1, x1) = P::<B, NQ, NP>::parts(z);
                    validity.observe(t, &body.validity(&y0, &x0, &y1, &x1));
                    let (mut y, mut x) = (SVector::zeros(), SVector::zeros());
                    body.reconstruct(&y0, &x0, &y1, &x1, &mut y, &mut x);
                    sink.record(&body, t, &y, &x)
                };
                let r = match (spec, self.scheme) {
                    (Some(spec), _) => integrate(&spec, &mut ode, z0, &t_out, record),
                    (None, Scheme::Split { h }) => {
                        let mut record = record;
                        let mut failure = None;
                        ode.integrate_split::<NF, _>(
                            SplitTrapezoid { h },
                            0.0,
                            z0,
                            &t_out,
                            |t, z| match record(t, z) {
                                Ok(()) => ControlFlow::Continue(()),
                                Err(e) => {
                                    failure = Some(e);
                                    ControlFlow::Break(())
                                }
                            },
                        )
                        .map_err(anyhow::Error::from)
                        .and_then(|o| failure.map_or(Ok(o), Err))
                    }
                    (None, Scheme::Spec(_)) => unreachable!("spec is Some for Scheme::Spec"),
                };
                warnings.extend(validity.violations().iter().map(|v| v.to_string()));
                r.map(|o| (o.t, o.stats))
            }
        }
        .map_err(|e| anyhow!("{path}: integration failed: {e}"))?;

        Ok(Simulation {
            t_end: outcome.0,
            stats: outcome.1,
            warnings,
        })
    }
}

/// The scene's initial state as full-model coordinates and quasi-velocities.
fn initial_state<const NQ: usize>(
    scene: &Scene,
    n_modes: usize,
) -> (SVector<f64, NQ>, SVector<f64, NQ>) {
    let i = &scene.initial;
    let (q, p) = (scene.initial_q(n_modes), scene.initial_p(n_modes));
    let mut y = SVector::<f64, NQ>::zeros();
    let mut x = SVector::<f64, NQ>::zeros();
    y[0] = i.r[0];
    y[1] = i.r[1];
    y[2] = i.theta;
    x[0] = i.v[0];
    x[1] = i.v[1];
    x[2] = i.omega;
    for k in 0..n_modes {
        y[3 + k] = q[k];
        x[3 + k] = p[k];
    }
    (y, x)
}

fn integrate<const N: usize, S: OdeSystem<N>>(
    integrator: &impl quasiflex_runtime::Integrator,
    ode: &mut S,
    z0: SVector<f64, N>,
    t_out: &[f64],
    mut record: impl FnMut(f64, &SVector<f64, N>) -> anyhow::Result<()>,
) -> anyhow::Result<quasiflex_runtime::Outcome<N>> {
    let mut failure = None;
    let outcome = integrator.integrate(ode, 0.0, z0, t_out, |t, z| match record(t, z) {
        Ok(()) => ControlFlow::Continue(()),
        Err(e) => {
            failure = Some(e);
            ControlFlow::Break(())
        }
    })?;
    match failure {
        Some(e) => Err(e),
        None => Ok(outcome),
    }
}

/// Keeps every output row (full-model coordinates, tip, energy, drifts) for the CSV and the
/// charts of `--plot`.
#[derive(Default)]
pub struct Recorder {
    /// Column names: `t`, `y…`, `x…`, tip, energy and the three drifts.
    pub header: Vec<String>,
    /// One row per output time, in `header` order.
    pub rows: Vec<Vec<f64>>,
    /// Number of elastic coordinates of the recorded body.
    pub n_modes: usize,
    /// `PHI_TIP` of the recorded body (tip deflection per unit modal coordinate).
    pub phi_tip: Vec<f64>,
    monitor: Option<ConservationMonitor>,
    max_tip: f64,
}

impl Sink for Recorder {
    fn record<const NQ: usize, B: PlanarBody<NQ>>(
        &mut self,
        body: &B,
        t: f64,
        y: &SVector<f64, NQ>,
        x: &SVector<f64, NQ>,
    ) -> anyhow::Result<()> {
        if self.header.is_empty() {
            let n = B::N_MODES;
            let mut header: Vec<String> = ["t", "Rx", "Ry", "theta"].map(String::from).to_vec();
            header.extend((0..n).map(|k| format!("q_{k}")));
            header.extend(["Vx", "Vy", "omega"].map(String::from));
            header.extend((0..n).map(|k| format!("p_{k}")));
            header.extend(
                [
                    "tip_deflection",
                    "energy",
                    "energy_drift",
                    "linear_momentum_drift",
                    "angular_momentum_drift",
                ]
                .map(String::from),
            );
            self.header = header;
            self.n_modes = n;
            self.phi_tip = (0..n)
                .map(|k| {
                    let mut unit = SVector::<f64, NQ>::zeros();
                    unit[3 + k] = 1.0;
                    B::tip_deflection(&unit)
                })
                .collect();
        }
        let e = body.energy(y, x);
        let p = body.momentum(y, x);
        let monitor = self
            .monitor
            .get_or_insert_with(|| ConservationMonitor::new(e, p));
        let drift = monitor.observe(t, e, &p);
        let tip = B::tip_deflection(y);
        self.max_tip = self.max_tip.max(tip.abs());
        let row = std::iter::once(t)
            .chain(y.iter().copied())
            .chain(x.iter().copied())
            .chain([tip, e, drift.energy, drift.linear, drift.angular])
            .collect();
        self.rows.push(row);
        Ok(())
    }
}

impl Recorder {
    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// `(t, value)` of one column over the run.
    pub fn series(&self, name: &str) -> Vec<(f64, f64)> {
        match self.column(name) {
            Some(c) => self.rows.iter().map(|r| (r[0], r[c])).collect(),
            None => Vec::new(),
        }
    }

    fn finish(&self) -> anyhow::Result<RunResult> {
        let last = self
            .rows
            .last()
            .ok_or_else(|| anyhow!("no output was produced"))?;
        let mut csv = csv::Writer::from_writer(Vec::new());
        csv.write_record(&self.header)?;
        for r in &self.rows {
            csv.write_record(r.iter().map(|v| v.to_string()))?;
        }
        let n = self.n_modes;
        let col = |name: &str| last[self.column(name).expect("recorded column")];
        let d = self.monitor.as_ref().map(|m| m.max()).unwrap_or_default();
        Ok(RunResult {
            csv: csv.into_inner().map_err(|e| anyhow!("{e}"))?,
            final_state: format!(
                "R = ({:.4}, {:.4}) m, theta = {:.6} rad, omega = {:.3e} rad/s, tip = {:.3e} m",
                last[1],
                last[2],
                last[3],
                last[4 + n + 2],
                col("tip_deflection")
            ),
            max_tip: self.max_tip,
            max_drift: [d.energy, d.linear, d.angular],
        })
    }
}

/// Write `bytes` to `path` through a temporary file in the same directory and a rename, so
/// `path` is either the old file or the complete new one.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("{} is not a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    Ok(written?)
}
