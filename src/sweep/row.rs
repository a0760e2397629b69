//! One case's CSV row: its values and a deterministic summary of its run (no wall time, so
//! that the bytes depend on the inputs only).

use super::grid::Case;
use crate::record::Sink;
use crate::stability::classify;
use quasiflex_runtime::{Body, ConservationMonitor, Observation, Scheme, SimulateError};
use std::sync::atomic::{AtomicBool, Ordering};

/// The summary columns after `case` and the varied keys; `final_<coordinate>` columns for the
/// rigid coordinates go between `max_tip` and `steps`.
const BEFORE: [&str; 5] = ["status", "t_end", "failed_at", "final_tip", "max_tip"];
const AFTER: [&str; 7] = [
    "steps",
    "rejected",
    "rhs_evals",
    "energy_change",
    "energy_drift",
    "validity",
    "reason",
];

/// The CSV header's fields: `case`, the varied keys, the summary.
pub fn header(keys: &[String], rigid: &[&str]) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(keys.iter().cloned());
    h.extend(BEFORE.map(String::from));
    h.extend(rigid.iter().map(|c| format!("final_{c}")));
    h.extend(AFTER.map(String::from));
    h
}

/// One CSV line of `fields`, `\n`-terminated, with no line break inside (a field's line
/// breaks become spaces), so that one line of the journal is one case.
pub fn line<I: AsRef<str>>(fields: impl IntoIterator<Item = I>) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let fields: Vec<String> = fields
        .into_iter()
        .map(|f| f.as_ref().replace(['\n', '\r'], " "))
        .collect();
    w.write_record(&fields).expect("writing to memory");
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("fields are UTF-8")
}

/// The fields of one line (`None` if it is not one CSV record).
pub fn fields(line: &str) -> Option<Vec<String>> {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let mut records = r.records();
    let rec = records.next()?.ok()?;
    if records.next().is_some() {
        return None;
    }
    Some(rec.iter().map(String::from).collect())
}

/// What a run's output states leave for its row; stops the run when `stop` is set.
struct Probe<'a> {
    stop: &'a AtomicBool,
    interrupted: bool,
    t: f64,
    tip: f64,
    max_tip: f64,
    y: Vec<f64>,
    e0: Option<f64>,
    e: f64,
    monitor: Option<ConservationMonitor>,
}

impl Sink for Probe<'_> {
    fn record(&mut self, body: &dyn Body, o: &Observation<'_>) -> anyhow::Result<()> {
        if self.stop.load(Ordering::Relaxed) {
            self.interrupted = true;
            anyhow::bail!("interrupted");
        }
        let info = body.info();
        self.t = o.t;
        self.tip = info.tip_deflection(o.y);
        self.max_tip = self.max_tip.max(self.tip.abs());
        self.y.clear();
        self.y.extend_from_slice(o.y);
        let e = body.state_energy(o.y, o.x);
        let p = body.state_momentum(o.y, o.x);
        self.e0.get_or_insert(e);
        self.e = e;
        self.monitor
            .get_or_insert_with(|| ConservationMonitor::new(e, p))
            .observe(o.t, e, &p);
        Ok(())
    }
}

/// Shortest round-trip text of a number.
fn num(v: f64) -> String {
    format!("{v:e}")
}

/// Runs `case` and gives its CSV line (`rigid`: the rigid coordinate columns of the grid);
/// `None` if `stop` was set before it finished.
pub fn run_case(case: &Case, path: &str, rigid: &[&str], stop: &AtomicBool) -> Option<String> {
    if stop.load(Ordering::Relaxed) {
        return None;
    }
    let mut probe = Probe {
        stop,
        interrupted: false,
        t: f64::NAN,
        tip: f64::NAN,
        max_tip: 0.0,
        y: Vec::new(),
        e0: None,
        e: f64::NAN,
        monitor: None,
    };
    let scene = &case.scene;
    let sim = crate::run::simulate(
        scene,
        path,
        case.body,
        scene.model,
        Scheme::Spec(scene.integrator),
        &mut probe,
    );
    if probe.interrupted {
        return None;
    }
    let info = case.body.info();
    let reached = !probe.y.is_empty();
    let mut f: Vec<String> = vec![case.index.to_string()];
    f.extend(case.labels.iter().cloned());
    let (status, failed_at, reason) = match &sim {
        Ok(_) => ("ok", String::new(), String::new()),
        Err(e) => {
            // The runtime's own words (its time and reason), without the path's context: the
            // same case gives the same bytes wherever the scene file is.
            let typed = e.downcast_ref::<SimulateError>();
            let t = typed.and_then(|s| classify::failure(s).1);
            (
                "failed",
                t.map_or_else(String::new, |t| t.to_string()),
                typed.map_or_else(|| format!("{e:#}"), |s| s.to_string()),
            )
        }
    };
    f.push(status.into());
    f.push(if reached {
        probe.t.to_string()
    } else {
        String::new()
    });
    f.push(failed_at);
    let ok = sim.is_ok();
    let opt = |v: f64, show: bool| if show { num(v) } else { String::new() };
    f.push(opt(probe.tip, ok));
    f.push(opt(probe.max_tip, reached));
    let names = &info.coordinates[..info.rigid_coordinates];
    for c in rigid {
        f.push(match names.iter().position(|n| n == c) {
            Some(k) if ok => num(probe.y[k]),
            _ => String::new(),
        });
    }
    match &sim {
        Ok(s) => {
            f.push(s.stats.steps.to_string());
            f.push(s.stats.rejected.to_string());
            f.push(s.stats.rhs_evals.to_string());
            f.push(num(probe.e - probe.e0.unwrap_or(f64::NAN)));
            // Under loads or a prescribed motion the energy changes by their work: no drift
            // to report.
            let free = !scene.prescribed.is_active() && !crate::run::loaded(scene, case.body);
            let drift = probe.monitor.as_ref().map(|m| m.max().energy);
            f.push(match drift {
                Some(d) if free => num(d),
                _ => String::new(),
            });
            let v: Vec<String> = s.violations.iter().map(|v| v.to_string()).collect();
            f.push(v.join("; "));
        }
        Err(_) => f.extend(std::iter::repeat_n(String::new(), 6)),
    }
    f.push(reason);
    Some(line(f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_is_one_record_and_reads_back() {
        let l = line(["3", "a,b", "say \"x\"", "two\nlines", ""]);
        assert_eq!(l, "3,\"a,b\",\"say \"\"x\"\"\",two lines,\n");
        assert_eq!(
            fields(&l).unwrap(),
            ["3", "a,b", "say \"x\"", "two lines", ""]
        );
        assert!(fields("1,2\n3,4\n").is_none());
        assert_eq!(
            header(&["modes".into()], &["theta"]),
            [
                "case",
                "modes",
                "status",
                "t_end",
                "failed_at",
                "final_tip",
                "max_tip",
                "final_theta",
                "steps",
                "rejected",
                "rhs_evals",
                "energy_change",
                "energy_drift",
                "validity",
                "reason"
            ]
        );
    }
}
