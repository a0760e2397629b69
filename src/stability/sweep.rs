//! The scene parameter a stability map sweeps: its values, its label, and the scene (and body
//! variant) at each value.

use quasiflex_runtime::prescribed::AngleLaw;
use quasiflex_runtime::{Body, LoadProfile, MotionKind, Registry, Scene};

/// What the map's rows vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Sweep {
    /// Only the step (or tolerance): one map, a row per model and integrator.
    Step,
    /// The spin rate, rad/s (a prescribed hub law's rate, else the initial ω).
    Spin,
    /// The mode count: the body's registered variants.
    Modes,
    /// A scale s of every load amplitude.
    Load,
}

impl Sweep {
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Step => "step",
            Sweep::Spin => "spin",
            Sweep::Modes => "modes",
            Sweep::Load => "load",
        }
    }

    /// The parameter's axis label, with its unit.
    pub fn label(self) -> &'static str {
        match self {
            Sweep::Step => "model + integrator",
            Sweep::Spin => "spin rate (rad/s)",
            // A spatial variant sets every field's count: the value is the coordinate count.
            Sweep::Modes => "elastic coordinates (modes over all fields)",
            Sweep::Load => "load scale s (× the scene's amplitudes)",
        }
    }

    /// Default values of the parameter for `scene` (modes: every variant). Spin: fractions
    /// 1/6 … 5/3 of the scene's own rate where it has one (6 rad/s → 1, 2, 3, 4, 6, 8, 10),
    /// else 0 … 80 rad/s (the slew beam's first elastic frequency is ~90 rad/s).
    pub fn default_values(self, scene: &Scene) -> Vec<f64> {
        match self {
            Sweep::Step | Sweep::Modes => Vec::new(),
            Sweep::Spin => match spin(scene) {
                Some(w) if w != 0.0 => [1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0]
                    .iter()
                    .map(|k| k * w / 6.0)
                    .collect(),
                _ => vec![0.0, 5.0, 10.0, 20.0, 40.0, 60.0, 80.0],
            },
            Sweep::Load => vec![1.0, 10.0, 1e2, 1e3, 3e3, 1e4, 3e4],
        }
    }
}

/// The scene's spin rate as [`set_spin`] sets it (`None`: the hub is held fixed): a spatial
/// scene's is `|ω|`.
fn spin(scene: &Scene) -> Option<f64> {
    match scene.prescribed.theta {
        Some(AngleLaw::SpinUp { rate, .. } | AngleLaw::Spin { rate }) => Some(rate),
        Some(AngleLaw::Fixed) => None,
        None => Some(match &scene.initial.omega_body {
            Some(w) => w.iter().map(|v| v * v).sum::<f64>().sqrt(),
            None => scene.initial.omega,
        }),
    }
}

/// One row of a map: the parameter's value, the body run and the scene at that value.
pub struct Point {
    pub value: f64,
    pub body: &'static dyn Body,
    pub scene: Scene,
}

/// Sets the spin rate of `scene` to `omega` (rad/s): the rate of a prescribed hub-angle law
/// (a spin-up's final rate, a constant spin's rate), else the initial ω of a free scene; a
/// spatial scene's `ω = [ωx, ωy, ωz]` is scaled to `|ω| = omega` along its own direction.
/// A hub held fixed has no rate to set, a spatial scene at rest no axis: `Err` says so.
pub fn set_spin(scene: &mut Scene, omega: f64) -> Result<(), &'static str> {
    match &mut scene.prescribed.theta {
        Some(AngleLaw::SpinUp { rate, .. } | AngleLaw::Spin { rate }) => *rate = omega,
        Some(AngleLaw::Fixed) => return Err("the hub angle is prescribed fixed"),
        None => match &mut scene.initial.omega_body {
            Some(w) => {
                let norm = w.iter().map(|v| v * v).sum::<f64>().sqrt();
                // A NaN norm is refused too.
                if norm.is_nan() || norm <= 0.0 {
                    return Err(SPATIAL_AT_REST);
                }
                w.iter_mut().for_each(|v| *v *= omega / norm);
            }
            None => scene.initial.omega = omega,
        },
    }
    Ok(())
}

/// Why a spatial scene at rest cannot be swept in spin.
const SPATIAL_AT_REST: &str = "the scene starts at rest, so there is no axis to spin about: \
     give `initial.omega = [ωx, ωy, ωz]` a direction (its magnitude is what the sweep sets)";

