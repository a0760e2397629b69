//! What a run leaves behind: the motion at every output time in the full model's coordinates,
//! with the tip deflection, the energy and the change of energy and momentum since `t = 0`, for
//! the CSV of `run` and the charts of `--plot`.

use anyhow::anyhow;
use quasiflex_runtime::{Body, ConservationMonitor, Momentum, Observation};

/// Receives the motion at each output time, always in the full model's coordinates.
pub trait Sink {
    /// Called once per output time with the body and the observation (state `(y, x)`, and the
    /// drive's reactions when rigid motion is prescribed).
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()>;
}

/// CSV names of the drive's generalised reactions, per rigid quasi-velocity (planar).
const REACTION_NAMES: [&str; 3] = ["drive_Fx", "drive_Fy", "drive_torque"];

/// Keeps every output row (full-model coordinates, tip, energy, changes since `t = 0`).
#[derive(Default)]
pub struct Recorder {
    /// Column names: `t`, `y…`, `x…`, tip, energy and the three changes.
    pub header: Vec<String>,
    /// One row per output time, in `header` order.
    pub rows: Vec<Vec<f64>>,
    monitor: Option<ConservationMonitor>,
    initial: Option<(f64, Momentum)>,
    max_tip: f64,
    max_change: [f64; 3],
    tip_past_tenth: Option<f64>,
    last_energy_change: f64,
    /// Work done by the drive so far (trapezoidal rule over output times) and the last
    /// `(t, power)`.
    drive: Option<(f64, f64, f64)>,
}

/// Largest `|a − b|` over three components.
fn change3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|k| a[k] - b[k]);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

impl Sink for Recorder {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        let (t, y, x) = (o.t, o.y, o.x);
        let info = body.info();
        if self.header.is_empty() {
            let mut header = vec!["t".to_string()];
            header.extend(info.coordinates.iter().map(|s| s.to_string()));
            header.extend(info.velocities.iter().map(|s| s.to_string()));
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
            if o.reactions.is_some() {
                header.extend(REACTION_NAMES.map(String::from));
                header.push("drive_work".into());
            }
            self.header = header;
        }
        let e = body.state_energy(y, x);
        let p = body.state_momentum(y, x);
        let monitor = self
            .monitor
            .get_or_insert_with(|| ConservationMonitor::new(e, p));
        let drift = monitor.observe(t, e, &p);
        let (e0, p0) = *self.initial.get_or_insert((e, p));
        let change = [
            (e - e0).abs(),
            change3(&p.linear, &p0.linear),
            change3(&p.angular, &p0.angular),
        ];
        for (m, c) in self.max_change.iter_mut().zip(change) {
            *m = m.max(c);
        }
        let tip = info.tip_deflection(y);
        self.max_tip = self.max_tip.max(tip.abs());
        if self.tip_past_tenth.is_none() && tip.abs() > 0.1 * info.length {
            self.tip_past_tenth = Some(t);
        }
        self.last_energy_change = e - e0;
        let mut row: Vec<f64> = std::iter::once(t)
            .chain(y.iter().copied())
            .chain(x.iter().copied())
            .chain([tip, e, drift.energy, drift.linear, drift.angular])
            .collect();
        if let Some(r) = o.reactions {
            // The drive's power is its reactions times the prescribed velocities; its work
            // balances the change of energy (what a test of the prescribed run checks).
            let power: f64 = r.iter().zip(x).map(|(f, v)| f * v).sum();
            let work = match self.drive {
                Some((w, t0, p0)) => w + 0.5 * (t - t0) * (power + p0),
                None => 0.0,
            };
            self.drive = Some((work, t, power));
            row.extend(r.iter().copied());
            row.push(work);
        }
        self.rows.push(row);
        Ok(())
    }
}

/// The run's figures for its summary line.
pub struct Summary {
    /// The CSV bytes.
    pub csv: Vec<u8>,
    /// `name = value` of each rigid coordinate and rate, and the tip, at the last output time.
    pub final_state: String,
    /// `max |tip|`, m.
    pub max_tip: f64,
    /// Largest relative change of energy, linear and angular momentum since `t = 0` (absolute
    /// where the initial value is zero).
    pub max_drift: [f64; 3],
    /// Largest absolute change of energy (J), linear (N s) and angular momentum (N m s).
    pub max_change: [f64; 3],
    /// With prescribed motion: the drive's work (J) and the energy change at the end (J).
    pub drive: Option<(f64, f64)>,
    /// First time `|tip|` exceeded a tenth of the body's length `ℓ`, s (theory §6.2's scale).
    pub tip_past_tenth: Option<f64>,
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

    /// The CSV and the summary figures of what was recorded on `body`.
    pub fn finish(&self, body: &dyn Body) -> anyhow::Result<Summary> {
        let info = body.info();
        let last = self
            .rows
            .last()
            .ok_or_else(|| anyhow!("no output was produced"))?;
        let mut csv = csv::Writer::from_writer(Vec::new());
        csv.write_record(&self.header)?;
        for r in &self.rows {
            csv.write_record(r.iter().map(|v| v.to_string()))?;
        }
        let ny = info.coordinates.len();
        let mut parts: Vec<String> = (0..info.rigid_coordinates)
            .map(|k| format!("{} = {:.6}", info.coordinates[k], last[1 + k]))
            .collect();
        parts.extend(
            (0..info.rigid_velocities)
                .map(|k| format!("{} = {:.3e}", info.velocities[k], last[1 + ny + k])),
        );
        let tip = self.column("tip_deflection").map_or(f64::NAN, |c| last[c]);
        parts.push(format!("tip = {tip:.3e} m"));
        let d = self.monitor.as_ref().map(|m| m.max()).unwrap_or_default();
        Ok(Summary {
            csv: csv.into_inner().map_err(|e| anyhow!("{e}"))?,
            final_state: parts.join(", "),
            max_tip: self.max_tip,
            max_drift: [d.energy, d.linear, d.angular],
            max_change: self.max_change,
            drive: self.drive.map(|(w, _, _)| (w, self.last_energy_change)),
            tip_past_tenth: self.tip_past_tenth,
        })
    }
}
