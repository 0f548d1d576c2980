//! Restart files: the whole state of a run (network, structure, coupling, observers, the
//! recording so far), written at chosen times and on Ctrl-C, read back to continue the run bit
//! for bit (book: model-files.md#restart-files).
//!
//! Every stateful part of a run has one method that both saves and restores it through a
//! [`StateVisitor`]: the same list of fields, in the same order, serves both directions, so the
//! two cannot drift apart. A visitor that saves appends the values' bytes (little-endian, `f64`
//! bit for bit) to a buffer; one that restores reads them back in that order and checks every
//! length and section name against the model it restores into. [`RestartFile`] wraps the
//! buffer with a header (format version, model, time, step) and a CRC-32 of the payload.

mod file;
mod plan;

pub use file::{RestartFile, RestartHeader, RESTART_EXTENSION};
pub use plan::{resolve_restart_path, RestartPlan, RestartSection, MAX_RESTART_FILES};

/// Why a restart file cannot be read or does not fit the model.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the system said.
        source: std::io::Error,
    },
    /// The file is not a restart file, is of another format version, or is damaged.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// The state in the file does not fit the model (another mesh, other components).
    #[error("the restart state does not fit this model: {0}")]
    Mismatch(String),
    /// A part of the run cannot save its state (a plugin component without restart support).
    #[error("{0} cannot be saved in a restart file (it has no restart support)")]
    Unsupported(String),
}

/// Returned by the default `checkpoint` methods: this part of a run cannot be saved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NotCheckpointable;

/// Saves or restores state values in a fixed order (see the module documentation).
///
/// Saving never fails. Restoring stops at the first mismatch (a length, a section name, the end
/// of the data): the values from there on are left as they are, and [`StateVisitor::finish`]
/// returns what went wrong.
pub struct StateVisitor<'a> {
    mode: Mode<'a>,
    error: Option<String>,
    section: String,
}