/// Multiplies every load amplitude of `scene` by `s` (a table's values, a sine's offset too).
pub fn scale_loads(scene: &mut Scene, s: f64) {
    for p in scene.loads.values_mut() {
        match p {
            LoadProfile::Constant { value } => *value *= s,
            LoadProfile::Step { amplitude, .. }
            | LoadProfile::BangBang { amplitude, .. }
            | LoadProfile::SinePulse { amplitude, .. } => *amplitude *= s,
            LoadProfile::Sine {
                amplitude, offset, ..
            } => {
                *amplitude *= s;
                *offset *= s;
            }
            LoadProfile::Table { points } => points.iter_mut().for_each(|p| p[1] *= s),
        }
    }
}

/// Whether any load of `scene` is non-zero somewhere (a load sweep needs one).
fn has_load(scene: &Scene) -> bool {
    let mut probe = scene.clone();
    scale_loads(&mut probe, 0.0);
    probe.loads != scene.loads
}

/// The map's rows for `sweep` on `scene` (from `path`, its body `body`): `values` overrides
/// the default parameter values. Errors name the scene key that does not fit the sweep.
pub fn points(
    registry: &Registry,
    scene: &Scene,
    path: &str,
    body: &'static dyn Body,
    sweep: Sweep,
    values: &[f64],
) -> anyhow::Result<Vec<Point>> {
    let defaults = sweep.default_values(scene);
    let values = if values.is_empty() { &defaults } else { values };
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        anyhow::bail!("--values: {v} is not a finite number");
    }
    let at = |value: f64, f: &dyn Fn(&mut Scene)| {
        let mut s = scene.clone();
        f(&mut s);
        Point {
            value,
            body,
            scene: s,
        }
    };
    Ok(match sweep {
        Sweep::Step => {
            if !values.is_empty() {
                anyhow::bail!("--values: `--sweep step` has no parameter to set");
            }
            vec![at(f64::NAN, &|_| {})]
        }
        Sweep::Spin => {
            let spatial = body.info().motion == MotionKind::Spatial;
            let tried = if spatial && scene.initial.omega_body.is_none() {
                Err(SPATIAL_AT_REST)
            } else {
                set_spin(&mut scene.clone(), 1.0)
            };
            if let Err(why) = tried {
                let key = if spatial {
                    "initial.omega"
                } else {
                    "prescribed.theta"
                };
                return Err(scene
                    .error_at(
                        path,
                        key,
                        format!("`--sweep spin` sets the spin rate, and {why}"),
                    )
                    .into());
            }
            values
                .iter()
                .map(|&w| {
                    at(w, &|s| {
                        let _ = set_spin(s, w);
                    })
                })
                .collect()
        }
        Sweep::Load => {
            if !has_load(scene) {
                return Err(scene
                    .error_at(
                        path,
                        "loads",
                        "`--sweep load` scales the scene's loads, and this scene has none \
                         (add e.g. `[loads.torque]` with a non-zero amplitude)",
                    )
                    .into());
            }
            values
                .iter()
                .map(|&k| at(k, &|s| scale_loads(s, k)))
                .collect()
        }
        Sweep::Modes => modes(registry, scene, path, body, values)?,
    })
}

