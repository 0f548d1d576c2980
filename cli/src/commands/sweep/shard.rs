//! A sweep in pieces: `--shard I/N` runs every N-th case (cases I, I+N, I+2N, …) into its own
//! folder, and `percussim sweep merge` joins the shards' folders into the folder the whole sweep
//! would have written — the same `sweep.csv`, `sweep.md` and `sweep_power.png`, bit for bit
//! apart from wall times. A study then runs as a job array of a batch scheduler (Slurm, PBS)
//! with no MPI at all.
//!
//! Every sweep folder, whole or shard, holds `sweep.json`: the study's identity (the model's
//! text by its SHA-256, the grid, the `--set`s, the stop time, the number of cases) and each
//! case's result, every number as it was computed. The merge reads nothing else of a shard but
//! its case folders, which it hard-links (or copies) into the merged folder.

use std::fmt;
use std::path::{Path, PathBuf};

use miette::miette;
use percussim_core::model::Model;
use percussim_core::results::write_atomically;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::{case_dir_name, parse_axis, Axis, CaseResult, CaseStatus, RanAs, Study, MAX_CASES};

/// Version of the `sweep.json` layout.
pub const MANIFEST_FORMAT: u32 = 1;

/// One shard of a sweep: `index` of `count`, 0-based (`--shard 0/4` … `--shard 3/4`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard's number, `0 ≤ index < count`.
    pub index: usize,
    /// How many shards the sweep is cut into.
    pub count: usize,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// Parses `I/N`, as `--shard` takes it.
    fn from_str(text: &str) -> Result<Shard, String> {
        let usage = "expected I/N with 0 ≤ I < N, e.g. 0/4 for the first of four shards \
                     (with Slurm: $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT and --array=0-3)";
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| format!("`{text}`: {usage}"))?;
        let parse = |s: &str| s.trim().parse::<usize>().ok();
        match (parse(i), parse(n)) {
            (Some(index), Some(count)) if index < count && count as u128 <= MAX_CASES => {
                Ok(Shard { index, count })
            }
            (Some(_), Some(count)) if count as u128 > MAX_CASES => Err(format!(
                "`{text}`: at most {MAX_CASES} shards (a sweep has at most that many cases)"
            )),
            _ => Err(format!("`{text}`: {usage}")),
        }
    }
}

/// The cases a sweep of `total` cases runs: all, or `shard`'s (every `count`-th from `index`).
pub fn selected(shard: Option<Shard>, total: usize) -> Vec<usize> {
    match shard {
        None => (0..total).collect(),
        Some(s) => (s.index..total).step_by(s.count).collect(),
    }
}

/// A swept axis as `sweep.json` records it: the target and its values as written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AxisRecord {
    /// `component.parameter`.
    pub target: String,
    /// The values as the `--grid` argument wrote them.
    pub values: Vec<String>,
}

/// What makes two sweep folders parts of one study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyIdentity {
    /// SHA-256 of the model file's text (of the embedded model's, without a file), in hex.
    pub model_sha256: String,
    /// The `--grid` axes, in order.
    pub axes: Vec<AxisRecord>,
    /// The `--set` overrides, in order.
    pub set: Vec<String>,
    /// `--stop-time`, when given.
    pub stop_time_s: Option<f64>,
    /// Cases of the whole sweep.
    pub cases: usize,
}

impl StudyIdentity {
    /// The identity of a sweep of `model` (before its `--set`s) over `axes`.
    pub fn new(model: &Model, axes: &[Axis], set: &[String], stop_time_s: Option<f64>) -> Self {
        let digest = Sha256::digest(model.source.as_bytes());
        StudyIdentity {
            model_sha256: digest.iter().map(|b| format!("{b:02x}")).collect(),
            axes: axes
                .iter()
                .map(|a| AxisRecord {
                    target: a.target.clone(),
                    values: a.values.iter().map(|(text, _)| text.clone()).collect(),
                })
                .collect(),
            set: set.to_vec(),
            stop_time_s,
            cases: super::case_count(axes).min(usize::MAX as u128) as usize,
        }
    }

