//! How the element phase runs: the element schedule (coloured chunks) and the thread pool.

use std::ops::Range;
use std::sync::Arc;

use super::error::StructureError;

/// The most threads a structure may ask for (`[structure] threads`): more are refused before
/// any is started.
pub(crate) const MAX_THREADS: usize = 1024;

/// The element schedule and the thread pool of a structure (`None`: serial).
pub(crate) struct Execution {
    pub schedule: ElementSchedule,
    /// Shared so that a driver can run a burst of steps inside it
    /// ([`super::Structure::run_in_thread_pool`]).
    pub pool: Option<Arc<rayon::ThreadPool>>,
}

impl Execution {
    /// The schedule of the deformable elements and a pool of `threads` threads (none for one).
    pub fn new(
        conn: &[[u32; 8]],
        deformable_ranges: &[(usize, Range<usize>)],
        nn: usize,
        threads: usize,
    ) -> Result<Self, StructureError> {
        if threads > MAX_THREADS {
            return Err(StructureError::invalid(
                "threads",
                format!("{threads} threads asked for; at most {MAX_THREADS}"),
            ));
        }
        let schedule = ElementSchedule::new(conn, deformable_ranges, nn);
        let threads = threads.max(1);
        let pool = if threads > 1 {
            Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| StructureError::invalid("threads", e.to_string()))?,
            ))
        } else {
            None
        };
        Ok(Execution { schedule, pool })
    }
}

/// A handle on a structure's thread pool for a driver that steps it ([`super::Structure::step_threads`]).
///
/// The parallel stages of a step run on the pool, the serial ones (contact, loads, couplings) on
/// the thread that calls [`super::Structure::step`]. Called from outside the pool, every parallel
/// stage wakes the pool and sends the caller to sleep, and between the stages the pool's workers
/// spin for work: with as many threads as cores, three threads share two cores and the serial
/// stages lose theirs (`ref200-fsi` ran slower on two threads than on one). A driver that runs
/// its burst of steps through [`StepThreads::run`] steps on a worker of the pool instead, so the
/// threads are the pool's alone.
#[derive(Clone, Default)]
pub struct StepThreads(Option<Arc<rayon::ThreadPool>>);

impl StepThreads {
    /// Runs `f` on a worker of the pool while this thread waits (here, without a pool).
    pub fn run<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.0 {
            Some(pool) => pool.install(f),
            None => f(),
        }
    }
}

impl Execution {
    /// The handle on the pool ([`StepThreads`]).
    pub fn step_threads(&self) -> StepThreads {
        StepThreads(self.pool.clone())
    }
}

/// Consecutive-element chunks coloured so that no two chunks of one colour share a node: the
/// chunks of a colour run in parallel, scatter-adding straight into the node forces; colours run
/// one after another. Serial runs use the same order, so results do not depend on the thread
/// count. The chunk size depends on the mesh only (the largest that leaves every colour enough
/// chunks for several threads: element-order locality on structured meshes, small chunks on
/// scrambled ones).
pub(crate) struct ElementSchedule {
    /// Elements per chunk; chunk k holds elements `k·chunk..(k+1)·chunk`.
    pub chunk: usize,
    /// Colour of each chunk.
    pub colour: Vec<u8>,
    pub colours: u8,
}

impl ElementSchedule {
    const CHUNKS: [usize; 8] = [512, 256, 128, 64, 32, 16, 8, 4];
    /// Threads the chunk size is chosen for, and the parallel efficiency asked for. On the
    /// 50 653-hex bench block the slabs of 6332 elements are taken (2 colours of 4): serial
    /// best-of-60-rounds 11.09 M element-cycles/s against 10.70–10.81 with the 256-element
    /// chunks (4 colours of 54, 54, 54, 36) chosen before; two threads 19.8 (median) / 21.0
    /// (best) against 19.1 / 20.0 in the one quiet window of a shared machine. (Earlier, among
    /// the small chunks: 512 → 1.70, 256 → 1.82, 128 → 1.80 two-thread/serial.)
    const DESIGN_THREADS: usize = 4;
    /// Slab candidates, as slabs per design thread (tried before `CHUNKS`).
    const SLABS: [usize; 3] = [2, 4, 8];
    const EFFICIENCY: f64 = 0.95;

