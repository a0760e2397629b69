//! `quasiflex sweep SCENE.toml --vary KEY=a..b:N --vary KEY=v1,v2 --out sweep.csv`: the
//! Cartesian grid of scene variants, run across cores, one summary CSV row per case.
//!
//! A key is a dotted path into the scene (`loads.torque.amplitude`, `duration`,
//! `initial.omega`; a key under `[loads]` may drop its `loads.` when it names one key, as in
//! `torque.amplitude`), or `modes`, the mode-count variant of the scene's body. Values are
//! `a..b:N` (N evenly spaced, both ends included) or a list. Every case's scene is built and
//! checked as `quasiflex run` checks a scene file before any case runs ([`grid`]).
//!
//! Cases are numbered with the last `--vary` argument varying fastest; rows are written in case
//! order whatever the thread count and scheduling, and hold no timing, so one grid always gives
//! the same bytes. `--shard K/N` runs the cases with `index % N == K` (round-robin, so that a
//! costly corner of the grid is spread over the shards) into a shard file; `--merge OUT
//! SHARD...` joins the shards into the bytes of the unsharded run ([`files`]).
//!
//! Finished rows are appended to `OUT.partial` as they finish; the output is written to a
//! temporary file beside `OUT` and renamed once every case has run. SIGINT or SIGTERM (Slurm and
//! Kubernetes stop a job with SIGTERM) stops the runs at their next output time and exits with
//! status 130, leaving the journal and nothing under `OUT`; a second signal exits at once.
//! `--resume` runs only the cases the journal lacks (a torn last line of a killed process is
//! cut off) and writes the same bytes as an uninterrupted run.

pub mod files;
pub mod grid;
pub mod row;

use anyhow::Context;
use files::{Journal, Shard};
use grid::{Case, Parsed};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use quasiflex_runtime::Registry;
use rayon::prelude::*;
use std::fmt;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(clap::Args)]
pub struct SweepArgs {
    /// The scene file (TOML).
    #[arg(required_unless_present = "merge")]
    pub scene: Option<PathBuf>,
    /// A key and its values: `KEY=a..b:N` (N evenly spaced values, both ends included) or
    /// `KEY=v1,v2,...`; KEY is a dotted scene key (`loads.torque.amplitude`, `duration`,
    /// `initial.omega`; `torque.amplitude` for the one such key under [loads]) or `modes` (the
    /// body's mode-count variants). Repeat for a grid; the last varies fastest.
    #[arg(long, value_name = "KEY=VALUES")]
    pub vary: Vec<String>,
    /// The output CSV (a shard file with --shard).
    #[arg(long, required_unless_present = "merge")]
    pub out: Option<PathBuf>,
    /// Run only the cases with `index % N == K` and write a shard file for `--merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Finish an interrupted sweep from its journal `OUT.partial` (re-running only the cases
    /// it lacks); without a journal, run every case.
    #[arg(long)]
    pub resume: bool,
    /// Worker threads (default: RAYON_NUM_THREADS, else one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Join shard files into OUT, the bytes an unsharded sweep writes.
    #[arg(
        long,
        num_args = 2..,
        value_names = ["OUT", "SHARD"],
        conflicts_with_all = ["scene", "vary", "out", "shard", "resume", "jobs"]
    )]
    pub merge: Vec<PathBuf>,
}

/// A `--vary` argument that cannot be read, or a key it cannot set.
#[derive(Debug, Clone, PartialEq)]
pub struct VaryError {
    /// The scene file.
    pub path: String,
    /// The argument as given.
    pub arg: String,
    /// 1-based column in the argument.
    pub col: usize,
    /// What is wrong and what would be right.
    pub message: String,
}

impl VaryError {
    pub fn new(path: &str, arg: &str, col: usize, message: String) -> Self {
        VaryError {
            path: path.to_string(),
            arg: arg.to_string(),
            col: col.max(1),
            message,
        }
    }
}

impl fmt::Display for VaryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let pad = " ".repeat(self.arg[..].chars().take(self.col - 1).count());
        write!(
            f,
            "{}: --vary {}: column {}: {}\n  --vary {}\n         {pad}^",
            self.path, self.arg, self.col, self.message, self.arg
        )
    }
}

impl std::error::Error for VaryError {}

/// The sweep was stopped by a signal; the journal holds what finished.
#[derive(Debug)]
pub struct Interrupted {
    pub journal: PathBuf,
    pub done: usize,
    pub total: usize,
}

