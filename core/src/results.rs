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
    let mut w = csv::Writer::from_writer(AtomicFile::create(path)?);
    w.write_record(&recording.names)?;
    write_rows(&mut w, recording.names.len(), &recording.data)?;
    // `into_inner` flushes; the file is complete when it is renamed into place.
    w.into_inner()
        .map_err(|e| io_error_at(path, e.into_error()))?
        .commit()
}

/// Writes the rows of `data`, `width` values each, as CSV records.
fn write_rows<W: Write>(w: &mut csv::Writer<W>, width: usize, data: &[f64]) -> std::io::Result<()> {
    if width == 0 {
        return Ok(());
    }
    // ryu: the shortest representation that reads back to the same f64, without allocation.
    let mut buf = ryu::Buffer::new();
    for row in data.chunks_exact(width) {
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
    Ok(())
}

/// Values per block a [`TimeseriesStream`] writes at a time (1 MiB of rows).
pub const STREAM_BLOCK_VALUES: usize = 1 << 17;

/// `timeseries.csv` written while the run goes on: a recorder hands over blocks of rows
/// ([`TimeseriesStream::write_block`]) that a writer thread formats and appends, so a long run
/// keeps only a block or two of rows in memory. The blocks circulate between the two threads:
/// none is allocated after [`TimeseriesStream::open`]. The file is an [`AtomicFile`], renamed
/// into place by [`TimeseriesStream::finish`] (a process killed part way leaves a temporary
/// file, which the next run into the folder removes). Rows come out exactly as
/// [`write_timeseries_csv`] writes them.
pub struct TimeseriesStream {
    path: PathBuf,
    full: Option<std::sync::mpsc::SyncSender<Vec<f64>>>,
    free: std::sync::mpsc::Receiver<Vec<f64>>,
    writer: Option<std::thread::JoinHandle<std::io::Result<()>>>,
    /// Set by [`TimeseriesStream::finish`]: the writer renames the file into place only then.
    finished: std::sync::Arc<std::sync::atomic::AtomicBool>,
    rows_before: u64,
}

impl std::fmt::Debug for TimeseriesStream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TimeseriesStream")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// Blocks in circulation: one filling, one being written, one spare.
const STREAM_BLOCKS: usize = 3;

impl TimeseriesStream {
    /// Starts the file `path` with the header `names` and, for a continued run, the first
    /// `rows` data rows of the file `earlier` copied byte for byte (`earlier` must have the same
    /// header and at least that many complete rows). Blocks hold `block_values` values.
    pub fn open(
        path: &Path,
        names: &[String],
        earlier: Option<(&Path, u64)>,
        block_values: usize,
    ) -> std::io::Result<Self> {
        let mut file = AtomicFile::create(path)?;
        let mut header = csv::Writer::from_writer(Vec::new());
        header.write_record(names)?;
        let header = header.into_inner().map_err(|e| e.into_error())?;
        let mut rows_before = 0;
        match earlier {
            Some((from, rows)) => {
                copy_rows(from, &header, rows, &mut file)?;
                rows_before = rows;
            }
            None => file.write_all(&header)?,
        }
        let (full_tx, full_rx) = std::sync::mpsc::sync_channel::<Vec<f64>>(STREAM_BLOCKS);
        let (free_tx, free_rx) = std::sync::mpsc::sync_channel::<Vec<f64>>(STREAM_BLOCKS);
        for _ in 0..STREAM_BLOCKS {
            free_tx
                .send(Vec::with_capacity(block_values))
                .expect("the receiver is here");
        }
        let width = names.len();
        let thread_path = path.to_path_buf();
        let finished = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let commit = finished.clone();
        let writer = std::thread::Builder::new()
            .name("timeseries.csv".into())
            .spawn(move || -> std::io::Result<()> {
                let mut w = csv::Writer::from_writer(file);
                for mut block in full_rx {
                    write_rows(&mut w, width, &block)?;
                    block.clear();
                    // The recorder may have finished and gone: then the block is not needed.
                    let _ = free_tx.send(block);
                }
                let file = w
                    .into_inner()
                    .map_err(|e| io_error_at(&thread_path, e.into_error()))?;
                // Dropped unfinished (a panic, an early return): the temporary file goes.
                if commit.load(std::sync::atomic::Ordering::Acquire) {
                    file.commit()?;
                }
                Ok(())
            })
            .map_err(|e| io_error_at(path, e))?;
        Ok(TimeseriesStream {
            path: path.to_path_buf(),
            full: Some(full_tx),
            free: free_rx,
            writer: Some(writer),
            finished,
            rows_before,
        })
    }

    /// The rows copied from the earlier run's file.
    pub fn rows_before(&self) -> u64 {
        self.rows_before
    }

    /// Hands `block` (whole rows) to the writer and puts an empty block of the same capacity in
    /// its place (waiting while the writer is two blocks behind). False when the writer has
    /// stopped (the block is not taken): [`TimeseriesStream::finish`] tells why.
    pub fn write_block(&mut self, block: &mut Vec<f64>) -> bool {
        let (Some(full), Ok(empty)) = (self.full.as_ref(), self.free.recv()) else {
            return false;
        };
        full.send(std::mem::replace(block, empty)).is_ok()
    }

    /// Writes the rows of `last` (not taken), waits for the writer and renames the file into
    /// place. The error of a writer that failed (a full disk) names the file.
    pub fn finish(mut self, last: &[f64]) -> std::io::Result<()> {
        self.finished
            .store(true, std::sync::atomic::Ordering::Release);
        if let (Some(full), Ok(mut block)) = (self.full.take(), self.free.recv()) {
            block.extend_from_slice(last);
            let _ = full.send(block);
        }
        match self.writer.take().map(|w| w.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(std::io::Error::other(format!(
                "{}: the writer thread panicked",
                self.path.display()
            ))),
            None => Ok(()),
        }
    }
}

impl Drop for TimeseriesStream {
    fn drop(&mut self) {
        // Unfinished (`finish` not called): stop the writer; its file, uncommitted, is removed.
        self.full.take();
        if let Some(w) = self.writer.take() {
            let _ = w.join();
        }
    }
}

/// Copies the header and the first `rows` data rows of `from` to `to`; `from`'s header must be
/// `header` (the same columns) and it must hold that many complete rows.
fn copy_rows(from: &Path, header: &[u8], rows: u64, to: &mut impl Write) -> std::io::Result<()> {
    use std::io::BufRead;
    let f = std::fs::File::open(from).map_err(|e| io_error_at(from, e))?;
    let mut r = std::io::BufReader::new(f);
    let mut line = Vec::new();
    r.read_until(b'\n', &mut line)
        .map_err(|e| io_error_at(from, e))?;
    if line != header {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("{}: its columns are not this run's", from.display()),
        ));
    }
    to.write_all(&line)?;
    for k in 0..rows {
        line.clear();
        r.read_until(b'\n', &mut line)
            .map_err(|e| io_error_at(from, e))?;
        if line.last() != Some(&b'\n') {
            return Err(std::io::Error::new(
                std::io::ErrorKind::UnexpectedEof,
                format!(
                    "{}: holds {k} complete rows, not the {rows} before the restart",
                    from.display()
                ),
            ));
        }
        to.write_all(&line)?;
    }
    Ok(())
}

