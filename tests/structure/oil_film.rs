//! Oil film (Andersson (2022) Section 3.4; book: theory/oil-film.md): the tabulated squeeze-film law with Gauss-point (segment)
//! integration against the short-bearing squeeze-film force, and the film keeping a piston centred.

use percussim_core::structure::{
    mesher, ConstraintSpec, ContactIntegration, ContactLaw, ContactSpec, IntegrationParameters,
    LoadSpec, OilFilmLaw, PartOptions, RigidConstraint, Separation, SqueezeFilm, Structure,
    StructureBuilder, TimeFunction,
};

use super::common::{rel, steel};

/// Piston radius [m].
pub const R: f64 = 0.02;
/// Film length [m].
pub const L: f64 = 0.02;
/// Radial clearance [m].
pub const C: f64 = 5e-4;
/// Viscosity [Pa·s].
pub const MU: f64 = 0.01;
const N: usize = 48; // facets around

/// Liner bore nodes at `R + C/cos(π/N)`: its facet planes then lie exactly `C` outside the piston's.
fn liner_bore() -> f64 {
    R + C / (std::f64::consts::PI / N as f64).cos()
}

fn film_law(separation: Separation) -> OilFilmLaw {
    let mut g = SqueezeFilm::new(MU, L, C);
    g.full_film = separation == Separation::Table;
    let mut law = OilFilmLaw::new(g.table().unwrap());
    law.separation = separation;
    law
}

/// Piston (every node moving at `edot` along x) at eccentricity `e` in a fixed liner.
fn squeeze_model(e: f64, edot: f64, separation: Separation) -> Structure {
    squeeze_model_with(e, edot, Box::new(film_law(separation)))
}

/// [`squeeze_model`] with any film law (a plugin's, say).
pub fn squeeze_model_with(e: f64, edot: f64, law: Box<dyn ContactLaw>) -> Structure {
    let mut b = StructureBuilder::new(IntegrationParameters::default());
    b.add_material(steel()).unwrap();
    let mut piston = mesher::tube(R - 0.005, R, L, N, 1, 1).unwrap();
    piston.translate([e, 0.0, 0.0]);
    let liner = mesher::tube(liner_bore(), liner_bore() + 0.005, L, N, 1, 1).unwrap();
    b.add_part(
        "piston",
        "steel",
        piston,
        PartOptions {
            initial_velocity_m_s: [edot, 0.0, 0.0],
            ..Default::default()
        },
    )
    .unwrap();
    b.add_part("liner", "steel", liner, PartOptions::default())
        .unwrap();
    b.add_constraint(ConstraintSpec::Velocity {
        node_set: "piston.all".into(),
        dofs: 0b111,
        velocity_m_s: [edot, 0.0, 0.0],
        scale: TimeFunction::Constant(1.0),
    });
    b.add_constraint(ConstraintSpec::Fixed {
        node_set: "liner.all".into(),
        dofs: 0b111,
    });
    let mut c = ContactSpec::with_law("film", "piston.outer", "liner.inner", law);
    c.two_way = false;
    c.integration = ContactIntegration::Segment;
    b.add_contact(c);
    b.build().unwrap()
}

/// The full-film squeeze force `F = π μ R L³ ė (1+2ε²)/(c³(1−ε²)^(5/2))` (book: theory/oil-film.md#squeeze-film-pressure).
pub fn full_film_force(eps: f64, edot: f64) -> f64 {
    std::f64::consts::PI * MU * R * L.powi(3) * edot * (1.0 + 2.0 * eps * eps)
        / (C.powi(3) * (1.0 - eps * eps).powf(2.5))
}

/// The lateral film force on the piston after two steps of [`squeeze_model_with`] [N].
pub fn squeeze_force(s: &mut Structure) -> f64 {
    s.step().unwrap();
    s.step().unwrap();
    -s.contacts()[0].sides[0].resultant_force_n[0]
}

/// `∫ cos²θ/(1 − ε cos θ)³ dθ` over `[a, b]` (midpoint rule, 20 000 points).
fn film_integral(eps: f64, a: f64, b: f64) -> f64 {
    let n = 20_000;
    let h = (b - a) / n as f64;
    (0..n)
        .map(|i| {
            let t = a + (i as f64 + 0.5) * h;
            t.cos().powi(2) / (1.0 - eps * t.cos()).powi(3)
        })
        .sum::<f64>()
        * h
}

#[test]
fn squeeze_film_force_matches_short_bearing_formula() {
    let edot = 0.01;
    let pi = std::f64::consts::PI;
    for eps in [0.0, 0.3, 0.5, 0.7] {
        // Full film: F = π μ R L³ ė (1+2ε²)/(c³(1−ε²)^(5/2)) (book: theory/oil-film.md#squeeze-film-pressure).
        let mut s = squeeze_model(eps * C, edot, Separation::Table);
        let f = squeeze_force(&mut s);
        let fy = s.contacts()[0].sides[0].resultant_force_n[1];
        let exact = full_film_force(eps, edot);
        // Half (cavitated) film: only the closing half θ ∈ (−π/2, π/2) carries pressure.
        let mut s = squeeze_model(eps * C, edot, Separation::Zero);
        s.step().unwrap();
        s.step().unwrap();
        let fh = -s.contacts()[0].sides[0].resultant_force_n[0];
        let half = MU * R * L.powi(3) * edot / C.powi(3) * film_integral(eps, -0.5 * pi, 0.5 * pi);
        eprintln!(
            "squeeze film ε = {eps}: full {f:.6e} N vs {exact:.6e} ({:.3} %), half {fh:.6e} vs {half:.6e} ({:.3} %)",
            100.0 * rel(f, exact),
            100.0 * rel(fh, half)
        );
        assert!(rel(f, exact) < 0.05);
        assert!(rel(fh, half) < 0.05);
        assert!(fy.abs() < 1e-6 * f);
    }
}