    /// The axes again, parsed from their written values as `--grid` parsed them.
    fn parse_axes(&self) -> Result<Vec<Axis>, String> {
        self.axes
            .iter()
            .map(|a| parse_axis(&format!("{}={}", a.target, a.values.join(","))))
            .collect()
    }

    /// Why `other` is not the same study, or `None` when it is.
    fn difference(&self, other: &StudyIdentity) -> Option<&'static str> {
        if self.model_sha256 != other.model_sha256 {
            Some("their model files' texts differ")
        } else if self.axes != other.axes {
            Some("their --grid axes differ")
        } else if self.set != other.set {
            Some("their --set overrides differ")
        } else if self.stop_time_s.map(f64::to_bits) != other.stop_time_s.map(f64::to_bits) {
            Some("their --stop-time differs")
        } else if self.cases != other.cases {
            Some("their numbers of cases differ")
        } else {
            None
        }
    }
}

/// `sweep.json`: a sweep folder's study and results.
#[derive(Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_FORMAT`].
    pub format: u32,
    /// The percussim version that wrote it.
    pub percussim: String,
    /// The model's name in the tables.
    pub model: String,
    /// The study this folder belongs to.
    pub study: StudyIdentity,
    /// The shard this folder holds, `None` for a whole (or merged) sweep.
    pub shard: Option<Shard>,
    /// How it ran (`2 parallel jobs`, `MPI: 3 ranks`, …).
    pub ran_as: String,
    /// Wall time [s].
    pub wall_s: f64,
    /// The results of the cases this folder holds, in case order.
    pub cases: Vec<CaseResult>,
}

impl Manifest {
    /// The manifest of `study`'s cases `results` (sorted here into case order).
    pub(crate) fn new(
        study: &Study,
        shard: Option<Shard>,
        ran: &RanAs,
        mut results: Vec<CaseResult>,
    ) -> Manifest {
        results.sort_by_key(|c| c.index);
        Manifest {
            format: MANIFEST_FORMAT,
            percussim: env!("CARGO_PKG_VERSION").into(),
            model: study.model_name.clone(),
            study: study.identity.clone(),
            shard,
            ran_as: ran.how.clone(),
            wall_s: ran.wall_s,
            cases: results,
        }
    }

    /// Writes `DIR/sweep.json` (under a temporary name, renamed into place).
    pub fn write(&self, dir: &Path) -> miette::Result<()> {
        let path = dir.join("sweep.json");
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| miette!("cannot write {}: {e}", path.display()))?;
        write_atomically(&path, |f| std::io::Write::write_all(f, text.as_bytes()))
            .map_err(|e| miette!("cannot write {e}"))
    }

    /// Reads `DIR/sweep.json` and checks that every case in it is one of its study's, in the
    /// folder the study would give it.
    pub fn read(dir: &Path) -> miette::Result<Manifest> {
        let path = dir.join("sweep.json");
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(miette!(
                    help = "a sweep writes it into its --out folder (`percussim sweep ... \
                            --shard I/N --out DIR`)",
                    "{} is not a sweep folder: it holds no sweep.json",
                    dir.display()
                ))
            }
            Err(e) => return Err(miette!("cannot read {}: {e}", path.display())),
        };
        let manifest: Manifest = serde_json::from_str(&text).map_err(|e| {
            miette!(
                "{}:{}:{}: not a sweep.json percussim can read: {e}",
                path.display(),
                e.line(),
                e.column()
            )
        })?;
        if manifest.format != MANIFEST_FORMAT {
            return Err(miette!(
                "{}: layout version {}, this percussim reads version {MANIFEST_FORMAT}",
                path.display(),
                manifest.format
            ));
        }
        manifest
            .check()
            .map_err(|e| miette!("{}: {e}", path.display()))?;
        Ok(manifest)
    }

    /// Every case within the study's grid and named as the study names it (a folder name from
    /// the file is never used as a path).
    fn check(&self) -> Result<(), String> {
        let axes = self
            .study
            .parse_axes()
            .map_err(|e| format!("its grid does not parse: {e}"))?;
        let total = super::case_count(&axes);
        if total > MAX_CASES || total as usize != self.study.cases {
            return Err(format!(
                "it claims {} cases where its grid makes {total}",
                self.study.cases
            ));
        }
        if self.cases.len() > self.study.cases {
            return Err(format!(
                "it holds {} cases of a {}-case sweep",
                self.cases.len(),
                self.study.cases
            ));
        }
        let combos = super::cartesian(&axes);
        for c in &self.cases {
            let expected = combos.get(c.index).ok_or_else(|| {
                format!(
                    "case {} is outside the sweep's {} cases",
                    c.index,
                    combos.len()
                )
            })?;
            if &c.combo != expected || c.dir != case_dir_name(c.index, &axes, expected) {
                return Err(format!(
                    "case {} is not the grid's case {0} (its values or folder differ)",
                    c.index
                ));
            }
        }
        Ok(())
    }
}

