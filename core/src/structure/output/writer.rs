//! [`StructureWriter`]: the structure's result files, written from the state of a structure that
//! whoever steps it (the run driver, a network scheduler, an FMU, an MPI rank) shows it.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::results::{write_atomically, AtomicFile};

use super::super::error::StructureError;
use super::super::radiation::{power_level_db, RadiationSpectrum};
use super::super::solver::Structure;
use super::history::Channel;
use super::report::{energy_row, format_energy_report};
use super::{io, RunSettings, VtuOptions};

/// A CSV file being written, under a temporary name until [`Csv::commit`] renames it into place.
struct Csv {
    path: PathBuf,
    file: AtomicFile,
}

impl Csv {
    fn create(path: PathBuf, header: &str) -> Result<Self, StructureError> {
        let mut file = io(&path, AtomicFile::create(&path))?;
        io(&path, file.write_all(header.as_bytes()))?;
        Ok(Csv { path, file })
    }
    fn write(&mut self, row: &str) -> Result<(), StructureError> {
        io(&self.path, self.file.write_all(row.as_bytes()))
    }
    fn commit(self) -> Result<(), StructureError> {
        let path = self.path;
        io(&path, self.file.commit())
    }
}

/// What one [`StructureWriter::record`] wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Recorded {
    /// A history row (and the wear and gap rows).
    pub history: bool,
    /// An energy row (the run driver reports progress there).
    pub energy: bool,
    /// A VTU frame.
    pub frame: bool,
}

/// What [`StructureWriter::finish`] leaves behind.
#[derive(Clone, Debug, Default)]
pub struct WrittenFiles {
    /// Files written, relative to the output directory, in the order written.
    pub files: Vec<PathBuf>,
    /// Warnings raised while recording (hourglass energy above 10 % of a part's internal energy,
    /// the first time it happens).
    pub warnings: Vec<String>,
}

/// Writes a structure's results into `out_dir/structure/`: `frame_NNNNN.vtu` and
/// `structure.pvd`, `history.csv`, `energy.csv`, `energy_report.txt`; with wear laws
/// `wear_<contact>.csv` (time, max depth, worn area, worn volume) and with sealing gaps `gaps.csv`
/// (time, then `h_m, e_m, tilt_rad, overlap_m` per gap), both at the history rows.
///
/// [`open`](Self::open) creates the files and records the start state;
/// [`record`](Self::record), called after every step, writes the rows due at that step (counted
/// from the step at `open`): a history row every `history_interval_s`, a frame every
/// `output_interval_s`, an energy row about every 1/200 of `end_time_s` and at its step;
/// [`finish`](Self::finish) writes the final frame, the PVD collection and the energy report.
/// Recording reads the structure only: the gap rows carry the signals of the last
/// [`Structure::update_gaps`], so whoever steps the structure calls it before a record whose
/// [`history_due`](Self::history_due) is true.
pub struct StructureWriter {
    dir: PathBuf,
    channels: Vec<Channel>,
    history: Csv,
    energy: Csv,
    /// Per contact with a wear law: its index and file.
    wear: Vec<(usize, Csv)>,
    gaps: Option<Csv>,
    /// Per `"radiation"` history: its name and band accumulator, written at the end.
    spectra: Vec<(String, RadiationSpectrum)>,
    frames: Vec<(f64, String)>,
    vtu: VtuOptions,
    files: Vec<PathBuf>,
    row: String,
    /// Step count at `open`.
    steps0: u64,
    hist_every: u64,
    out_every: Option<u64>,
    energy_every: u64,
    total_steps: u64,
    hg_warned: bool,
    warnings: Vec<String>,
}

impl StructureWriter {
    /// Creates `out_dir/structure/` and its files for the structure `s` as it is now, and
    /// records its state (frame 0, the first history, wear and gap rows). Row intervals are
    /// whole numbers of the structure's current step. Errors: a non-positive `end_time_s`,
    /// unknown history names, files that cannot be created.
    pub fn open(
        s: &Structure,
        settings: &RunSettings,
        out_dir: &Path,
    ) -> Result<Self, StructureError> {
        let mut w = Self::create(s, settings, out_dir)?;
        w.write_start(s, true)?;
        Ok(w)
    }