/// Rigid piston (mass 0.5 kg) in a fixed rigid liner, concentric, under a lateral load `f_n`,
/// with the film (plus penalty contact) or penalty contact only; film with viscosity `mu` and
/// clearance `C2`. Returns the lateral displacement history (time, x).
fn centring_run(film: bool, f_n: f64, t_end: f64) -> Vec<(f64, f64)> {
    // All parts rigid: the step is set by the penalty contact (ω ≈ 3e4 rad/s, ω·Δt ≈ 0.12) and
    // the film (per Gauss point ≈ 9 N·s/m, below the cap 0.5·m*/Δt ≈ 30 N·s/m).
    let mut b = StructureBuilder::new(IntegrationParameters {
        time_step_s: Some(4e-6),
        ..Default::default()
    });
    b.add_material(steel()).unwrap();
    // Four elements along: compact segments keep the bucket search short.
    let piston = mesher::tube(R - 0.005, R, L, N, 1, 4).unwrap();
    let bore = R + C2 / (std::f64::consts::PI / N as f64).cos();
    let liner = mesher::tube(bore, bore + 0.005, L, N, 1, 4).unwrap();
    b.add_part(
        "piston",
        "steel",
        piston,
        PartOptions {
            rigid: true,
            rigid_mass_kg: Some(0.5),
            ..Default::default()
        },
    )
    .unwrap();
    b.add_part(
        "liner",
        "steel",
        liner,
        PartOptions {
            rigid: true,
            rigid_constraint: RigidConstraint::Fixed,
            ..Default::default()
        },
    )
    .unwrap();
    b.add_load(LoadSpec::NodeForce {
        node_set: "piston.all".into(),
        force_n: [f_n, 0.0, 0.0],
        scale: TimeFunction::Constant(1.0),
    });
    let mut pen = ContactSpec::penalty("metal", "piston.outer", "liner.inner");
    pen.two_way = false;
    b.add_contact(pen);
    if film {
        // A second contact on the same surface pair: the oil film (stacked laws, as Andersson (2022)).
        let mut g = SqueezeFilm::new(MU2, L, C2);
        g.full_film = true;
        let mut law = OilFilmLaw::new(g.table().unwrap());
        law.separation = Separation::Table;
        let mut c = ContactSpec::with_law("film", "piston.outer", "liner.inner", Box::new(law));
        c.two_way = false;
        c.integration = ContactIntegration::Segment;
        b.add_contact(c);
    }
    let mut s = b.build().unwrap();
    let mut out = Vec::new();
    let n0 = s.node_set("piston.all").unwrap()[0] as usize;
    let x0 = s.initial_positions()[n0][0];
    let mut k = 0;
    while s.time_s() < t_end {
        s.step().unwrap();
        k += 1;
        if k % 5 == 0 {
            out.push((s.time_s(), s.positions()[n0][0] - x0));
        }
    }
    out
}

/// Viscosity and clearance of the centring case: an overdamped film (τ = m/c_f ≈ 0.16 ms).
const MU2: f64 = 0.05;
const C2: f64 = 2e-4;

#[test]
fn oil_film_keeps_piston_centred() {
    let (f_n, m, t_end) = (20.0, 0.5, 4e-3);
    let pi = std::f64::consts::PI;
    // Reference: m ẍ = F − c_f(ε) ẋ with the full-film short-bearing damping
    // c_f(ε) = π μ R L³ (1+2ε²)/(c³(1−ε²)^(5/2)) (book: theory/oil-film.md#squeeze-film-pressure), integrated finely.
    let cf = |x: f64| {
        let e2 = (x / C2).powi(2);
        pi * MU2 * R * L.powi(3) * (1.0 + 2.0 * e2) / (C2.powi(3) * (1.0 - e2).powf(2.5))
    };
    let with = centring_run(true, f_n, t_end);
    let without = centring_run(false, f_n, t_end);
    let (t, x) = *with.last().unwrap();
    let (mut xr, mut vr, h) = (0.0f64, 0.0f64, 1e-8);
    for _ in 0..(t / h).round() as usize {
        vr += h * (f_n - cf(xr) * vr) / m;
        xr += h * vr;
    }
    let xw = without.iter().map(|p| p.1).fold(0.0, f64::max);
    let xmax = with.iter().map(|p| p.1).fold(0.0, f64::max);
    eprintln!(
        "centring: with film x({t:.2e} s) = {x:.4e} m (ε = {:.3}) vs squeeze-film damper {xr:.4e} ({:.2} %); without film max x = {xw:.4e} m (clearance {C2:.1e})",
        x / C2,
        100.0 * rel(x, xr)
    );
    // With the film the piston stays near the centre, slowed as the squeeze film predicts.
    assert!(xmax / C2 < 0.2);
    assert!(rel(x, xr) < 0.05);
    // Without it, it crosses the clearance and touches the liner (penalty penetration ≪ C).
    assert!(xw > C2 && xw < 1.05 * C2, "max x without film {xw}");
}