/// One row per mode-count variant of `body` (those in `values`, if given).
fn modes(
    registry: &Registry,
    scene: &Scene,
    path: &str,
    body: &'static dyn Body,
    values: &[f64],
) -> anyhow::Result<Vec<Point>> {
    let info = body.info();
    // The variants with the scene's own equations (with or without geometric stiffening).
    let mut variants: Vec<&'static dyn Body> = registry
        .bodies()
        .iter()
        .copied()
        .filter(|b| b.info().base == info.base && b.info().stiffening == info.stiffening)
        .collect();
    variants.sort_by_key(|b| b.info().n_modes);
    variants.dedup_by_key(|b| b.info().n_modes);
    if variants.len() < 2 {
        return Err(scene
            .error_at(
                path,
                "body",
                format!(
                    "`--sweep modes` needs a body with several mode-count variants; `{}` has one \
                     ({} modes; declare more with `variants: modes = [...]` in {})",
                    info.name, info.n_modes, info.source
                ),
            )
            .into());
    }
    let own = info.n_modes;
    let (q, p) = (scene.initial_q(own), scene.initial_p(own));
    if q.iter().chain(&p).any(|v| *v != 0.0) {
        return Err(scene
            .error_at(
                path,
                "initial",
                "`--sweep modes` runs bodies with different mode counts, so the scene must start \
                 undeformed (initial.q = initial.p = 0)",
            )
            .into());
    }
    let mut out = Vec::new();
    for &v in &variants {
        let n = v.info().n_modes;
        if values.is_empty() || values.contains(&(n as f64)) {
            let mut s = scene.clone();
            s.initial.q.clear();
            s.initial.p.clear();
            out.push(Point {
                value: n as f64,
                body: v,
                scene: s,
            });
        }
    }
    out.sort_by_key(|p| p.body.info().n_modes);
    if let Some(v) = values.iter().find(|v| !out.iter().any(|p| p.value == **v)) {
        anyhow::bail!(
            "--values: `{}` has no {v}-mode variant (it has {})",
            info.base,
            variants
                .iter()
                .map(|b| b.info().n_modes.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_loads_scales_every_profile_and_nothing_else() {
        let text = r#"
body = "b"
duration = 4.0
output_interval = 0.01
model = "full"
[integrator]
method = "rk4"
step = 1e-3
[initial]
omega = 1.5
[loads.a]
kind = "bang_bang"
amplitude = 0.9
duration = 4.0
[loads.b]
kind = "sine"
amplitude = 2.0
frequency = 1.0
offset = 0.5
[loads.c]
kind = "table"
points = [[0.0, 1.0], [1.0, -3.0]]
[loads.d]
kind = "sine_pulse"
amplitude = 1.0
period = 2.0
"#;
        let scene = Scene::from_toml_str(text, "s.toml").unwrap();
        let mut scaled = scene.clone();
        scale_loads(&mut scaled, 3.0);
        for (name, p) in &scene.loads {
            let q = &scaled.loads[name];
            for k in 0..=40 {
                let t = 0.1 * k as f64;
                let (a, b) = (q.value(t), 3.0 * p.value(t));
                assert!(
                    (a - b).abs() <= 1e-15 * b.abs(),
                    "{name} at {t}: {a} vs {b}"
                );
            }
        }
        assert_eq!(scaled.initial, scene.initial);
        assert!(has_load(&scene));
        let mut none = scene.clone();
        scale_loads(&mut none, 0.0);
        assert!(!has_load(&none));
        set_spin(&mut none, 7.0).unwrap();
        assert_eq!(none.initial.omega, 7.0);
        none.prescribed.theta = Some(AngleLaw::SpinUp {
            rate: 6.0,
            ramp: 15.0,
        });
        set_spin(&mut none, 4.0).unwrap();
        assert_eq!(
            none.prescribed.theta,
            Some(AngleLaw::SpinUp {
                rate: 4.0,
                ramp: 15.0
            })
        );
        assert_eq!(none.initial.omega, 7.0);
        none.prescribed.theta = Some(AngleLaw::Fixed);
        assert!(set_spin(&mut none, 4.0).is_err());
    }

    /// A spatial scene's spin is `|ω|`, set along ω's own direction; at rest there is no axis.
    #[test]
    fn spatial_spin_scales_omega_along_its_direction() {
        let text = |omega: &str| {
            format!(
                "body = \"b\"\nduration = 1.0\noutput_interval = 0.1\nmodel = \"full\"\n\
                 [integrator]\nmethod = \"rk4\"\nstep = 1e-3\n[initial]\nomega = {omega}\n"
            )
        };
        let mut s = Scene::from_toml_str(&text("[0.0, 0.3, -0.4]"), "s.toml").unwrap();
        assert_eq!(spin(&s), Some(0.5));
        set_spin(&mut s, 1.0).unwrap();
        let w = s.initial.omega_body.clone().unwrap();
        assert!((w[1] - 0.6).abs() < 1e-15 && (w[2] + 0.8).abs() < 1e-15 && w[0] == 0.0);
        assert_eq!(s.initial.omega, 0.0);
        let mut rest = Scene::from_toml_str(&text("[0.0, 0.0, 0.0]"), "s.toml").unwrap();
        assert_eq!(set_spin(&mut rest, 1.0), Err(SPATIAL_AT_REST));
    }
}