    /// [`open`](Self::open) for a structure restored from a restart file part way through a
    /// run that started at step 0: rows and frames fall on the steps they fall on in an
    /// unsplit run, and the files begin with the restored state.
    pub fn resume(
        s: &Structure,
        settings: &RunSettings,
        out_dir: &Path,
    ) -> Result<Self, StructureError> {
        let mut w = Self::create(s, settings, out_dir)?;
        w.count_from_run_start();
        w.write_start(s, true)?;
        Ok(w)
    }

    /// The files and headers, nothing recorded.
    pub(super) fn create(
        s: &Structure,
        settings: &RunSettings,
        out_dir: &Path,
    ) -> Result<Self, StructureError> {
        let dir = out_dir.join("structure");
        io(&dir, std::fs::create_dir_all(&dir))?;
        if !(settings.end_time_s > 0.0) {
            return Err(StructureError::invalid("end_time_s", "must be positive"));
        }
        let (channels, header) = s.resolve_history(&settings.history)?;
        let history = Csv::create(dir.join("history.csv"), &header)?;
        let mut eh = String::from("time_s");
        for p in &s.topo.parts {
            let _ = write!(eh, ",{0}.kinetic_j,{0}.internal_j,{0}.hourglass_j", p.name);
        }
        eh.push_str(",contact_j,discrete_j,damping_j,external_work_j,total_j,balance_error_j\n");
        let energy = Csv::create(dir.join("energy.csv"), &eh)?;
        let mut files = vec![
            PathBuf::from("structure/history.csv"),
            PathBuf::from("structure/energy.csv"),
        ];
        // Wear per contact with a wear law, and the sealing gaps, at the history rows.
        let mut wear = Vec::new();
        for (ci, c) in s.contacts.iter().enumerate() {
            if c.wear.is_some() {
                let name = format!("wear_{}.csv", c.name);
                let csv = Csv::create(
                    dir.join(&name),
                    "time_s,max_depth_m,worn_area_m2,worn_volume_m3\n",
                )?;
                files.push(PathBuf::from("structure").join(name));
                wear.push((ci, csv));
            }
        }
        let mut gaps = None;
        if !s.gaps.is_empty() {
            let mut h = String::from("time_s");
            for g in &s.gaps {
                let _ = write!(h, ",{0}.h_m,{0}.e_m,{0}.tilt_rad,{0}.overlap_m", g.name);
            }
            h.push('\n');
            gaps = Some(Csv::create(dir.join("gaps.csv"), &h)?);
            files.push(PathBuf::from("structure/gaps.csv"));
        }
        let dt = s.clock.dt;
        let spectra = radiation_spectra(s, settings, dt)?;
        let hist_every = settings
            .history_interval_s
            .map_or(1, |h| ((h / dt).round() as u64).max(1));
        let out_every = settings
            .output_interval_s
            .map(|h| ((h / dt).round() as u64).max(1));
        let energy_every = out_every
            .unwrap_or(u64::MAX)
            .min(((settings.end_time_s / dt) as u64 / 200).max(1));
        Ok(StructureWriter {
            dir,
            channels,
            history,
            energy,
            wear,
            gaps,
            spectra,
            frames: Vec::new(),
            vtu: settings.vtu.clone(),
            files,
            row: String::new(),
            steps0: s.clock.steps,
            hist_every,
            out_every,
            energy_every,
            total_steps: settings.total_steps(dt),
            hg_warned: false,
            warnings: Vec::new(),
        })
    }

    /// Counts rows from step 0 (the run's start) instead of the step at creation: for a
    /// structure restored part way through a run.
    pub(super) fn count_from_run_start(&mut self) {
        self.steps0 = 0;
    }

    /// Steps from the writer's start to `settings.end_time_s` at the step in use then.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// Steps recorded since `open`, for the structure `s`.
    fn k(&self, s: &Structure) -> u64 {
        s.clock.steps - self.steps0
    }

    /// Whether [`record`](Self::record) writes the history (and wear and gap) rows at the
    /// structure's current step: call [`Structure::update_gaps`] before it when it is.
    pub fn history_due(&self, s: &Structure) -> bool {
        self.k(s) % self.hist_every == 0
    }

    /// The start state: frame 0, the history and wear rows, and (with `gaps`) the gap row.
    pub(super) fn write_start(&mut self, s: &Structure, gaps: bool) -> Result<(), StructureError> {
        self.write_frame(s)?;
        self.write_history(s, gaps)
    }