    pub fn new(conn: &[[u32; 8]], ranges: &[(usize, Range<usize>)], nn: usize) -> Self {
        let deformable: Vec<Range<usize>> = ranges.iter().map(|(_, r)| r.clone()).collect();
        let n_def: usize = deformable.iter().map(|r| r.len()).sum();
        let mut best: Option<(f64, ElementSchedule)> = None;
        // Slabs first: `k·DESIGN_THREADS` consecutive ranges of elements. On a mesh numbered
        // layer by layer a slab thicker than a layer touches only its two neighbours, so two
        // colours of equal chunks: two barriers per step and one contiguous range per thread.
        let slabs = Self::SLABS.map(|k| conn.len().div_ceil(k * Self::DESIGN_THREADS));
        let candidates = slabs
            .into_iter()
            .filter(|&c| c > Self::CHUNKS[0])
            .chain(Self::CHUNKS);
        for chunk in candidates {
            let Some(s) = Self::colour(conn, &deformable, nn, chunk) else {
                continue;
            };
            // Parallel time in chunk units with DESIGN_THREADS threads: Σ_c ⌈n_c / T⌉.
            let mut per = vec![0usize; s.colours as usize];
            for &c in &s.colour {
                per[c as usize] += 1;
            }
            let t = Self::DESIGN_THREADS;
            let units: usize = per.iter().map(|n| n.div_ceil(t)).sum();
            let eff = n_def as f64 / (t * units.max(1) * chunk) as f64;
            let better = match &best {
                None => true,
                Some((e, _)) => eff > *e,
            };
            if eff >= Self::EFFICIENCY {
                best = Some((eff, s));
                break;
            }
            if better {
                best = Some((eff, s));
            }
        }
        let s = best.map(|(_, s)| s).unwrap_or(ElementSchedule {
            chunk: conn.len().max(1),
            colour: vec![0; 1],
            colours: 1,
        });
        s.check(conn, &deformable, nn);
        s
    }

    /// Greedy colouring of the chunks (lowest colour not yet on any of their nodes); `None` when
    /// 64 colours do not suffice.
    fn colour(
        conn: &[[u32; 8]],
        deformable: &[Range<usize>],
        nn: usize,
        chunk: usize,
    ) -> Option<ElementSchedule> {
        let nchunks = conn.len().div_ceil(chunk).max(1);
        let mut mask = vec![0u64; nn];
        let mut colour = vec![0u8; nchunks];
        let mut colours = 1u8;
        for (k, ck) in colour.iter_mut().enumerate() {
            let (base, end) = (k * chunk, ((k + 1) * chunk).min(conn.len()));
            let nodes = || {
                deformable
                    .iter()
                    .flat_map(move |r| r.start.max(base)..r.end.min(end))
                    .flat_map(|e| conn[e])
            };
            let used = nodes().fold(0u64, |m, n| m | mask[n as usize]);
            let c = used.trailing_ones();
            if c >= 64 {
                return None;
            }
            for n in nodes() {
                mask[n as usize] |= 1 << c;
            }
            *ck = c as u8;
            colours = colours.max(c as u8 + 1);
        }
        Some(ElementSchedule {
            chunk,
            colour,
            colours,
        })
    }

    /// Asserts the property the parallel scatter relies on: within a colour, every node belongs
    /// to at most one chunk.
    fn check(&self, conn: &[[u32; 8]], deformable: &[Range<usize>], nn: usize) {
        let mut owner = vec![u32::MAX; nn];
        for c in 0..self.colours {
            for (k, _) in self.colour.iter().enumerate().filter(|(_, &x)| x == c) {
                let (base, end) = (k * self.chunk, ((k + 1) * self.chunk).min(conn.len()));
                for r in deformable {
                    for e in r.start.max(base)..r.end.min(end) {
                        for &n in &conn[e] {
                            let o = &mut owner[n as usize];
                            assert!(
                                *o == u32::MAX || *o == k as u32,
                                "element colouring: node {n} in two chunks of colour {c}"
                            );
                            *o = k as u32;
                        }
                    }
                }
            }
            owner.fill(u32::MAX);
        }
    }
}
