//! Results I/O: `timeseries.csv` and `summary.json`, and [`AtomicFile`], the way every output
//! file is written: under a temporary name in its folder, renamed into place when complete.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::network::Recording;

/// Prefix of the temporary files outputs are written to before they are renamed into place
/// ([`AtomicFile`]). A process killed part way may leave one behind; the next run into the folder
/// removes it.
pub const TEMP_PREFIX: &str = ".percussim-tmp-";

/// `e` with `path` in its message (the kind kept): every I/O error names its file.
pub fn io_error_at(path: &Path, e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// A file written under a temporary name in the folder of its path (`.percussim-tmp-*` with the
/// same extension) and renamed to its path by [`AtomicFile::commit`]: a reader never sees half a
/// file, and until the commit a file already at the path (an earlier run's) stays as it was.
/// Dropped without a commit, the temporary file is removed. I/O errors name the path.
pub struct AtomicFile {
    path: PathBuf,
    file: BufWriter<tempfile::NamedTempFile>,
}

impl AtomicFile {
    /// Starts the file that will be `path`.
    pub fn create(path: &Path) -> std::io::Result<Self> {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let suffix = path
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let file = tempfile::Builder::new()
            .prefix(TEMP_PREFIX)
            .suffix(&suffix)
            .tempfile_in(dir)
            .map_err(|e| io_error_at(path, e))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            file: BufWriter::new(file),
        })
    }

    /// The path the file will have.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes the file and renames it to its path (replacing what was there).
    pub fn commit(self) -> std::io::Result<()> {
        let path = self.path;
        let file = self
            .file
            .into_inner()
            .map_err(|e| io_error_at(&path, e.into_error()))?;
        file.persist(&path)
            .map_err(|e| io_error_at(&path, e.error))?;
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf).map_err(|e| io_error_at(&self.path, e))
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush().map_err(|e| io_error_at(&self.path, e))
    }
}

/// Writes the file at `path` through an [`AtomicFile`]: `write` fills it, then it is renamed
/// into place (nothing is replaced when `write` fails).
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut AtomicFile) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let mut file = AtomicFile::create(path)?;
    write(&mut file)?;
    file.commit()
}

/// Writes a recording as CSV with a header row (`time_s,comp.variable,...`), atomically
/// ([`AtomicFile`]).
pub fn write_timeseries_csv(path: &Path, recording: &Recording) -> std::io::Result<()> {
    let file = AtomicFile::create(path)?;
    let mut w = csv::Writer::from_writer(file);
    w.write_record(&recording.names)?;
    let width = recording.names.len();
    if width > 0 {
        // ryu: the shortest representation that reads back to the same f64, without allocation.
        let mut buf = ryu::Buffer::new();
        for row in recording.data.chunks_exact(width) {
            for v in row {
                w.write_field(if v.is_finite() {
                    buf.format_finite(*v)
                } else if v.is_nan() {
                    "NaN"
                } else if *v > 0.0 {
                    "inf"
                } else {
                    "-inf"
                })?;
            }
            w.write_record(None::<&[u8]>)?;
        }
    }
    // `into_inner` flushes; the file is complete when it is renamed into place.
    w.into_inner()
        .map_err(|e| io_error_at(path, e.into_error()))?
        .commit()
}

/// Reads a CSV written by [`write_timeseries_csv`].
pub fn read_timeseries_csv(path: &Path) -> Result<Recording, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let names: Vec<String> = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(String::from)
        .collect();
    let mut data = Vec::new();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        for field in rec.iter() {
            data.push(
                field
                    .trim()
                    .parse::<f64>()
                    .map_err(|e| format!("{} row {}: {e}", path.display(), i + 2))?,
            );
        }
    }
    Ok(Recording { names, data })
}

/// Writes a JSON value, pretty-printed, atomically ([`AtomicFile`]).
pub fn write_json(path: &Path, value: &serde_json::Value) -> std::io::Result<()> {
    write_atomically(path, |f| {
        serde_json::to_writer_pretty(&mut *f, value).map_err(|e| io_error_at(path, e.into()))?;
        writeln!(f)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_atomic_file_replaces_its_path_only_when_committed() {
        let dir = std::env::temp_dir().join(format!("percussim-atomic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("data.csv");
        std::fs::write(&path, "old\n").unwrap();
        let mut f = AtomicFile::create(&path).unwrap();
        f.write_all(b"new, half").unwrap();
        f.flush().unwrap();
        // While it is written, the old file is whole and the new one is under another name.
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        let names = || -> Vec<String> {
            let mut v: Vec<String> = std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        };
        let during = names();
        assert_eq!(during.len(), 2, "{during:?}");
        assert!(during[0].starts_with(TEMP_PREFIX) && during[0].ends_with(".csv"));
        drop(f);
        assert_eq!(names(), ["data.csv"], "dropped: the temporary file is gone");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old\n");
        write_atomically(&path, |f| f.write_all(b"new\n")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new\n");
        assert_eq!(names(), ["data.csv"]);
        // An error names the file.
        let e = AtomicFile::create(&dir.join("no/such/dir/x.csv"))
            .map(|_| ())
            .unwrap_err();
        assert!(e.to_string().contains("no/such/dir/x.csv"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
