//! `mpirun -np N percussim sweep ... --mpi`: a sweep across the ranks of an MPI job (feature
//! `mpi`, Open MPI through the `mpi` crate).
//!
//! Rank 0 is the dispatcher. It takes the results folder's lock, clears an earlier sweep out of
//! it, and hands the cases out one at a time to whichever worker asks next (dynamic load
//! balancing: a slow case holds up one rank, not a fixed block of cases). Each worker runs its
//! case into its folder under `--out` (a file system every rank sees, as on a cluster), sends
//! the case's result back, and gets the next. A case that fails is a failed case in the tables,
//! and its rank goes on. A worker that cannot prepare the study (its model or a plugin will not
//! load on that node) says why and leaves; if none is left, rank 0 runs the remaining cases
//! itself. Rank 0 then writes the same tables as a sweep on one machine.
//!
//! Messages (rank 0 ↔ worker): the worker sends `READY` (empty) first, then `RESULT` (the case's
//! [`CaseResult`] as JSON, every number bit for bit) or `BROKEN` (why it cannot run); rank 0
//! answers each with `CASE` (the case's index, one `u64`) or `STOP`. Rank 0 probes for messages
//! and sleeps between probes instead of spinning in a blocking receive, so on a machine whose
//! cores all run workers it does not take one of them.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use miette::miette;
use mpi::point_to_point::Status;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;

use super::{finish, prepare, CaseResult, CaseStatus, RanAs, Study, SweepArgs};

/// Worker → rank 0: ready for a first case.
const READY: i32 = 1;
/// Worker → rank 0: a case's result.
const RESULT: i32 = 2;
/// Worker → rank 0: this rank cannot run the study.
const BROKEN: i32 = 3;
/// Rank 0 → worker: run this case.
const CASE: i32 = 10;
/// Rank 0 → worker: no more cases.
const STOP: i32 = 11;

/// How long rank 0 sleeps between probes for a worker's message.
const PROBE_INTERVAL: Duration = Duration::from_millis(2);

/// The sweep on every rank of the job.
pub fn sweep(args: SweepArgs) -> miette::Result<()> {
    let universe = mpi::initialize().ok_or_else(|| miette!("--mpi: MPI is already initialised"))?;
    let world = universe.world();
    let study = prepare(&args);
    if world.rank() == 0 {
        dispatcher(&world, study, &args)
    } else {
        worker(&world, study, &args);
        Ok(())
    }
}

/// Waits for the next message from any worker, probing every [`PROBE_INTERVAL`].
fn next_message(world: &SimpleCommunicator) -> (Vec<u8>, Status) {
    loop {
        if let Some(probed) = world.any_process().immediate_probe() {
            return world
                .process_at_rank(probed.source_rank())
                .receive_vec_with_tag::<u8>(probed.tag());
        }
        std::thread::sleep(PROBE_INTERVAL);
    }
}

