//! Element-cycles per second of the explicit step on a ~50 000-hex elastic block with FB viscous
//! hourglass control: serial, two threads, and a naive baseline (per-element heap allocation,
//! Jacobian-inverse gradients, nalgebra matrices) for the ratio; and serial with the output of
//! a whole run (a [`StructureWriter`] recording after every step: energy rows, history rows, a
//! binary VTU frame every 1 000 steps), whose rate a whole run reaches.
//!
//! `cargo bench -p percussim-core --bench structure`

use criterion::{criterion_group, Criterion, Throughput};
use nalgebra::{Matrix3, Vector3};
use percussim_core::structure::output::VtuOptions;
use percussim_core::structure::{
    mesher, IntegrationParameters, Material, PartOptions, RunSettings, Structure, StructureBuilder,
    StructureSection, StructureWriter,
};

const N: usize = 37; // 37³ = 50 653 hexes

fn block(threads: usize) -> Structure {
    let mesh = mesher::block([0.037, 0.037, 0.037], [N, N, N]).unwrap();
    let nodes = mesh.nodes.clone();
    let mut b = StructureBuilder::new(IntegrationParameters {
        threads,
        ..Default::default()
    });
    b.add_material(Material::new("steel", 2.1e11, 0.3, 7850.0))
        .unwrap();
    b.add_part("block", "steel", mesh, PartOptions::default())
        .unwrap();
    let mut s = b.build().unwrap();
    // A non-uniform velocity field so stresses, spin and hourglass rates are all non-zero.
    for (i, p) in nodes.iter().enumerate() {
        let v = [
            (300.0 * p[1]).sin(),
            (200.0 * p[2]).cos() * 0.5,
            (250.0 * p[0]).sin() * 0.3,
        ];
        s.set_node_velocity(i, v);
    }
    for _ in 0..3 {
        s.step().unwrap();
    }
    s
}

/// The block with the writer of a whole run of 3 000 steps: energy rows (every 1/200 of the
/// run), a history row every step, a binary VTU frame every 1 000 steps, into a temporary folder.
struct WithOutput {
    s: Structure,
    writer: StructureWriter,
    _dir: tempfile::TempDir,
}

impl WithOutput {
    fn new() -> Self {
        let s = block(1);
        let dir = tempfile::tempdir().unwrap();
        let dt = s.time_step_s();
        let settings = RunSettings {
            end_time_s: 3000.0 * dt,
            output_interval_s: Some(1000.0 * dt),
            history_interval_s: None,
            history: Vec::new(),
            vtu: VtuOptions::default(),
        };
        let writer = StructureWriter::open(&s, &settings, dir.path()).unwrap();
        WithOutput {
            s,
            writer,
            _dir: dir,
        }
    }
    fn step(&mut self) {
        self.s.step().unwrap();
        self.writer.record(&self.s).unwrap();
    }
}

/// The whole run of `block50k.toml` (`Structure::run_with`: writer, history every step, a binary
/// VTU frame every 1 000 steps, progress) against the same model's bare steps, back to back in
/// one process, `repeats` times; prints the element-cycle rate of each and their ratio.
fn whole_run_against_bare_steps(repeats: usize) {
    let table: toml::Table = toml::from_str(include_str!("block50k.toml")).unwrap();
    let section: StructureSection = table["structure"].clone().try_into().unwrap();
    let settings = section.run_settings();
    let here = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches");
    let mut ratios = Vec::new();
    for r in 0..repeats {
        let dir = tempfile::tempdir().unwrap();
        let mut s = section.build(&here).unwrap();
        let t = std::time::Instant::now();
        let summary = s.run_with(&settings, dir.path(), &mut |_| {}).unwrap();
        let whole = t.elapsed().as_secs_f64();
        let cycles = summary.steps as f64 * summary.elements as f64;
        let mut bare = section.build(&here).unwrap();
        let t = std::time::Instant::now();
        for _ in 0..summary.steps {
            bare.step().unwrap();
        }
        let steps = t.elapsed().as_secs_f64();
        eprintln!(
            "run {r}: whole run {:.3} M element-cycles/s ({:.1} s, {:.2} s of it output), bare steps {:.3} M/s; ratio {:.3}",
            cycles / whole / 1e6,
            whole,
            summary.output_wall_time_s,
            cycles / steps / 1e6,
            steps / whole
        );
        ratios.push(steps / whole);
    }
    ratios.sort_by(f64::total_cmp);
    eprintln!(
        "whole run / bare steps (median of {repeats}): {:.3}",
        ratios[repeats / 2]
    );
}