/// Arguments of `percussim sweep merge`.
pub struct MergeArgs {
    /// The shards' folders.
    pub dirs: Vec<PathBuf>,
    /// The merged sweep's folder.
    pub out: PathBuf,
    /// Merge even when cases are missing (they show as not run).
    pub partial: bool,
    /// Print nothing but errors.
    pub quiet: bool,
}

/// `percussim sweep merge DIR... --out DIR`: joins shard folders of one study into one sweep
/// folder, with the tables the whole sweep would have written.
pub fn merge(args: MergeArgs) -> miette::Result<()> {
    if args.dirs.is_empty() {
        return Err(miette!("sweep merge: give the shards' folders to join"));
    }
    let manifests = args
        .dirs
        .iter()
        .map(|d| Manifest::read(d))
        .collect::<miette::Result<Vec<_>>>()?;
    let first = &manifests[0];
    for (m, dir) in manifests.iter().zip(&args.dirs).skip(1) {
        if let Some(why) = first.study.difference(&m.study) {
            return Err(miette!(
                help = "merge the shards of one sweep: the same model text, --grid, --set and \
                        --stop-time, each with its own --shard I/N",
                "{} and {} are shards of different sweeps: {why}",
                args.dirs[0].display(),
                dir.display()
            ));
        }
    }
    let out_real = std::fs::canonicalize(&args.out).ok();
    for dir in &args.dirs {
        if out_real.is_some() && std::fs::canonicalize(dir).ok() == out_real {
            return Err(miette!(
                help = "give the merged sweep a folder of its own",
                "--out {} is one of the folders to merge",
                args.out.display()
            ));
        }
    }

    // Every case once, from the folder that holds it.
    let total = first.study.cases;
    let mut slots: Vec<Option<(CaseResult, &Path)>> = vec![None; total];
    for (m, dir) in manifests.iter().zip(&args.dirs) {
        for c in &m.cases {
            if let Some((_, other)) = &slots[c.index] {
                return Err(miette!(
                    help = "each shard of a sweep is run once, with its own --shard I/N",
                    "case {} is in both {} and {}",
                    c.index,
                    other.display(),
                    dir.display()
                ));
            }
            slots[c.index] = Some((c.clone(), dir.as_path()));
        }
    }
    let missing: Vec<usize> = (0..total).filter(|&i| slots[i].is_none()).collect();
    if !missing.is_empty() && !args.partial {
        let shown: Vec<String> = missing.iter().take(10).map(|i| i.to_string()).collect();
        let more = if missing.len() > 10 { ", …" } else { "" };
        return Err(miette!(
            help = "run the missing shards, or merge what there is with --partial (the missing \
                    cases show as not run)",
            "{} of the sweep's {total} cases are in none of the folders: {}{more}",
            missing.len(),
            shown.join(", ")
        ));
    }

    let axes = first
        .study
        .parse_axes()
        .map_err(|e| miette!("{}: {e}", args.dirs[0].display()))?;
    let combos = super::cartesian(&axes);
    let lock = crate::outdir::lock(&args.out)?;
    crate::outdir::clean(&args.out, &lock);
    let mut cases = Vec::with_capacity(total);
    for (index, slot) in slots.into_iter().enumerate() {
        match slot {
            Some((case, from)) => {
                let source = from.join(&case.dir);
                if source.is_dir() {
                    link_or_copy_tree(&source, &args.out.join(&case.dir))?;
                }
                cases.push(case);
            }
            None => cases.push(CaseResult {
                index,
                dir: case_dir_name(index, &axes, &combos[index]),
                combo: combos[index].clone(),
                status: CaseStatus::NotRun,
                error: Some("not run: its shard was not merged".into()),
                values: super::CaseValues::missing(),
                hammer: false,
            }),
        }
    }
    let wall_s = manifests.iter().map(|m| m.wall_s).fold(0.0, f64::max);
    let ran = RanAs {
        how: format!(
            "{} merged shard folders (the longest shard's wall time)",
            manifests.len()
        ),
        wall_s,
    };
    let merged = Manifest {
        format: MANIFEST_FORMAT,
        percussim: env!("CARGO_PKG_VERSION").into(),
        model: first.model.clone(),
        study: first.study.clone(),
        shard: None,
        ran_as: ran.how.clone(),
        wall_s,
        cases,
    };
    merged.write(&args.out)?;
    let md = super::write_tables(&args.out, &merged.model, &axes, &merged.cases, &ran)?;
    if !args.quiet {
        print!("{md}");
        println!("\nresults: {}", args.out.display());
    }
    Ok(())
}