impl fmt::Display for Interrupted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "interrupted: {} of {} cases are in {}; run the same command with --resume to finish",
            self.done,
            self.total,
            self.journal.display()
        )
    }
}

impl std::error::Error for Interrupted {}

/// 64-bit FNV-1a: a fingerprint that does not change between builds or platforms.
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A sweep's cases, each scene checked, ready to run. A case's scene is built again where it
/// runs, so that a grid of millions of cases does not hold millions of scenes.
pub struct Grid {
    registry: Registry,
    parsed: Parsed,
    /// The varied keys (CSV columns after `case`).
    pub keys: Vec<String>,
    /// Rigid coordinates of the cases' bodies, in order of first appearance (`final_*`).
    rigid: Vec<&'static str>,
    /// The CSV header line.
    pub header: String,
    /// Names the grid: the program's version, the scene (as TOML, so comments do not count),
    /// each axis' key and values, and the header.
    pub fingerprint: u64,
}

impl Grid {
    /// Reads `scene`, parses `vary` and builds and checks every case's scene (in parallel):
    /// any error, the first case's in index order, is reported before a case runs.
    pub fn new(registry: &Registry, scene: &Path, vary: &[String]) -> anyhow::Result<Grid> {
        let parsed: Parsed = grid::parse(registry, scene, vary)?;
        let bodies: Vec<anyhow::Result<&'static dyn quasiflex_runtime::Body>> = (0..parsed.count())
            .into_par_iter()
            .map(|i| parsed.case(registry, i).map(|c| c.body))
            .collect();
        let mut rigid: Vec<&'static str> = Vec::new();
        for b in bodies {
            let info = b?.info();
            for name in &info.coordinates[..info.rigid_coordinates] {
                if !rigid.contains(name) {
                    rigid.push(name);
                }
            }
        }
        let keys: Vec<String> = parsed.axes.iter().map(|a| a.key.clone()).collect();
        let header = row::line(row::header(&keys, &rigid));
        let mut h = fnv1a(b"quasiflex sweep 1\n", 0xcbf2_9ce4_8422_2325);
        h = fnv1a(env!("CARGO_PKG_VERSION").as_bytes(), h);
        h = fnv1a(toml::to_string(&parsed.table)?.as_bytes(), h);
        for a in &parsed.axes {
            h = fnv1a(format!("\n{}\n", a.key).as_bytes(), h);
            for l in &a.labels {
                h = fnv1a(format!("{l}\n").as_bytes(), h);
            }
        }
        h = fnv1a(header.as_bytes(), h);
        Ok(Grid {
            registry: *registry,
            parsed,
            keys,
            rigid,
            header,
            fingerprint: h,
        })
    }

    /// The scene file as errors and warnings name it.
    pub fn path(&self) -> &str {
        &self.parsed.path
    }

    pub fn len(&self) -> usize {
        self.parsed.count()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The number of fields of a row.
    pub fn width(&self) -> usize {
        row::header(&self.keys, &self.rigid).len()
    }

    /// Case `index`: its values, scene and body.
    pub fn case(&self, index: usize) -> anyhow::Result<Case> {
        self.parsed.case(&self.registry, index)
    }

    /// Runs case `index`: its CSV line, or `None` if `stop` was set before it finished.
    pub fn run_case(&self, index: usize, stop: &AtomicBool) -> anyhow::Result<Option<String>> {
        // Checked by `new`: building it again cannot fail but for a bug.
        let case = self.case(index)?;
        Ok(row::run_case(&case, self.path(), &self.rigid, stop))
    }

    /// Runs `indices` on `jobs` threads (default: rayon's), calling `done` with each finished
    /// line as it finishes; gives the lines in the order of `indices` (`None`: stopped).
    pub fn run_cases(
        &self,
        indices: &[usize],
        jobs: Option<usize>,
        stop: &AtomicBool,
        done: &(dyn Fn(&str) -> anyhow::Result<()> + Sync),
    ) -> anyhow::Result<Vec<Option<String>>> {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(j) = jobs {
            b = b.num_threads(j.max(1));
        }
        let pool = b.build().context("starting the worker threads")?;
        pool.install(|| {
            indices
                .par_iter()
                .with_max_len(1)
                .map(|&i| {
                    let line = self.run_case(i, stop)?;
                    if let Some(l) = &line
                        && let Err(e) = done(l)
                    {
                        // Nothing more can be journalled: stop the others too.
                        stop.store(true, Ordering::Relaxed);
                        return Err(e);
                    }
                    Ok(line)
                })
                .collect()
        })
    }

    /// The unsharded CSV of every case, run on `jobs` threads (no journal, no signals).
    pub fn csv(&self, jobs: Option<usize>) -> anyhow::Result<Vec<u8>> {
        let all: Vec<usize> = (0..self.len()).collect();
        let stop = AtomicBool::new(false);
        let lines = self.run_cases(&all, jobs, &stop, &|_| Ok(()))?;
        let mut out = self.header.clone().into_bytes();
        for l in lines {
            out.extend_from_slice(l.expect("not stopped").as_bytes());
        }
        Ok(out)
    }
}

/// SIGINT and SIGTERM set `stop`; a second one exits at once with status 130.
fn on_signals(stop: &Arc<AtomicBool>) -> anyhow::Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(stop))
            .context("installing the signal handlers")?;
        signal_hook::flag::register(sig, Arc::clone(stop))
            .context("installing the signal handlers")?;
    }
    Ok(())
}

