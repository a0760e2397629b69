//! The files of a sweep: the journal of finished cases (`OUT.partial`), shard files and their
//! merge.
//!
//! The journal's first line names the grid (its fingerprint), the shard and the case count;
//! every further line is one finished case's CSV row, written by one `write` call on a file
//! opened for appending, so that a killed process leaves whole lines and at most one torn last
//! line (no fsync: a crash of the machine may lose the last rows, which `--resume` re-runs).
//!
//! A shard file is `# quasiflex sweep shard K/N of T cases, grid FINGERPRINT`, the CSV header,
//! then the rows of the cases `index % N == K` in order. The unsharded output is the header and
//! every row in order, so merging shards is sorting their rows.

use super::row;
use anyhow::{Context, bail};
use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Which of N slices a process runs: the cases with `index % n == k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { k: 0, n: 1 };

    /// `K/N`, `0 ≤ K < N`.
    pub fn parse(s: &str) -> anyhow::Result<Shard> {
        let bad = || {
            anyhow::anyhow!(
                "--shard `{s}`: expected K/N with 0 ≤ K < N, e.g. `--shard 0/4` for the first of \
                 four slices (Slurm: `--shard $SLURM_ARRAY_TASK_ID/$N`)"
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }

    pub fn contains(self, index: usize) -> bool {
        index % self.n == self.k
    }

    /// How many of `total` cases are in this shard.
    pub fn count(self, total: usize) -> usize {
        (total + self.n - 1 - self.k) / self.n
    }
}

/// `OUT.partial`.
pub fn journal_path(out: &Path) -> PathBuf {
    let mut name = out.as_os_str().to_os_string();
    name.push(".partial");
    PathBuf::from(name)
}

fn journal_header(fingerprint: u64, shard: Shard, total: usize) -> String {
    format!(
        "# quasiflex sweep journal, grid {fingerprint:016x}, shard {}/{}, {total} cases\n",
        shard.k, shard.n
    )
}

/// The first line of a shard file.
pub fn shard_header(fingerprint: u64, shard: Shard, total: usize) -> String {
    format!(
        "# quasiflex sweep shard {}/{} of {total} cases, grid {fingerprint:016x}\n",
        shard.k, shard.n
    )
}

/// The rows finished so far, appended line by line.
pub struct Journal {
    path: PathBuf,
    file: Mutex<File>,
    /// Whether it was an interrupted run's, read back.
    pub resumed: bool,
}

impl Journal {
    /// Opens the journal of `out`: a new one, or with `resume` the one an interrupted run of
    /// the same grid and shard left, with its rows (a torn last line is cut off). `fields`:
    /// the number of fields of a row.
    pub fn open(
        out: &Path,
        fingerprint: u64,
        shard: Shard,
        total: usize,
        fields: usize,
        resume: bool,
    ) -> anyhow::Result<(Journal, BTreeMap<usize, String>)> {
        let path = journal_path(out);
        let header = journal_header(fingerprint, shard, total);
        let shown = path.display();
        let mut rows = BTreeMap::new();
        let existing = match fs::read(&path) {
            Ok(bytes) => Some(bytes),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(e).with_context(|| format!("reading {shown}")),
        };
        let keep = match existing {
            Some(_) if !resume => bail!(
                "{shown} exists: an earlier sweep into {} was interrupted; run the same command \
                 with --resume to finish it, or delete {shown} to start over",
                out.display()
            ),
            // Nothing past a whole header line: start afresh.
            Some(bytes) if bytes.len() > header.len() || bytes == header.as_bytes() => {
                if !bytes.starts_with(header.as_bytes()) {
                    let first = String::from_utf8_lossy(&bytes);
                    bail!(
                        "{shown} is the journal of another sweep (`{}`, this one is `{}`): \
                         the scene, the --vary arguments, the shard or the program differ; \
                         delete it to start over",
                        first.lines().next().unwrap_or("").trim(),
                        header.trim()
                    );
                }
                let text = String::from_utf8_lossy(&bytes[header.len()..]).into_owned();
                // Everything after the last line break is a torn line of a killed run.
                let whole = text.rfind('\n').map_or(0, |i| i + 1);
                for (n, l) in text[..whole].lines().enumerate() {
                    let f = row::fields(l);
                    let index = f
                        .as_ref()
                        .filter(|f| f.len() == fields)
                        .and_then(|f| f[0].parse::<usize>().ok())
                        .filter(|&i| i < total && shard.contains(i));
                    let Some(index) = index else {
                        bail!(
                            "{shown}:{}: not a row of this sweep ({fields} fields, a case of shard \
                             {}/{}); delete the journal to start over",
                            n + 2,
                            shard.k,
                            shard.n
                        );
                    };
                    rows.entry(index).or_insert_with(|| format!("{l}\n"));
                }
                Some(header.len() + whole)
            }
            Some(_) | None => None,
        };
        if keep.is_none() {
            let mut f = File::create(&path).with_context(|| format!("creating {shown}"))?;
            f.write_all(header.as_bytes())
                .with_context(|| format!("writing {shown}"))?;
        }
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("opening {shown}"))?;
        if let Some(len) = keep {
            file.set_len(len as u64)
                .with_context(|| format!("cutting the torn last line of {shown}"))?;
        }
        Ok((
            Journal {
                path,
                file: Mutex::new(file),
                resumed: keep.is_some(),
            },
            rows,
        ))
    }

    /// Appends one row (one `write`, so a kill leaves it whole or torn, never interleaved).
    pub fn append(&self, line: &str) -> anyhow::Result<()> {
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.write_all(line.as_bytes())
            .with_context(|| format!("appending to {}", self.path.display()))
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Removes the journal once the output is in place.
    pub fn remove(self) -> anyhow::Result<()> {
        drop(self.file);
        fs::remove_file(&self.path).with_context(|| format!("removing {}", self.path.display()))
    }
}

/// A shard file, read and checked.
struct ShardFile {
    shard: Shard,
    total: usize,
    grid: String,
    header: String,
    rows: Vec<(usize, String)>,
}

fn read_shard(file: &Path) -> anyhow::Result<ShardFile> {
    let shown = file.display();
    let text = fs::read_to_string(file).with_context(|| format!("reading shard {shown}"))?;
    let not_a_shard = || {
        anyhow::anyhow!(
            "{shown}:1: not a shard file of `quasiflex sweep --shard K/N` (its first line must be \
             `# quasiflex sweep shard K/N of T cases, grid FINGERPRINT`)"
        )
    };
    let mut lines = text.split_inclusive('\n');
    let first = lines.next().ok_or_else(not_a_shard)?;
    let rest = first
        .trim_end()
        .strip_prefix("# quasiflex sweep shard ")
        .ok_or_else(not_a_shard)?;
    let (spec, rest) = rest.split_once(" of ").ok_or_else(not_a_shard)?;
    let (total, grid) = rest.split_once(" cases, grid ").ok_or_else(not_a_shard)?;
    let shard = Shard::parse(spec).map_err(|_| not_a_shard())?;
    let total: usize = total.parse().map_err(|_| not_a_shard())?;
    let header = lines
        .next()
        .filter(|h| h.ends_with('\n'))
        .ok_or_else(|| anyhow::anyhow!("{shown}:2: the CSV header is missing"))?
        .to_string();
    let width = row::fields(&header).map_or(0, |f| f.len());
    let mut rows = Vec::new();
    for (n, l) in lines.enumerate() {
        let index = row::fields(l)
            .filter(|f| f.len() == width && l.ends_with('\n'))
            .and_then(|f| f[0].parse::<usize>().ok());
        let Some(index) = index else {
            bail!("{shown}:{}: not a row of the sweep", n + 3);
        };
        rows.push((index, l.to_string()));
    }
    let expected: Vec<usize> = (shard.k..total).step_by(shard.n).collect();
    let got: Vec<usize> = rows.iter().map(|r| r.0).collect();
    if got != expected {
        let missing = expected.iter().filter(|i| !got.contains(i)).count();
        bail!(
            "{shown}: shard {}/{} of {total} cases should hold the {} cases {}, {}, … in order; it \
             holds {} rows ({missing} missing): it is incomplete or was edited",
            shard.k,
            shard.n,
            expected.len(),
            shard.k,
            shard.k + shard.n,
            got.len()
        );
    }
    Ok(ShardFile {
        shard,
        total,
        grid: grid.to_string(),
        header,
        rows,
    })
}