/// Puts the files of `from` under `to`: hard links where the file system allows (no second copy
/// of a long time series), copies otherwise. The lock file and symbolic links are left out.
fn link_or_copy_tree(from: &Path, to: &Path) -> miette::Result<()> {
    std::fs::create_dir_all(to).map_err(|e| miette!("cannot create {}: {e}", to.display()))?;
    let entries =
        std::fs::read_dir(from).map_err(|e| miette!("cannot read {}: {e}", from.display()))?;
    for entry in entries {
        let entry = entry.map_err(|e| miette!("cannot read {}: {e}", from.display()))?;
        let (source, target) = (entry.path(), to.join(entry.file_name()));
        let kind = entry
            .file_type()
            .map_err(|e| miette!("cannot read {}: {e}", source.display()))?;
        if kind.is_dir() {
            link_or_copy_tree(&source, &target)?;
        } else if kind.is_file() && entry.file_name() != crate::outdir::LOCK_FILE {
            let _ = std::fs::remove_file(&target);
            if std::fs::hard_link(&source, &target).is_err() {
                std::fs::copy(&source, &target).map_err(|e| {
                    miette!(
                        "cannot copy {} to {}: {e}",
                        source.display(),
                        target.display()
                    )
                })?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_take_every_nth_case() {
        let s: Shard = "1/3".parse().unwrap();
        assert_eq!(s, Shard { index: 1, count: 3 });
        assert_eq!(s.to_string(), "1/3");
        assert_eq!(selected(Some(s), 8), [1, 4, 7]);
        assert_eq!(selected(None, 3), [0, 1, 2]);
        assert!(selected(Some("4/5".parse().unwrap()), 3).is_empty());
        // The shards of a sweep together hold each case once.
        let mut all: Vec<usize> = (0..4)
            .flat_map(|i| selected(Some(Shard { index: i, count: 4 }), 11))
            .collect();
        all.sort();
        assert_eq!(all, (0..11).collect::<Vec<_>>());
        for bad in ["3/3", "1", "-1/2", "a/2", "0/0", "1/2/3"] {
            let e = bad.parse::<Shard>().unwrap_err();
            assert!(e.contains("expected I/N"), "{bad}: {e}");
        }
        assert!("0/10000000"
            .parse::<Shard>()
            .unwrap_err()
            .contains("at most"));
    }
}
