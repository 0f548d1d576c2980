//! The end of a remote run (book: remote.md#the-end-of-a-run): the client's `Finish` (time and
//! status), the server's `Report` (sub-steps, steps, wall times, every coupling's energy audit,
//! the server's results folder).

use super::wire::{BodyReader, FrameWriter, LinkError};
use crate::cosim::{CouplerReport, CouplingAudit, CouplingKind};

/// How a run ended, as `Finish` says it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum RunStatus {
    /// It reached its stop time.
    Completed = 0,
    /// The user stopped it.
    Interrupted = 1,
    /// It failed (on the network side, or the link).
    Failed = 2,
}

impl RunStatus {
    /// From its byte.
    pub fn from_u8(v: u8) -> Option<RunStatus> {
        Some(match v {
            0 => RunStatus::Completed,
            1 => RunStatus::Interrupted,
            2 => RunStatus::Failed,
            _ => return None,
        })
    }

    /// As `summary.json` says it.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Interrupted => "interrupted",
            RunStatus::Failed => "failed",
        }
    }
}

fn kind_byte(k: Option<CouplingKind>) -> u8 {
    match k {
        Some(CouplingKind::Cavity) => 0,
        Some(CouplingKind::Mechanical) => 1,
        Some(CouplingKind::Signal) => 2,
        Some(CouplingKind::NodeForce) => 3,
        Some(CouplingKind::NodeVelocity) => 4,
        None => 255,
    }
}

fn kind_of(b: u8) -> Option<CouplingKind> {
    match b {
        0 => Some(CouplingKind::Cavity),
        1 => Some(CouplingKind::Mechanical),
        2 => Some(CouplingKind::Signal),
        3 => Some(CouplingKind::NodeForce),
        4 => Some(CouplingKind::NodeVelocity),
        _ => None,
    }
}

/// Writes a `Report` body.
pub fn write_report(w: &mut FrameWriter<'_>, r: &CouplerReport, server_results: &str) {
    w.u32(r.substeps)
        .f64(r.structure_time_step_s)
        .f64(r.structure_stable_step_s)
        .f64(r.structure_wall_s)
        .f64(r.coupling_wall_s)
        .f64(r.output_wall_s)
        .u32(r.audits.len() as u32);
    for a in &r.audits {
        w.str(&a.name)
            .u8(kind_byte(a.kind))
            .f64(a.network_out_j)
            .f64(a.structure_in_j)
            .f64(a.residual_j)
            .f64(a.throughput_j)
            .f64(a.residual_relative);
    }
    w.str(server_results);
}

/// Reads a `Report` body: the coupling's report (its `structure` left `None`) and the server's
/// results folder.
pub fn read_report(body: &[u8]) -> Result<(CouplerReport, String), LinkError> {
    let mut r = BodyReader::new(body, "Report");
    let substeps = r.u32()?;
    let structure_time_step_s = r.f64()?;
    let structure_stable_step_s = r.f64()?;
    let structure_wall_s = r.f64()?;
    let coupling_wall_s = r.f64()?;
    let output_wall_s = r.f64()?;
    let n = r.u32()? as usize;
    // An audit takes at least 43 bytes: a larger count is garbage, refused before allocating.
    if n > body.len() / 43 {
        return Err(LinkError::Garbage(format!(
            "a Report announcing {n} audits in {} bytes",
            body.len()
        )));
    }
    let mut audits = Vec::with_capacity(n);
    for _ in 0..n {
        audits.push(CouplingAudit {
            name: r.str()?,
            kind: kind_of(r.u8()?),
            network_out_j: r.f64()?,
            structure_in_j: r.f64()?,
            residual_j: r.f64()?,
            throughput_j: r.f64()?,
            residual_relative: r.f64()?,
        });
    }
    let server_results = r.str()?;
    r.end()?;
    Ok((
        CouplerReport {
            substeps,
            structure_time_step_s,
            structure_stable_step_s,
            audits,
            structure: None,
            structure_wall_s,
            coupling_wall_s,
            output_wall_s,
        },
        server_results,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_report_round_trips() {
        let mut a = CouplingAudit::new("cavity_a", CouplingKind::Cavity);
        a.add_network_work(1.5);
        a.settle(1.25);
        let report = CouplerReport {
            substeps: 3,
            structure_time_step_s: 1e-6 / 3.0,
            structure_stable_step_s: 4e-7,
            audits: vec![a],
            structure: None,
            structure_wall_s: 1.0,
            coupling_wall_s: 0.5,
            output_wall_s: 0.25,
        };
        let mut buf = Vec::new();
        write_report(&mut FrameWriter::new(&mut buf), &report, "results/server");
        let (back, dir) = read_report(&buf).unwrap();
        assert_eq!(dir, "results/server");
        assert_eq!(back.audits, report.audits);
        assert_eq!(back.substeps, 3);
        assert!(matches!(
            read_report(&buf[..20]),
            Err(LinkError::Garbage(_))
        ));
    }
}