enum Mode<'a> {
    Save(&'a mut Vec<u8>),
    Restore { data: &'a [u8], pos: usize },
}

impl<'a> StateVisitor<'a> {
    /// A visitor that appends the state to `buffer`.
    pub fn saving(buffer: &'a mut Vec<u8>) -> Self {
        StateVisitor {
            mode: Mode::Save(buffer),
            error: None,
            section: String::new(),
        }
    }

    /// A visitor that restores the state saved in `data`.
    pub fn restoring(data: &'a [u8]) -> Self {
        StateVisitor {
            mode: Mode::Restore { data, pos: 0 },
            error: None,
            section: String::new(),
        }
    }

    /// True when restoring (a part that rebuilds caches after a restore checks it).
    pub fn is_restoring(&self) -> bool {
        matches!(self.mode, Mode::Restore { .. })
    }

    /// True once a restore has failed.
    pub fn failed(&self) -> bool {
        self.error.is_some()
    }

    /// Marks the start of a named part (`component 'vA'`, `structure nodes`): saved as a tag and
    /// checked on restore, so that a state that does not fit names where it stops fitting.
    pub fn section(&mut self, name: &str) {
        let mut n = name.len() as u64;
        self.u64(&mut n);
        match &mut self.mode {
            Mode::Save(buf) => buf.extend_from_slice(name.as_bytes()),
            Mode::Restore { data, pos } => {
                if self.error.is_some() {
                    return;
                }
                let n = n as usize;
                let found = data.get(*pos..pos.saturating_add(n));
                match found {
                    Some(b) if b == name.as_bytes() => *pos += n,
                    Some(b) => {
                        let found = String::from_utf8_lossy(b).into_owned();
                        self.error = Some(format!(
                            "the file has {found} where the model has {name} (after {})",
                            self.where_()
                        ));
                    }
                    None => self.error = Some(format!("the file ends before {name}")),
                }
            }
        }
        self.section = name.to_string();
    }

    fn where_(&self) -> String {
        if self.section.is_empty() {
            "the start".into()
        } else {
            self.section.clone()
        }
    }

    /// Records a failure of the part being restored (its own consistency check).
    pub fn fail(&mut self, message: impl Into<String>) {
        if self.error.is_none() {
            self.error = Some(format!("{}: {}", self.where_(), message.into()));
        }
    }

    /// `N` raw bytes.
    fn raw<const N: usize>(&mut self, v: &mut [u8; N]) {
        match &mut self.mode {
            Mode::Save(buf) => buf.extend_from_slice(v),
            Mode::Restore { data, pos } => {
                if self.error.is_some() {
                    return;
                }
                match data.get(*pos..*pos + N) {
                    Some(b) => {
                        v.copy_from_slice(b);
                        *pos += N;
                    }
                    None => {
                        self.error = Some(format!("the file ends inside {}", self.where_()));
                    }
                }
            }
        }
    }

    /// A real number (bit for bit, NaN and signed zero included).
    pub fn f64(&mut self, v: &mut f64) {
        let mut b = v.to_le_bytes();
        self.raw(&mut b);
        *v = f64::from_le_bytes(b);
    }

    /// An unsigned integer.
    pub fn u64(&mut self, v: &mut u64) {
        let mut b = v.to_le_bytes();
        self.raw(&mut b);
        *v = u64::from_le_bytes(b);
    }

    /// An index or count (saved as 64 bits).
    pub fn usize(&mut self, v: &mut usize) {
        let mut x = *v as u64;
        self.u64(&mut x);
        match usize::try_from(x) {
            Ok(x) => *v = x,
            Err(_) => self.fail(format!("{x} does not fit an index")),
        }
    }

    /// A 32-bit unsigned integer.
    pub fn u32(&mut self, v: &mut u32) {
        let mut b = v.to_le_bytes();
        self.raw(&mut b);
        *v = u32::from_le_bytes(b);
    }

    /// A flag.
    pub fn bool(&mut self, v: &mut bool) {
        let mut b = [*v as u8];
        self.raw(&mut b);
        match b[0] {
            0 => *v = false,
            1 => *v = true,
            x => self.fail(format!("a flag reads {x}")),
        }
    }

    /// Checks that a fixed-size array has the length it had when saved.
    fn length(&mut self, n: usize) -> bool {
        let mut saved = n as u64;
        self.u64(&mut saved);
        if self.error.is_none() && saved != n as u64 {
            self.fail(format!(
                "{saved} values in the file, {n} in the model (another mesh or model?)"
            ));
        }
        self.error.is_none()
    }

    /// A slice of reals whose length the model fixes (node fields, element stresses).
    pub fn f64s(&mut self, v: &mut [f64]) {
        if !self.length(v.len()) {
            return;
        }
        match &mut self.mode {
            Mode::Save(buf) => {
                buf.reserve(8 * v.len());
                for x in v.iter() {
                    buf.extend_from_slice(&x.to_le_bytes());
                }
            }
            Mode::Restore { data, pos } => {
                let n = 8 * v.len();
                match data.get(*pos..pos.saturating_add(n)) {
                    Some(b) => {
                        for (x, c) in v.iter_mut().zip(b.chunks_exact(8)) {
                            *x = f64::from_le_bytes(c.try_into().unwrap_or([0; 8]));
                        }
                        *pos += n;
                    }
                    None => {
                        self.error = Some(format!("the file ends inside {}", self.where_()));
                    }
                }
            }
        }
    }

    /// A slice of fixed-size real arrays (`[f64; 3]` positions, `[f64; 6]` stresses).
    pub fn f64_arrays<const N: usize>(&mut self, v: &mut [[f64; N]]) {
        self.f64s(v.as_flattened_mut());
    }

    /// A slice of 32-bit integers whose length the model fixes.
    pub fn u32s(&mut self, v: &mut [u32]) {
        if !self.length(v.len()) {
            return;
        }
        for x in v.iter_mut() {
            self.u32(x);
        }
    }

    /// A growing list of reals (a wear history, recorded rows): its length comes from the file,
    /// checked against the bytes left before anything is allocated.
    pub fn vec_f64(&mut self, v: &mut Vec<f64>) {
        let mut n = v.len() as u64;
        self.u64(&mut n);
        if self.is_restoring() {
            if !self.room_for(n, 8) {
                return;
            }
            v.clear();
            v.resize(n as usize, 0.0);
        }
        // The length is known now; the values follow without a second length.
        for x in v.iter_mut() {
            self.f64(x);
        }
    }

    /// A growing list of items, each visited by `each`; restored items start as `T::default()`.
    /// `min_bytes` is the least an item takes in the file (the bound on the count before any
    /// allocation).
    pub fn vec_with<T: Default>(
        &mut self,
        v: &mut Vec<T>,
        min_bytes: u64,
        mut each: impl FnMut(&mut Self, &mut T),
    ) {
        let mut n = v.len() as u64;
        self.u64(&mut n);
        if self.is_restoring() {
            if !self.room_for(n, min_bytes.max(1)) {
                return;
            }
            v.clear();
            v.resize_with(n as usize, T::default);
        }
        for x in v.iter_mut() {
            if self.failed() {
                return;
            }
            each(self, x);
        }
    }

    /// An optional value: `make` builds the value a restore fills when the file has one.
    pub fn option_with<T>(
        &mut self,
        v: &mut Option<T>,
        make: impl FnOnce() -> T,
        each: impl FnOnce(&mut Self, &mut T),
    ) {
        let mut some = v.is_some();
        self.bool(&mut some);
        if self.is_restoring() {
            if self.failed() {
                return;
            }
            if !some {
                *v = None;
                return;
            }
            if v.is_none() {
                *v = Some(make());
            }
        }
        if let Some(x) = v.as_mut() {
            each(self, x);
        }
    }

    /// True when `n` items of at least `bytes` each can still be in the data.
    fn room_for(&mut self, n: u64, bytes: u64) -> bool {
        if self.error.is_some() {
            return false;
        }
        if let Mode::Restore { data, pos } = &self.mode {
            let left = (data.len() - *pos) as u64;
            if n.saturating_mul(bytes) > left {
                self.fail(format!(
                    "{n} items do not fit in the {left} bytes left (a damaged file?)"
                ));
                return false;
            }
        }
        true
    }

    /// Ends a save (`Ok`) or a restore: the first mismatch, or data left over.
    pub fn finish(self) -> Result<(), CheckpointError> {
        if let Some(e) = self.error {
            return Err(CheckpointError::Mismatch(e));
        }
        if let Mode::Restore { data, pos } = self.mode {
            if pos != data.len() {
                return Err(CheckpointError::Mismatch(format!(
                    "{} bytes left after the last part ({}): the file holds more than this model",
                    data.len() - pos,
                    self.section
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Default, Debug, PartialEq)]
    struct Item {
        a: f64,
        list: Vec<f64>,
    }

    fn visit(s: &mut StateVisitor, x: &mut f64, arr: &mut [[f64; 3]], items: &mut Vec<Item>) {
        s.section("part one");
        s.f64(x);
        s.f64_arrays(arr);
        s.section("part two");
        s.vec_with(items, 16, |s, it| {
            s.f64(&mut it.a);
            s.vec_f64(&mut it.list);
        });
    }

    #[test]
    fn a_restore_reads_back_every_bit() {
        let mut x = -0.0f64;
        let mut arr = vec![[1.0, f64::NAN, 1e-310]; 2];
        let mut items = vec![
            Item {
                a: 0.1 + 0.2,
                list: vec![f64::INFINITY, 3.0],
            },
            Item::default(),
        ];
        let mut buf = Vec::new();
        let mut s = StateVisitor::saving(&mut buf);
        visit(&mut s, &mut x, &mut arr, &mut items);
        s.finish().unwrap();

        let (mut x2, mut arr2, mut items2) = (1.0, vec![[0.0; 3]; 2], Vec::new());
        let mut r = StateVisitor::restoring(&buf);
        visit(&mut r, &mut x2, &mut arr2, &mut items2);
        r.finish().unwrap();
        assert_eq!(x2.to_bits(), x.to_bits());
        let bits = |a: &[[f64; 3]]| a.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&arr2), bits(&arr));
        assert_eq!(items2, items);
    }

    #[test]
    fn a_state_of_another_size_or_a_cut_file_is_refused_naming_the_part() {
        let mut buf = Vec::new();
        let mut s = StateVisitor::saving(&mut buf);
        visit(&mut s, &mut 1.0, &mut [[0.0; 3]; 4], &mut Vec::new());
        s.finish().unwrap();

        let mut r = StateVisitor::restoring(&buf);
        visit(&mut r, &mut 0.0, &mut [[0.0; 3]; 3], &mut Vec::new());
        let e = r.finish().unwrap_err().to_string();
        assert!(e.contains("12 values in the file, 9 in the model"), "{e}");
        assert!(e.contains("part one"), "{e}");

        let cut = &buf[..buf.len() - 5];
        let mut r = StateVisitor::restoring(cut);
        visit(&mut r, &mut 0.0, &mut [[0.0; 3]; 4], &mut Vec::new());
        let e = r.finish().unwrap_err().to_string();
        assert!(e.contains("ends"), "{e}");

        // A count that cannot be in the file is refused before anything is allocated.
        let mut buf = Vec::new();
        let mut s = StateVisitor::saving(&mut buf);
        s.u64(&mut (u64::MAX / 2));
        let mut r = StateVisitor::restoring(&buf);
        let mut v = Vec::new();
        r.vec_f64(&mut v);
        assert!(r.finish().unwrap_err().to_string().contains("do not fit"));
        assert!(v.is_empty());
    }
}
