//! Results I/O: `timeseries.csv` and `summary.json`.

use std::io::Write;
use std::path::Path;

use crate::network::Recording;

/// Writes a recording as CSV with a header row (`time_s,comp.variable,...`).
pub fn write_timeseries_csv(path: &Path, recording: &Recording) -> std::io::Result<()> {
    let file = std::fs::File::create(path)?;
    let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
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
    w.flush()?;
    Ok(())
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

/// Writes a JSON value, pretty-printed.
pub fn write_json(path: &Path, value: &serde_json::Value) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    serde_json::to_writer_pretty(&mut f, value)?;
    writeln!(f)?;
    Ok(())
}