/// The naive baseline: a textbook one-point hex with nalgebra and a heap vector per element.
struct Naive {
    x: Vec<Vector3<f64>>,
    v: Vec<Vector3<f64>>,
    f: Vec<Vector3<f64>>,
    m: Vec<f64>,
    conn: Vec<[u32; 8]>,
    sig: Vec<Matrix3<f64>>,
    dt: f64,
}

const XI: [[f64; 3]; 8] = [
    [-1., -1., -1.],
    [1., -1., -1.],
    [1., 1., -1.],
    [-1., 1., -1.],
    [-1., -1., 1.],
    [1., -1., 1.],
    [1., 1., 1.],
    [-1., 1., 1.],
];
const GAM: [[f64; 8]; 4] = [
    [1., 1., -1., -1., -1., -1., 1., 1.],
    [1., -1., -1., 1., -1., 1., 1., -1.],
    [1., -1., 1., -1., 1., -1., 1., -1.],
    [-1., 1., -1., 1., 1., -1., 1., -1.],
];

impl Naive {
    fn new(s: &Structure) -> Self {
        Naive {
            x: s.positions().iter().map(|p| Vector3::from(*p)).collect(),
            v: s.velocities().iter().map(|p| Vector3::from(*p)).collect(),
            f: vec![Vector3::zeros(); s.node_count()],
            m: s.masses().to_vec(),
            conn: s.elements().to_vec(),
            sig: vec![Matrix3::zeros(); s.element_count()],
            dt: s.time_step_s(),
        }
    }
    fn step(&mut self) {
        let (lambda, mu, rho, c) = (1.21e11, 8.08e10, 7850.0, 6001.0);
        for f in &mut self.f {
            *f = Vector3::zeros();
        }
        for (e, conn) in self.conn.iter().enumerate() {
            let xs: Vec<Vector3<f64>> = conn.iter().map(|&n| self.x[n as usize]).collect();
            let vs: Vec<Vector3<f64>> = conn.iter().map(|&n| self.v[n as usize]).collect();
            let mut j = Matrix3::zeros();
            for a in 0..8 {
                j += xs[a] * Vector3::from(XI[a]).transpose() / 8.0;
            }
            let det = j.determinant();
            let vol = 8.0 * det;
            let jinv_t = j.try_inverse().unwrap().transpose();
            let b: Vec<Vector3<f64>> = (0..8)
                .map(|a| jinv_t * Vector3::from(XI[a]) / 8.0)
                .collect();
            let mut l = Matrix3::zeros();
            for a in 0..8 {
                l += vs[a] * b[a].transpose();
            }
            let d = 0.5 * (l + l.transpose());
            let w = 0.5 * (l - l.transpose());
            let s = self.sig[e];
            let ds = Matrix3::identity() * (lambda * d.trace()) + d * (2.0 * mu) + w * s - s * w;
            self.sig[e] = s + ds * self.dt;
            let a_h = 0.1 * rho * c * vol.powf(2.0 / 3.0) / 4.0;
            for a in 0..8 {
                let fa = -(self.sig[e] * b[a]) * vol;
                self.f[conn[a] as usize] += fa;
            }
            for g in GAM {
                let hx: Vector3<f64> = (0..8).map(|a| xs[a] * g[a]).sum();
                let gam: Vec<f64> = (0..8).map(|a| g[a] - hx.dot(&b[a])).collect();
                let q: Vector3<f64> = (0..8).map(|a| vs[a] * gam[a]).sum();
                for a in 0..8 {
                    self.f[conn[a] as usize] -= q * (a_h * gam[a]);
                }
            }
        }
        for i in 0..self.x.len() {
            let a = self.f[i] / self.m[i];
            self.v[i] += a * self.dt;
            self.x[i] += self.v[i] * self.dt;
        }
    }
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("structure");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(8));
    let ne = (N * N * N) as u64;
    g.throughput(Throughput::Elements(ne));
    let mut s1 = block(1);
    g.bench_function("step_serial", |b| b.iter(|| s1.step().unwrap()));
    let mut s2 = block(2);
    g.bench_function("step_2_threads", |b| b.iter(|| s2.step().unwrap()));
    let mut naive = Naive::new(&block(1));
    g.bench_function("naive_baseline", |b| b.iter(|| naive.step()));
    let mut out = WithOutput::new();
    g.bench_function("step_serial_with_output", |b| b.iter(|| out.step()));
    g.finish();
}