/// Rank 0: hands out the cases, gathers the results, writes the tables.
fn dispatcher(
    world: &SimpleCommunicator,
    study: miette::Result<Study>,
    args: &SweepArgs,
) -> miette::Result<()> {
    let workers = world.size() as usize - 1;
    let study = match study {
        Ok(s) => s,
        Err(e) => {
            // Release the workers before reporting: each asks once and is told to stop.
            for _ in 0..workers {
                let (_, status) = next_message(world);
                world
                    .process_at_rank(status.source_rank())
                    .send_with_tag(&[0u64][..], STOP);
            }
            return Err(e);
        }
    };
    if !args.quiet {
        if let Some(w) = &study.size_warning {
            eprintln!("warning: {w}");
        }
        if args.jobs.is_some() {
            eprintln!("note: --jobs is not used with --mpi: each rank runs one case at a time");
        }
    }
    let lock = crate::outdir::lock(&args.out)?;
    crate::outdir::clean(&args.out, &lock);

    let cases = super::shard::selected(args.shard, study.combos.len());
    let start = Instant::now();
    let bar = super::progress_bar(cases.len(), args.quiet);
    let log = |line: String| {
        if bar.is_hidden() {
            if !args.quiet {
                eprintln!("{line}");
            }
        } else {
            bar.println(line);
        }
    };
    let mut results: Vec<CaseResult> = Vec::with_capacity(cases.len());
    let mut in_flight: Vec<Option<usize>> = vec![None; workers + 1];
    let mut pending: VecDeque<usize> = cases.iter().copied().collect();
    let mut active = workers;
    while active > 0 {
        let (message, status) = next_message(world);
        let rank = status.source_rank() as usize;
        match status.tag() {
            RESULT => {
                let sent = in_flight[rank].take();
                let result = serde_json::from_slice::<CaseResult>(&message)
                    .ok()
                    .filter(|r| Some(r.index) == sent);
                let result = match (result, sent) {
                    (Some(r), _) => r,
                    (None, Some(index)) => {
                        let mut r = study.not_run(index);
                        r.status = CaseStatus::Failed;
                        r.error = Some(format!("rank {rank} sent back an unreadable result"));
                        r
                    }
                    (None, None) => continue,
                };
                bar.inc(1);
                let error = result.error.as_deref().unwrap_or("");
                log(format!(
                    "[{}/{}] {}: {} on rank {rank}{}",
                    results.len() + 1,
                    cases.len(),
                    result.dir,
                    result.status.name(),
                    if error.is_empty() {
                        String::new()
                    } else {
                        format!(": {error}")
                    }
                ));
                results.push(result);
            }
            BROKEN => {
                // A case it held goes to another rank.
                if let Some(index) = in_flight[rank].take() {
                    pending.push_front(index);
                }
                log(format!(
                    "rank {rank} cannot run the study and leaves it: {}",
                    String::from_utf8_lossy(&message)
                ));
                active -= 1;
                continue;
            }
            READY => {}
            _ => continue,
        }
        let worker = world.process_at_rank(rank as i32);
        let next = (!crate::interrupt::requested())
            .then(|| pending.pop_front())
            .flatten();
        if let Some(index) = next {
            in_flight[rank] = Some(index);
            worker.send_with_tag(&[index as u64][..], CASE);
        } else {
            worker.send_with_tag(&[0u64][..], STOP);
            active -= 1;
        }
    }
    // Cases no worker took: run here when every worker left, unless the sweep was interrupted.
    let mut here = false;
    let left = pending.len();
    for index in pending {
        if crate::interrupt::requested() {
            results.push(study.not_run(index));
            continue;
        }
        if !here && workers > 0 {
            log(format!(
                "no worker rank is left: rank 0 runs the remaining {left} cases"
            ));
        }
        here = true;
        let result = study.run(index, &args.out, !args.no_plots);
        bar.inc(1);
        results.push(result);
    }
    bar.finish_and_clear();
    let ran = RanAs {
        how: format!(
            "MPI: {} ranks ({workers} running cases, one case at a time each)",
            world.size()
        ),
        wall_s: start.elapsed().as_secs_f64(),
    };
    finish(&study, args, results, ran, !bar.is_hidden())
}

/// A worker rank: asks for cases until told to stop.
fn worker(world: &SimpleCommunicator, study: miette::Result<Study>, args: &SweepArgs) {
    let root = world.process_at_rank(0);
    let study = match study {
        Ok(s) => s,
        Err(e) => {
            let why = super::one_line(&e);
            root.send_with_tag(why.as_bytes(), BROKEN);
            return;
        }
    };
    root.send_with_tag(&[0u8; 0][..], READY);
    loop {
        let (message, status) = root.receive_vec::<u64>();
        if status.tag() != CASE {
            return;
        }
        let result = match message.first() {
            Some(&index) if (index as usize) < study.combos.len() => {
                study.run(index as usize, &args.out, !args.no_plots)
            }
            // Never sent by rank 0; said rather than run.
            _ => {
                let why = format!("rank 0 sent case {message:?}, not a case of this sweep");
                root.send_with_tag(why.as_bytes(), BROKEN);
                return;
            }
        };
        match serde_json::to_vec(&result) {
            Ok(bytes) => root.send_with_tag(&bytes[..], RESULT),
            Err(e) => {
                let why = format!("cannot encode the result of case {}: {e}", result.index);
                root.send_with_tag(why.as_bytes(), BROKEN);
                return;
            }
        }
    }
}
