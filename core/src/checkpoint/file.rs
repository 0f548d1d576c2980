//! The restart file: a header and the saved state, with a checksum.
//!
//! Layout: the magic line `percussim-restart\n`, the format version (u32), the header length
//! (u32) and the header as JSON, the payload length (u64) and the payload (the bytes of a
//! saving [`StateVisitor`](super::StateVisitor)), then the CRC-32 of everything before it
//! (u32). All integers little-endian.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::CheckpointError;
use crate::results::write_atomically;

const MAGIC: &[u8] = b"percussim-restart\n";
const FORMAT_VERSION: u32 = 1;
/// The largest header accepted (it is a few hundred bytes).
const MAX_HEADER: u32 = 1 << 20;

/// The file name extension of restart files.
pub const RESTART_EXTENSION: &str = "restart";

/// What a restart file says about itself.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RestartHeader {
    /// The percussim version that wrote it.
    pub percussim_version: String,
    /// The model's name (its file, or the built-in model's name).
    pub model: String,
    /// A hash of the model's text as run (with `--set` applied, stop times left out): a restart
    /// of a changed model is told so.
    pub model_hash: String,
    /// What ran: `network`, `coupled` or `structure`.
    pub kind: String,
    /// Time of the saved state [s].
    pub time_s: f64,
    /// Steps taken to it (network steps, or structure steps of a structure-only run).
    pub steps: u64,
    /// Why it was written: `scheduled` (a `[restart]` time) or `interrupted` (Ctrl-C, SIGTERM).
    pub reason: String,
}

/// A restart file in memory.
#[derive(Clone, Debug)]
pub struct RestartFile {
    /// The header.
    pub header: RestartHeader,
    /// The saved state.
    pub payload: Vec<u8>,
}

impl RestartFile {
    /// Writes the file (atomically: under a temporary name, then renamed into place).
    pub fn write(&self, path: &Path) -> Result<(), CheckpointError> {
        let header = serde_json::to_vec(&self.header).unwrap_or_default();
        let mut bytes = Vec::with_capacity(MAGIC.len() + 20 + header.len() + self.payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&(header.len() as u32).to_le_bytes());
        bytes.extend_from_slice(&header);
        bytes.extend_from_slice(&(self.payload.len() as u64).to_le_bytes());
        bytes.extend_from_slice(&self.payload);
        let crc = crc32fast::hash(&bytes);
        bytes.extend_from_slice(&crc.to_le_bytes());
        write_atomically(path, |f| f.write_all(&bytes)).map_err(|source| CheckpointError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Reads a file written by [`RestartFile::write`]: refuses another kind of file, another
    /// format version, a cut or damaged file (by its length fields and checksum).
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io {
            path: name.clone(),
            source,
        })?;
        Self::parse(&bytes).map_err(|message| CheckpointError::Format {
            path: name,
            message,
        })
    }

    fn parse(bytes: &[u8]) -> Result<Self, String> {
        let rest = bytes
            .strip_prefix(MAGIC)
            .ok_or("not a percussim restart file")?;
        let u32_at = |b: &[u8], at: usize| -> Result<u32, String> {
            b.get(at..at + 4)
                .map(|s| u32::from_le_bytes(s.try_into().unwrap_or([0; 4])))
                .ok_or_else(|| "the file is cut short".to_string())
        };
        let version = u32_at(rest, 0)?;
        if version != FORMAT_VERSION {
            return Err(format!(
                "restart format {version}; this percussim reads format {FORMAT_VERSION}"
            ));
        }
        let hlen = u32_at(rest, 4)?;
        if hlen > MAX_HEADER {
            return Err("a damaged header".into());
        }
        let h_end = 8 + hlen as usize;
        let header_bytes = rest.get(8..h_end).ok_or("the file is cut short")?;
        let plen = rest
            .get(h_end..h_end + 8)
            .map(|s| u64::from_le_bytes(s.try_into().unwrap_or([0; 8])))
            .ok_or("the file is cut short")?;
        let p_start = h_end + 8;
        let p_end = (p_start as u64)
            .checked_add(plen)
            .filter(|&e| e + 4 == rest.len() as u64)
            .ok_or_else(|| {
                format!(
                    "the file is {} bytes long where its header promises {} (cut short or damaged)",
                    bytes.len(),
                    (MAGIC.len() + p_start) as u64 + plen + 4
                )
            })? as usize;
        let crc = u32_at(rest, p_end)?;
        if crc32fast::hash(&bytes[..MAGIC.len() + p_end]) != crc {
            return Err("the checksum does not match (the file is damaged)".into());
        }
        let header: RestartHeader =
            serde_json::from_slice(header_bytes).map_err(|e| format!("its header: {e}"))?;
        Ok(RestartFile {
            header,
            payload: rest[p_start..p_end].to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> RestartFile {
        RestartFile {
            header: RestartHeader {
                percussim_version: "0".into(),
                model: "m.toml".into(),
                model_hash: "abc".into(),
                kind: "network".into(),
                time_s: 0.25,
                steps: 10,
                reason: "scheduled".into(),
            },
            payload: (0..=255u8).collect(),
        }
    }

    #[test]
    fn a_written_file_reads_back_and_a_damaged_one_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.restart");
        sample().write(&path).unwrap();
        let back = RestartFile::read(&path).unwrap();
        assert_eq!(back.header, sample().header);
        assert_eq!(back.payload, sample().payload);

        let bytes = std::fs::read(&path).unwrap();
        let mut flipped = bytes.clone();
        flipped[bytes.len() - 20] ^= 1;
        std::fs::write(&path, &flipped).unwrap();
        let e = RestartFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("checksum"), "{e}");
        std::fs::write(&path, &bytes[..bytes.len() - 7]).unwrap();
        let e = RestartFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("cut short"), "{e}");
        std::fs::write(&path, b"time_s,x\n0,1\n").unwrap();
        let e = RestartFile::read(&path).unwrap_err().to_string();
        assert!(e.contains("not a percussim restart file"), "{e}");
    }
}