criterion_group!(benches, bench);

/// `STRUCTURE_BENCH_STEPS=n` runs n rounds without criterion, each round `ROUND` steps of every
/// variant in turn (serial, two threads, naive), so that the ratios see the same machine load;
/// prints per variant the best and median throughput of a round and the median of the per-round
/// ratios. (Rounds of several steps: after a single step of the other variants the idle worker
/// thread, on a VM its virtual CPU, wakes too slowly and two threads measured ~1.0× one.) `STRUCTURE_BENCH_VARIANT=serial|threads2|naive|output` (or a comma list) runs only those variants (for
/// `valgrind --tool=callgrind` instruction counts). `STRUCTURE_BENCH_VARIANT=run` (named alone:
/// it takes minutes) times instead the whole run of `block50k.toml` against its bare steps,
/// `STRUCTURE_BENCH_STEPS` times. Otherwise the criterion benchmarks run.
fn main() {
    if let Ok(n) = std::env::var("STRUCTURE_BENCH_STEPS") {
        let n: usize = n.parse().expect("STRUCTURE_BENCH_STEPS: a step count");
        let only = std::env::var("STRUCTURE_BENCH_VARIANT").ok();
        if only.as_deref() == Some("run") {
            return whole_run_against_bare_steps(n.max(1));
        }
        let want = |v: &str| only.as_deref().is_none_or(|o| o.split(',').any(|x| x == v));
        let mut s1 = want("serial").then(|| block(1));
        let mut s2 = want("threads2").then(|| block(2));
        let mut naive = want("naive").then(|| Naive::new(&block(1)));
        let mut out = want("output").then(WithOutput::new);
        let mut t = [vec![], vec![], vec![], vec![]];
        const ROUND: usize = 10;
        let time = |f: &mut dyn FnMut()| {
            let t = std::time::Instant::now();
            for _ in 0..ROUND {
                f();
            }
            t.elapsed().as_secs_f64() / ROUND as f64
        };
        for _ in 0..n {
            if let Some(s) = &mut s1 {
                t[0].push(time(&mut || s.step().unwrap()));
            }
            if let Some(s) = &mut s2 {
                t[1].push(time(&mut || s.step().unwrap()));
            }
            if let Some(s) = &mut naive {
                t[2].push(time(&mut || s.step()));
            }
            if let Some(s) = &mut out {
                t[3].push(time(&mut || s.step()));
            }
        }
        let ne = (N * N * N) as f64;
        let median = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
            v[v.len() / 2]
        };
        for (name, v) in ["serial", "threads2", "naive", "output"].iter().zip(&t) {
            if !v.is_empty() {
                let best = v.iter().cloned().fold(f64::INFINITY, f64::min);
                eprintln!(
                    "{name:>8}: {n} rounds of {ROUND} steps, M element-cycles/s: best {:.3} median {:.3}",
                    ne / best / 1e6,
                    ne / median(v) / 1e6
                );
            }
        }
        let ratio = |a: &[f64], b: &[f64]| {
            let r: Vec<f64> = a.iter().zip(b).map(|(a, b)| b / a).collect();
            median(&r)
        };
        if !t[0].is_empty() && !t[2].is_empty() {
            eprintln!(
                "serial / naive   (median per round): {:.3}",
                ratio(&t[0], &t[2])
            );
        }
        if !t[0].is_empty() && !t[3].is_empty() {
            // Totals, not medians: a frame falls in one round of a hundred.
            let (a, b): (f64, f64) = (t[0].iter().sum(), t[3].iter().sum());
            eprintln!(
                "output: serial with output {:.3} M element-cycles/s (all rounds), serial {:.3}; ratio {:.3}",
                ne / (b / t[3].len() as f64) / 1e6,
                ne / (a / t[0].len() as f64) / 1e6,
                a / b
            );
        }
        if !t[0].is_empty() && !t[1].is_empty() {
            eprintln!(
                "threads2 / serial (median per round): {:.3}",
                ratio(&t[1], &t[0])
            );
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