/// Reads the rows of a CSV written by [`write_timeseries_csv`] from time `from_s` on in bounded
/// memory, for plots: at most `2·max_rows` rows are held whatever the file's length. Whenever
/// that many are held, every other one is dropped and from then on only every second (fourth,
/// …) row is kept, so the rows kept are evenly spaced: every `stride`-th row from the first one
/// at or after `from_s`. Returns the rows and the stride (1: every row).
pub fn read_timeseries_csv_thinned(
    path: &Path,
    from_s: f64,
    max_rows: usize,
) -> Result<(Recording, usize), String> {
    let max_rows = max_rows.max(1);
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let names: Vec<String> = r
        .headers()
        .map_err(|e| format!("{}: {e}", path.display()))?
        .iter()
        .map(String::from)
        .collect();
    let columns = names.len().max(1);
    let mut data = Vec::new();
    let mut row = Vec::with_capacity(columns);
    let (mut stride, mut index) = (1usize, 0usize);
    for (i, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
        row.clear();
        for field in rec.iter() {
            row.push(
                field
                    .trim()
                    .parse::<f64>()
                    .map_err(|e| format!("{} row {}: {e}", path.display(), i + 2))?,
            );
        }
        // NaN times (never written) count as inside the window.
        if row.first().is_some_and(|&t| t < from_s) {
            continue;
        }
        if index.is_multiple_of(stride) {
            data.extend_from_slice(&row);
            if data.len() / columns >= 2 * max_rows {
                // Keep the rows at even positions: every (2·stride)-th from the first.
                let mut kept = 0;
                for k in (0..data.len() / columns).step_by(2) {
                    data.copy_within(k * columns..(k + 1) * columns, kept * columns);
                    kept += 1;
                }
                data.truncate(kept * columns);
                stride *= 2;
            }
        }
        index += 1;
    }
    Ok((
        Recording {
            names,
            data,
            streamed_rows: 0,
        },
        stride,
    ))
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

    /// The thinned reader keeps evenly spaced rows from the window's start, never more than
    /// twice the limit, and every row of a short file.
    #[test]
    fn thinned_reading_keeps_evenly_spaced_rows_in_bounded_memory() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut text = String::from("time_s,a.x\n");
        for i in 0..10_001 {
            text += &format!("{},{}\n", i as f64 * 1e-3, 2.0 * i as f64);
        }
        std::fs::write(&path, text).unwrap();
        let (rec, stride) = read_timeseries_csv_thinned(&path, f64::NEG_INFINITY, 20_000).unwrap();
        assert_eq!((rec.rows(), stride), (10_001, 1));
        let (rec, stride) = read_timeseries_csv_thinned(&path, f64::NEG_INFINITY, 1000).unwrap();
        // 10 001 rows: held 2000 → 1000 at stride 2, 4 at 2000 → …: stride 8 leaves 1251.
        assert_eq!(stride, 8);
        assert_eq!(rec.rows(), 1251);
        let a = rec.column(1);
        assert!(a
            .iter()
            .enumerate()
            .all(|(k, &v)| v == 2.0 * (8 * k) as f64));
        // From t = 9 s on: rows 9000 – 10 000, 1001 of them, at most 2·300 kept.
        let (rec, stride) = read_timeseries_csv_thinned(&path, 9.0 - 1e-9, 300).unwrap();
        assert_eq!(stride, 2);
        assert_eq!(rec.column(0)[0], 9.0);
        assert_eq!(rec.rows(), 501);
        assert!(rec.rows() <= 600);
    }

    /// A stream fed in blocks writes the file `write_timeseries_csv` writes, byte for byte; a
    /// continued stream copies the earlier rows and refuses a file that lacks them.
    #[test]
    fn a_stream_writes_what_the_whole_writer_writes() {
        let dir = tempfile::tempdir().unwrap();
        let names: Vec<String> = ["time_s", "a.p", "b.q"].map(String::from).into();
        let data: Vec<f64> = (0..30)
            .map(|i| match i % 3 {
                0 => i as f64 * 1e-6,
                1 => (i as f64).sqrt() * 1e5,
                _ => {
                    if i == 11 {
                        f64::NAN
                    } else {
                        -1.0 / i as f64
                    }
                }
            })
            .collect();
        let whole = dir.path().join("whole.csv");
        write_timeseries_csv(
            &whole,
            &Recording {
                names: names.clone(),
                data: data.clone(),
                streamed_rows: 0,
            },
        )
        .unwrap();
        let streamed = dir.path().join("streamed.csv");
        let mut stream = TimeseriesStream::open(&streamed, &names, None, 6).unwrap();
        for rows in data[..24].chunks(6) {
            let mut block = rows.to_vec();
            assert!(stream.write_block(&mut block));
            assert!(
                block.is_empty() && block.capacity() >= 6,
                "an empty block back"
            );
        }
        stream.finish(&data[24..]).unwrap();
        let expected = std::fs::read(&whole).unwrap();
        assert_eq!(std::fs::read(&streamed).unwrap(), expected);
        // Continued: 4 rows from the earlier file, then the rest.
        let continued = dir.path().join("continued.csv");
        let stream = TimeseriesStream::open(&continued, &names, Some((&whole, 4)), 6).unwrap();
        assert_eq!(stream.rows_before(), 4);
        stream.finish(&data[12..]).unwrap();
        assert_eq!(std::fs::read(&continued).unwrap(), expected);
        // The earlier file holds 10 rows, not 11; other columns are not this run's.
        let e = TimeseriesStream::open(&continued, &names, Some((&whole, 11)), 6).unwrap_err();
        assert!(
            e.to_string().contains("holds 10 complete rows, not the 11"),
            "{e}"
        );
        let other: Vec<String> = ["time_s", "a.p"].map(String::from).into();
        let e = TimeseriesStream::open(&continued, &other, Some((&whole, 1)), 6).unwrap_err();
        assert!(
            e.to_string().contains("its columns are not this run's"),
            "{e}"
        );
        // The failed opens left the finished file as it was and no temporary file.
        assert_eq!(std::fs::read(&continued).unwrap(), expected);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
        // A stream dropped unfinished leaves nothing (the earlier file at its path stays).
        let mut stream = TimeseriesStream::open(&continued, &names, None, 6).unwrap();
        assert!(stream.write_block(&mut data[..6].to_vec()));
        drop(stream);
        assert_eq!(std::fs::read(&continued).unwrap(), expected);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);
    }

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