    /// Writes the rows due after the step the structure just took.
    pub fn record(&mut self, s: &Structure) -> Result<Recorded, StructureError> {
        self.record_step(s, true)
    }

    /// [`record`](Self::record); without `gaps_ok` (the gaps' evaluation failed) only the history
    /// and wear rows, the way a failing step stops a run.
    pub(super) fn record_step(
        &mut self,
        s: &Structure,
        gaps_ok: bool,
    ) -> Result<Recorded, StructureError> {
        for (_, spectrum) in &mut self.spectra {
            spectrum.accumulate(s);
        }
        let k = self.k(s);
        let mut done = Recorded::default();
        if k % self.hist_every == 0 {
            self.write_history(s, gaps_ok)?;
            done.history = true;
            if !gaps_ok {
                return Ok(done);
            }
        }
        if k % self.energy_every == 0 || k == self.total_steps {
            let r = s.energy_report();
            if !self.hg_warned && !r.hourglass_warnings.is_empty() {
                self.hg_warned = true;
                for w in &r.hourglass_warnings {
                    self.warnings
                        .push(format!("t = {:.4e} s: {w}", s.clock.time));
                }
            }
            self.energy.write(&energy_row(&r))?;
            done.energy = true;
        }
        if let Some(every) = self.out_every {
            if k % every == 0 && k != self.total_steps {
                self.write_frame(s)?;
                done.frame = true;
            }
        }
        Ok(done)
    }

    /// The history row, the wear rows and (with `gaps`) the gap row.
    fn write_history(&mut self, s: &Structure, gaps: bool) -> Result<(), StructureError> {
        s.history_row(&self.channels, &mut self.row);
        self.history.write(&self.row)?;
        for (ci, csv) in &mut self.wear {
            if let Some(w) = s.contacts[*ci].wear_summary() {
                self.row.clear();
                let _ = writeln!(
                    self.row,
                    "{:e},{:e},{:e},{:e}",
                    s.clock.time, w.max_depth_m, w.worn_area_m2, w.worn_volume_m3
                );
                csv.write(&self.row)?;
            }
        }
        if let (Some(csv), true) = (&mut self.gaps, gaps) {
            self.row.clear();
            let _ = write!(self.row, "{:e}", s.clock.time);
            for g in &s.gaps {
                for v in g.signals {
                    let _ = write!(self.row, ",{v:e}");
                }
            }
            self.row.push('\n');
            csv.write(&self.row)?;
        }
        Ok(())
    }

    fn write_frame(&mut self, s: &Structure) -> Result<(), StructureError> {
        if !self.vtu.enabled {
            return Ok(());
        }
        let name = format!("frame_{:05}.vtu", self.frames.len());
        s.write_vtu_with(&self.dir.join(&name), &self.vtu)?;
        self.files.push(PathBuf::from("structure").join(&name));
        self.frames.push((s.clock.time, name));
        Ok(())
    }