pub fn run(registry: &Registry, args: &SweepArgs) -> anyhow::Result<()> {
    if let Some((out, shards)) = args.merge.split_first() {
        let rows = files::merge(out, shards)?;
        eprintln!(
            "merged {} shards, {rows} cases -> {}",
            shards.len(),
            out.display()
        );
        return Ok(());
    }
    let (Some(scene), Some(out)) = (&args.scene, &args.out) else {
        anyhow::bail!("a sweep needs a scene file and --out (or --merge OUT SHARD...)");
    };
    let started = Instant::now();
    let shard = match &args.shard {
        Some(s) => Some(Shard::parse(s)?),
        None => None,
    };
    if args.jobs == Some(0) {
        anyhow::bail!("--jobs: must be at least 1");
    }
    let grid = Grid::new(registry, scene, &args.vary)?;
    let part = shard.unwrap_or(Shard::ALL);
    let mine: Vec<usize> = (0..grid.len()).filter(|&i| part.contains(i)).collect();
    let (journal, mut rows) = Journal::open(
        out,
        grid.fingerprint,
        part,
        grid.len(),
        grid.width(),
        args.resume,
    )?;
    let resumed = rows.len();
    if journal.resumed {
        eprintln!(
            "resuming: {resumed} of {} cases from {}",
            mine.len(),
            journal.path().display()
        );
    } else if args.resume {
        eprintln!(
            "--resume: no journal {} to resume, running every case",
            journal.path().display()
        );
    }
    let pending: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|i| !rows.contains_key(i))
        .collect();

    let stop = Arc::new(AtomicBool::new(false));
    on_signals(&stop)?;
    let bar = ProgressBar::with_draw_target(
        Some(mine.len() as u64),
        if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        },
    )
    .with_style(
        ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} cases, {elapsed}, {eta} left")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_position(resumed as u64);
    let lines = grid.run_cases(&pending, args.jobs, &stop, &|l| {
        journal.append(l)?;
        bar.inc(1);
        Ok(())
    });
    bar.finish_and_clear();
    let lines = lines?;
    for (&i, l) in pending.iter().zip(lines) {
        if let Some(l) = l {
            rows.insert(i, l);
        }
    }
    if rows.len() < mine.len() {
        return Err(Interrupted {
            journal: journal.path().to_path_buf(),
            done: rows.len(),
            total: mine.len(),
        }
        .into());
    }
    let mut bytes = match shard {
        Some(s) => files::shard_header(grid.fingerprint, s, grid.len()).into_bytes(),
        None => Vec::new(),
    };
    bytes.extend_from_slice(grid.header.as_bytes());
    for l in rows.values() {
        bytes.extend_from_slice(l.as_bytes());
    }
    crate::run::write_atomic(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    journal.remove()?;
    let status = 1 + grid.keys.len();
    let failed = rows
        .values()
        .filter(|l| row::fields(l).is_some_and(|f| f[status] == "failed"))
        .count();
    let threads = args.jobs.unwrap_or_else(rayon::current_num_threads);
    eprintln!(
        "sweep: {} cases{} ({failed} failed), {} run now in {:.2} s on {threads} thread{} -> {}",
        mine.len(),
        shard.map_or(String::new(), |s| format!(
            " of shard {}/{} ({} in the grid)",
            s.k,
            s.n,
            grid.len()
        )),
        pending.len(),
        started.elapsed().as_secs_f64(),
        if threads == 1 { "" } else { "s" },
        out.display()
    );
    Ok(())
}
