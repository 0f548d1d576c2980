//! The results folder: one run at a time ([`lock`]), and no outputs of an earlier run left
//! beside the new ones ([`clean`]).
//!
//! The lock is an exclusive lock on `DIR/.percussim.lock` (which holds the owner's process id),
//! held until the command ends; a second run into the folder is refused with the folder and that
//! process id. Cleaning removes only what percussim writes — its file names and patterns, in a
//! folder that a percussim run has used (the lock file is there, or its `summary.json` is one of
//! ours) — never other files; a folder left empty is removed.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

use miette::miette;
use percussim_core::results::TEMP_PREFIX;

/// Name of the lock file in a results folder.
pub const LOCK_FILE: &str = ".percussim.lock";

/// The top-level files a run or a sweep writes into its folder.
const TOP_FILES: &[&str] = &[
    "timeseries.csv",
    "summary.json",
    "sweep.csv",
    "sweep.md",
    "sweep.json",
    "sweep_power.png",
];

/// The exclusive lock of a results folder, released when dropped (or when the process ends).
#[derive(Debug)]
pub struct OutputLock {
    _file: File,
    /// The lock file was there before: a percussim run has used the folder.
    used_before: bool,
}

/// Creates `dir` if needed and takes its lock. Fails when another process holds it, naming the
/// folder and that process.
pub fn lock(dir: &Path) -> miette::Result<OutputLock> {
    std::fs::create_dir_all(dir).map_err(|e| miette!("cannot create {}: {e}", dir.display()))?;
    let path = dir.join(LOCK_FILE);
    let used_before = path.is_file();
    let mut file = OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)
        .map_err(|e| miette!("cannot open {}: {e}", path.display()))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(TryLockError::WouldBlock) => {
            let mut owner = String::new();
            let _ = file.read_to_string(&mut owner);
            let owner = match owner.trim() {
                "" => "another process".to_string(),
                pid => format!("process {pid}"),
            };
            return Err(miette!(
                help = "wait for it to end, or give another --out",
                "{} is in use by another percussim run ({owner})",
                dir.display()
            ));
        }
        Err(TryLockError::Error(e)) => {
            return Err(miette!("cannot lock {}: {e}", path.display()));
        }
    }
    // Ours now: say who holds it.
    let pid = std::process::id().to_string();
    file.set_len(0)
        .and_then(|_| file.rewind())
        .and_then(|_| file.write_all(pid.as_bytes()))
        .map_err(|e| miette!("cannot write {}: {e}", path.display()))?;
    Ok(OutputLock {
        _file: file,
        used_before,
    })
}

/// True when `dir` holds the results of a percussim run: a lock file, or a `summary.json` of
/// ours (an object with `"model"` and `"status"`).
fn is_results_folder(dir: &Path) -> bool {
    dir.join(LOCK_FILE).is_file() || has_our_summary(dir)
}

fn has_our_summary(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|s| s.get("model").is_some() && s.get("status").is_some())
}

/// A plot file name `percussim run` or `percussim plot` writes.
fn is_plot(name: &str) -> bool {
    crate::commands::plot::PLOT_FILES.contains(&name)
        || is_radiation_plot(name)
        || is_wear_map_plot(name)
}

/// The unrolled wear map of a contact with a wear law, `wear_map_<contact>[_b].png`.
pub fn is_wear_map_plot(name: &str) -> bool {
    name.starts_with("wear_map_") && name.ends_with(".png")
}

/// The band-spectrum plot of a `"radiation"` history, `erp_<name>.png`.
pub fn is_radiation_plot(name: &str) -> bool {
    name.starts_with("erp_") && name.ends_with(".png")
}

/// A file name in `structure/` that the structure writer makes.
fn is_structure_file(name: &str) -> bool {
    let frame = name
        .strip_prefix("frame_")
        .and_then(|n| n.strip_suffix(".vtu"))
        .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()));
    let wear = name.starts_with("wear_") && name.ends_with(".csv");
    let bands = name.starts_with("erp_") && name.ends_with("_bands.csv");
    frame
        || wear
        || bands
        || matches!(
            name,
            "history.csv" | "energy.csv" | "energy_report.txt" | "gaps.csv" | "structure.pvd"
        )
}