/// Joins the shard files into `out`: exactly the bytes an unsharded sweep writes. Refuses
/// shards of different grids, a shard given twice and an incomplete set.
pub fn merge(out: &Path, shards: &[PathBuf]) -> anyhow::Result<usize> {
    let files: Vec<ShardFile> = shards
        .iter()
        .map(|s| read_shard(s))
        .collect::<Result<_, _>>()?;
    let first = &files[0];
    let n = first.shard.n;
    let mut by_k: BTreeMap<usize, &Path> = BTreeMap::new();
    for (f, p) in files.iter().zip(shards) {
        if (f.shard.n, f.total, &f.grid, &f.header) != (n, first.total, &first.grid, &first.header)
        {
            bail!(
                "{} (shard {}/{} of {} cases, grid {}) is not of the same sweep as {} (shard {}/{} \
                 of {} cases, grid {}): shards to merge must come from the same scene, --vary \
                 arguments and shard count",
                p.display(),
                f.shard.k,
                f.shard.n,
                f.total,
                f.grid,
                shards[0].display(),
                first.shard.k,
                n,
                first.total,
                first.grid
            );
        }
        if let Some(other) = by_k.insert(f.shard.k, p) {
            bail!(
                "{} and {} are both shard {}/{n}",
                other.display(),
                p.display(),
                f.shard.k
            );
        }
    }
    let missing: Vec<String> = (0..n)
        .filter(|k| !by_k.contains_key(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        bail!(
            "the shards are incomplete: {} missing (of {n})",
            missing.join(", ")
        );
    }
    let mut rows: Vec<&(usize, String)> = files.iter().flat_map(|f| &f.rows).collect();
    rows.sort_by_key(|r| r.0);
    let mut bytes = first.header.clone().into_bytes();
    for r in &rows {
        bytes.extend_from_slice(r.1.as_bytes());
    }
    crate::run::write_atomic(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
    Ok(rows.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_cases() {
        for n in 1..6 {
            for total in 0..20 {
                let counts: usize = (0..n).map(|k| Shard { k, n }.count(total)).sum();
                assert_eq!(counts, total);
                for k in 0..n {
                    let s = Shard { k, n };
                    assert_eq!(
                        s.count(total),
                        (0..total).filter(|&i| s.contains(i)).count()
                    );
                }
            }
        }
        assert_eq!(Shard::parse("2/4").unwrap(), Shard { k: 2, n: 4 });
        for bad in ["4/4", "1", "a/2", "0/0", "-1/3"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
    }
}