    /// `structure.pvd`: the frames with their times.
    fn write_pvd(&mut self) -> Result<(), StructureError> {
        let pvd_path = self.dir.join("structure.pvd");
        let mut pvd = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, f) in &self.frames {
            let _ = writeln!(pvd, "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{f}\"/>");
        }
        pvd.push_str("</Collection>\n</VTKFile>\n");
        io(
            &pvd_path,
            write_atomically(&pvd_path, |f| f.write_all(pvd.as_bytes())),
        )?;
        self.files.push(PathBuf::from("structure/structure.pvd"));
        Ok(())
    }

    /// `structure/wear_map_<contact>.csv` of every contact with a wear law: per slave node of
    /// each side, its initial position, its angle about the z axis through the side's centroid
    /// (the unrolled surface's abscissa, degrees in (−180, 180]), the wear depth and the sliding
    /// distance at the end of the run (book: structure.md#wear-maps).
    fn write_wear_maps(&mut self, s: &Structure) -> Result<(), StructureError> {
        for c in &s.contacts {
            if c.wear.is_none() {
                continue;
            }
            let mut text =
                String::from("side,node,x_m,y_m,z_m,angle_deg,wear_depth_m,sliding_distance_m\n");
            for (k, side) in c.sides.iter().enumerate() {
                let Some(w) = &side.wear else { continue };
                let n = side.slave_nodes.len().max(1) as f64;
                let (cx, cy) = side.slave_nodes.iter().fold((0.0, 0.0), |(x, y), &i| {
                    let p = s.topo.pos0[i as usize];
                    (x + p[0] / n, y + p[1] / n)
                });
                for (i, &node) in side.slave_nodes.iter().enumerate() {
                    let p = s.topo.pos0[node as usize];
                    let angle = (p[1] - cy).atan2(p[0] - cx).to_degrees();
                    let _ = writeln!(
                        text,
                        "{},{node},{:e},{:e},{:e},{angle:.6},{:e},{:e}",
                        if k == 0 { "a" } else { "b" },
                        p[0],
                        p[1],
                        p[2],
                        w.depth_m[i],
                        w.sliding_distance_m[i]
                    );
                }
            }
            let file = format!("wear_map_{}.csv", c.name);
            let path = self.dir.join(&file);
            io(
                &path,
                write_atomically(&path, |f| f.write_all(text.as_bytes())),
            )?;
            self.files.push(PathBuf::from("structure").join(file));
        }
        Ok(())
    }

    /// Writes the final frame (also after a failure: the state that failed), flushes the CSV
    /// files, writes `structure.pvd` (with frames on) and `energy_report.txt`, and returns the files written and
    /// the warnings raised while recording.
    pub fn finish(mut self, s: &Structure) -> Result<WrittenFiles, StructureError> {
        self.write_frame(s)?;
        self.write_wear_maps(s)?;
        if self.vtu.enabled {
            self.write_pvd()?;
        }
        self.history.commit()?;
        self.energy.commit()?;
        for (_, csv) in self.wear {
            csv.commit()?;
        }
        if let Some(csv) = self.gaps {
            csv.commit()?;
        }
        for (name, spectrum) in &self.spectra {
            let file = format!("erp_{name}_bands.csv");
            let path = self.dir.join(&file);
            let mut text = String::from("band_centre_hz,lower_hz,upper_hz,erp_w,erp_level_db\n");
            for (f, lo, hi, erp) in spectrum.bands() {
                let _ = writeln!(
                    text,
                    "{f:.6e},{lo:.6e},{hi:.6e},{erp:e},{:e}",
                    power_level_db(erp)
                );
            }
            io(
                &path,
                write_atomically(&path, |f| f.write_all(text.as_bytes())),
            )?;
            self.files.push(PathBuf::from("structure").join(file));
        }
        let report = s.energy_report();
        let rep_path = self.dir.join("energy_report.txt");
        io(
            &rep_path,
            write_atomically(&rep_path, |f| {
                f.write_all(format_energy_report(&report).as_bytes())
            }),
        )?;
        self.files
            .push(PathBuf::from("structure/energy_report.txt"));
        Ok(WrittenFiles {
            files: self.files,
            warnings: self.warnings,
        })
    }
}

/// The band accumulators of the `"radiation"` histories (book:
/// structure.md#radiated-noise-indicator): bands from `spectrum_min_hz` (50 Hz) to
/// `spectrum_max_hz` (10 kHz, lowered to what the step `dt` samples when not given).
fn radiation_spectra(
    s: &Structure,
    settings: &RunSettings,
    dt: f64,
) -> Result<Vec<(String, RadiationSpectrum)>, StructureError> {
    let mut spectra = Vec::new();
    for h in &settings.history {
        if let super::HistorySpec::Radiation {
            name,
            surface,
            air_density_kg_m3,
            sound_speed_m_s,
            spectrum_min_hz,
            spectrum_max_hz,
        } = h
        {
            let f_min = spectrum_min_hz.unwrap_or(50.0);
            let f_max = spectrum_max_hz.unwrap_or_else(|| 10_000f64.min(0.2 / dt).max(f_min));
            let segments = s.segment_set(surface)?.to_vec();
            let spectrum = RadiationSpectrum::new(
                segments,
                air_density_kg_m3 * sound_speed_m_s,
                f_min,
                f_max,
                dt,
            )
            .map_err(|e| StructureError::invalid(format!("history '{name}'"), e))?;
            spectra.push((name.clone(), spectrum));
        }
    }
    Ok(spectra)
}