/// A restart file of a run, `restart_<12 digits>.restart`.
fn is_restart_file(name: &str) -> bool {
    name.strip_prefix("restart_")
        .and_then(|n| n.strip_suffix(".restart"))
        .is_some_and(|n| n.len() == 12 && n.bytes().all(|b| b.is_ascii_digit()))
}

/// A sweep's case folder name, `case_NNN…`.
fn is_case_dir(name: &str) -> bool {
    name.strip_prefix("case_").is_some_and(|rest| {
        let digits = rest.bytes().take_while(u8::is_ascii_digit).count();
        digits >= 3 && (rest.len() == digits || rest.as_bytes()[digits] == b'_')
    })
}

/// Removes the files of `dir` that `keep` accepts by name (and percussim's temporary files),
/// then `dir` itself if it is left empty.
fn remove_files(dir: &Path, keep: impl Fn(&str) -> bool, removed: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        if is_file
            && (keep(&name) || name.starts_with(TEMP_PREFIX))
            && std::fs::remove_file(entry.path()).is_ok()
        {
            removed.push(entry.path());
        }
    }
    // Fails, as it should, when anything else is left in it.
    let _ = std::fs::remove_dir(dir);
}

/// Removes from `dir` the outputs of an earlier percussim run or sweep — `timeseries.csv`,
/// `summary.json`, the sweep tables, `plots/*.png` of ours, `structure/`'s files, the sweep's case
/// folders and leftover temporary files — so that what the new run writes stands alone. Does
/// nothing in a folder no percussim run has used. `lock` is the folder's lock. Returns what it
/// removed.
pub fn clean(dir: &Path, lock: &OutputLock) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    if lock.used_before || has_our_summary(dir) {
        clean_folder(dir, &mut removed);
    }
    removed
}

fn clean_folder(dir: &Path, removed: &mut Vec<PathBuf>) {
    remove_files(&dir.join("plots"), is_plot, removed);
    remove_files(&dir.join("structure"), is_structure_file, removed);
    remove_files(&dir.join("restart"), is_restart_file, removed);
    if let Ok(entries) = std::fs::read_dir(dir) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let path = entry.path();
            if entry.file_type().is_ok_and(|t| t.is_dir())
                && is_case_dir(&name)
                && is_results_folder(&path)
            {
                // A case folder of an earlier sweep: its own lock file goes with it.
                clean_folder(&path, removed);
                remove_files(&path, |n| n == LOCK_FILE, removed);
            }
        }
    }
    for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if entry.file_type().is_ok_and(|t| t.is_file())
            && (TOP_FILES.contains(&name.as_str()) || name.starts_with(TEMP_PREFIX))
            && std::fs::remove_file(entry.path()).is_ok()
        {
            removed.push(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_of_ours() {
        assert!(is_case_dir("case_000"));
        assert!(is_case_dir("case_012_p=1e5"));
        assert!(is_case_dir("case_1234_x=1"));
        assert!(!is_case_dir("case_01_p=1"));
        assert!(!is_case_dir("case_abc"));
        assert!(!is_case_dir("mycase_000"));
        assert!(is_structure_file("frame_00012.vtu"));
        assert!(is_restart_file("restart_000000004000.restart"));
        assert!(!is_restart_file("restart_4000.restart"));
        assert!(!is_restart_file("my_restart_000000004000.restart"));
        assert!(!is_structure_file("frame_.vtu"));
        assert!(!is_structure_file("frame_x.vtu"));
        assert!(is_structure_file("wear_sliding.csv"));
        assert!(!is_structure_file("notes.txt"));
        assert!(is_plot("piston.png"));
        assert!(!is_plot("my.png"));
    }
}
