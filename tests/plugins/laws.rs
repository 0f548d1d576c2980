//! Structure laws from plugins: the oil-film formula (contact law), the power-law wear law and
//! the centroid gap parametriser against their closed forms and the equivalent built-ins, model
//! files naming them, and the errors for unknown laws, wrong kinds and bad parameters.

use std::collections::BTreeMap;

use percussim_core::registry::{Origin, Registry};
use percussim_core::structure::law::{
    resolve_parameters, ContactBatch, LawKind, LawSetup, WearBatch, WearHistory,
};
use percussim_core::structure::{
    ArchardWear, ContactLaw, OilFilmLaw, Separation, SqueezeFilm, StructureSection, WearLaw,
};

use super::build::plugin;
use super::registry_with;
use crate::structure::common::rel;
use crate::structure::oil_film::{full_film_force, squeeze_force, squeeze_model_with, C, L, MU};
use crate::structure::wear::{sliding_block_run, HARDNESS, P, T_RAMP, V};

/// The law `name` of `registry` with `params`, constructed for a contact or gap `"test"`.
fn setup<'a>(
    registry: &Registry,
    name: &str,
    params: &[(&str, f64)],
    values: &'a mut Vec<f64>,
) -> LawSetup<'a> {
    let law = registry
        .law(name)
        .unwrap_or_else(|| panic!("no law {name}"));
    let given: BTreeMap<String, f64> = params.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    *values = resolve_parameters(law.info, &given, name).unwrap();
    LawSetup {
        name: "test",
        info: law.info,
        params: values,
    }
}

fn film_registry() -> Registry {
    registry_with(&[&plugin("oil-film-formula")])
}

/// The plugin film law for the squeeze model: clearance C, film length L, viscosity MU.
fn plugin_film(registry: &Registry, full_film: bool) -> Box<dyn ContactLaw> {
    let mut v = Vec::new();
    let s = setup(
        registry,
        "plugin.short_bearing_film",
        &[
            ("viscosity_pa_s", MU),
            ("film_length_m", L),
            ("max_gap_m", 3.0 * C),
            ("min_gap_m", 0.02 * C),
            ("full_film", if full_film { 1.0 } else { 0.0 }),
        ],
        &mut v,
    );
    registry
        .law("plugin.short_bearing_film")
        .unwrap()
        .create_contact(&s)
        .unwrap()
}

#[test]
fn film_formula_plugin_is_the_closed_form() {
    let registry = film_registry();
    let reg = registry.law("plugin.short_bearing_film").unwrap();
    assert_eq!(reg.info.kind, LawKind::Contact);
    assert!(matches!(&reg.origin, Origin::Plugin(p) if p.contains("oil_film_formula")));
    let law = plugin_film(&registry, true);
    assert!(law.prescribed_pressure());
    assert_eq!(law.search_distance_m(), 3.0 * C);
    // Gaps from 0.1·C to 2·C, closing and opening, no mass limit: p = −μ·l²·ġ/g³.
    let gaps: Vec<f64> = (1..=20).map(|i| 0.1 * C * i as f64).collect();
    let mut worst: f64 = 0.0;
    for rate in [-0.3, -0.01, 0.02] {
        let rates = vec![rate; gaps.len()];
        let zeros = vec![0.0; gaps.len()];
        let area = vec![1e-6; gaps.len()];
        let mass = vec![f64::INFINITY; gaps.len()];
        let batch = ContactBatch {
            gap_m: &gaps,
            gap_rate_m_s: &rates,
            penalty_pa_per_m: &zeros,
            time_s: 0.0,
            area_m2: &area,
            mass_kg: &mass,
            time_step_s: 1e-7,
        };
        let mut p = vec![0.0; gaps.len()];
        law.pressure(&batch, &mut p).unwrap();
        for (g, p) in gaps.iter().zip(&p) {
            let exact = -MU * L * L * rate / g.powi(3);
            worst = worst.max(rel(*p, exact));
        }
    }
    eprintln!("plugin film law vs −μl²ġ/g³: worst relative error {worst:.2e}");
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn film_formula_plugin_squeeze_force_matches_short_bearing_and_builtin() {
    let registry = film_registry();
    let edot = 0.01;
    for eps in [0.0, 0.3, 0.5, 0.7] {
        let f_plugin = squeeze_force(&mut squeeze_model_with(
            eps * C,
            edot,
            plugin_film(&registry, true),
        ));
        let mut g = SqueezeFilm::new(MU, L, C);
        g.full_film = true;
        let mut table_law = OilFilmLaw::new(g.table().unwrap());
        table_law.separation = Separation::Table;
        let f_builtin = squeeze_force(&mut squeeze_model_with(eps * C, edot, Box::new(table_law)));
        let exact = full_film_force(eps, edot);
        eprintln!(
            "ε = {eps}: plugin {f_plugin:.6e} N ({:.4} % off the formula), built-in table {f_builtin:.6e} N ({:.4} %)",
            100.0 * rel(f_plugin, exact),
            100.0 * rel(f_builtin, exact)
        );
        // The plugin evaluates the law exactly; what is left is the 48-facet discretisation.
        assert!(rel(f_plugin, exact) < 0.01, "ε = {eps}");
        assert!(rel(f_plugin, f_builtin) < 0.01, "ε = {eps}");
    }
}

fn wear_registry() -> Registry {
    registry_with(&[&plugin("power-law-wear")])
}

fn power_law(registry: &Registry, k: f64, a: f64, b: f64) -> Box<dyn WearLaw> {
    let mut v = Vec::new();
    let s = setup(
        registry,
        "plugin.power_law_wear",
        &[("k", k), ("a", a), ("b", b), ("p_ref", 1e7), ("v_ref", 1.5)],
        &mut v,
    );
    registry
        .law("plugin.power_law_wear")
        .unwrap()
        .create_wear(&s)
        .unwrap()
}

#[test]
fn power_law_wear_with_unit_exponents_equals_archard() {
    let registry = wear_registry();
    let k = 1e-3;
    let plugin_run = sliding_block_run(power_law(&registry, k, 1.0, 1.0), 2e-4);
    let builtin_run = sliding_block_run(Box::new(ArchardWear::new(k)), 2e-4);
    let depth = |s: &percussim_core::structure::Structure| {
        s.contacts()[0].sides[0]
            .wear
            .as_ref()
            .unwrap()
            .depth_m
            .clone()
    };
    let (a, b) = (depth(&plugin_run), depth(&builtin_run));
    let scale = b.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    let worst = a
        .iter()
        .zip(&b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs() / scale));
    eprintln!("power-law wear (a = b = 1) vs Archard: worst nodal depth difference {worst:.2e} of the largest depth {scale:.3e} m");
    assert!(scale > 0.0);
    assert!(worst < 1e-12, "{worst}");
}

#[test]
fn power_law_wear_follows_its_law() {
    // a = 2, b = 1: ẇ = k·p_ref·(p/p_ref)²·v/H; with p ramped linearly over T_RAMP then held,
    // ∫p² dt = P²·(t − 2/3·T_RAMP).
    let registry = wear_registry();
    let (k, p_ref) = (1e-3, 1e7);
    let s = sliding_block_run(power_law(&registry, k, 2.0, 1.0), 1e-3);
    let t = s.time_s();
    let exact = k * V * P * P / p_ref * (t - 2.0 / 3.0 * T_RAMP) / HARDNESS;
    let side = &s.contacts()[0].sides[0];
    let summary = s.contacts()[0].wear_summary().unwrap();
    let area: f64 = side.slave_area_m2.iter().sum();
    let mean = summary.worn_volume_m3 / area;
    eprintln!(
        "power-law wear a = 2: mean depth {mean:.6e} m vs {exact:.6e} ({:.3} %)",
        100.0 * rel(mean, exact)
    );
    assert!(rel(mean, exact) < 0.02);
}

/// A piston tube (outer radius 20 mm) at eccentricity `e` along x in a liner tube (bore 20.2 mm),
/// with the gap parametrised by `parametriser`.
fn gap_model(parametriser: &str, e: f64) -> String {
    format!(
        r#"
[structure]
end_time_s = 1e-6

[[structure.material]]
name = "steel"
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7850.0

[[structure.part]]
name = "piston"
material = "steel"
mesh = {{ kind = "tube", inner_radius_m = 0.015, outer_radius_m = 0.02, length_m = 0.03, circumferential_divisions = 36, radial_divisions = 1, axial_divisions = 3 }}
offset_m = [{e}, 0.0, -0.005]

[[structure.part]]
name = "liner"
material = "steel"
mesh = {{ kind = "tube", inner_radius_m = 0.0202, outer_radius_m = 0.0252, length_m = 0.02, circumferential_divisions = 48, radial_divisions = 1, axial_divisions = 2 }}

[[structure.gap]]
name = "seal"
liner = "liner.inner"
piston = "piston.outer"
{parametriser}
"#
    )
}

#[derive(serde::Deserialize)]
struct Wrapper {
    structure: StructureSection,
}

fn gap_signals(source: &str, registry: &Registry) -> [f64; 4] {
    let w: Wrapper = toml::from_str(source).unwrap();
    let mut s = w
        .structure
        .build_with(std::path::Path::new("."), registry)
        .unwrap_or_else(|e| panic!("{e}"));
    let seal = s.gap_id("seal").unwrap();
    s.update_gaps().unwrap();
    s.gap_signals(seal)
}

#[test]
fn centroid_gap_plugin_is_exact_on_circles_and_agrees_with_cylinder_fit() {
    let registry = registry_with(&[&plugin("centroid-gap")]);
    let e = 5e-5;
    let plugin_gap = gap_signals(
        &gap_model("parametriser = \"plugin.centroid_gap\"", e),
        &registry,
    );
    let fitted = gap_signals(&gap_model("", e), &registry);
    let h = 0.0202 - 0.02;
    eprintln!(
        "centroid gap: h = {:.9e} (exact {h:.9e}), e = {:.9e} (exact {e:.9e}), overlap {:.6e}; cylinder fit h = {:.9e}, e = {:.9e}",
        plugin_gap[0], plugin_gap[1], plugin_gap[3], fitted[0], fitted[1]
    );
    assert!(rel(plugin_gap[0], h) < 1e-9);
    assert!(rel(plugin_gap[1], e) < 1e-9);
    assert_eq!(plugin_gap[2], 0.0);
    assert!((plugin_gap[3] - 0.02).abs() < 1e-12);
    assert!(rel(plugin_gap[0], fitted[0]) < 1e-6);
    assert!(rel(plugin_gap[1], fitted[1]) < 1e-4);
}

fn build_error(source: &str, registry: &Registry) -> String {
    let w: Wrapper = toml::from_str(source).unwrap();
    match w.structure.build_with(std::path::Path::new("."), registry) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn law_errors_name_the_problem() {
    let registry = registry_with(&[&plugin("centroid-gap"), &plugin("power-law-wear")]);
    let cases = [
        (
            "parametriser = \"plugin.nope\"",
            "unknown gap parametriser 'plugin.nope'; known: cylinder_fit, plugin.centroid_gap",
        ),
        (
            "parametriser = \"plugin.power_law_wear\"",
            "'plugin.power_law_wear' is a wear law, not a gap parametriser",
        ),
        (
            "parametriser = \"plugin.centroid_gap\"\nparameters = { axis_w = 1.0 }",
            "gap parametriser 'plugin.centroid_gap' has parameters: axis_x, axis_y, axis_z",
        ),
        (
            "parametriser = \"plugin.centroid_gap\"\nparameters = { axis_x = 2.0 }",
            "2 is outside [-1, 1]",
        ),
        (
            "parametriser = \"plugin.centroid_gap\"\nparameters = { axis_z = 0.0 }",
            "the axis direction must not be zero",
        ),
    ];
    for (extra, expected) in cases {
        let e = build_error(&gap_model(extra, 0.0), &registry);
        assert!(e.contains(expected), "{e}\n  expected: {expected}");
        assert!(e.contains("gap 'seal'"), "{e}");
    }
    // Without the plugin loaded: the hint says how to load it.
    let e = build_error(
        &gap_model("parametriser = \"plugin.centroid_gap\"", 0.0),
        &percussim_components::builtin_registry(),
    );
    assert!(e.contains("--plugin"), "{e}");
}

#[test]
fn plugin_laws_clash_and_are_listed() {
    let path = plugin("power-law-wear");
    let mut registry = registry_with(&[&path]);
    let e = registry.load_plugin(&path).unwrap_err().to_string();
    assert!(
        e.contains("type `plugin.power_law_wear`") && e.contains("clashes"),
        "{e}"
    );
    let md = percussim_core::reference::component_reference_markdown(&registry);
    assert!(
        md.contains("## `plugin.power_law_wear` (wear law, plugin "),
        "{md}"
    );
    assert!(
        md.contains("| `a` | - | 1 | [0, 10] | pressure exponent |"),
        "{md}"
    );
    // The wear table a plugin law would get from a model, checked against its metadata.
    let law = registry.law("plugin.power_law_wear").unwrap();
    let mut v = Vec::new();
    let s = setup(&registry, "plugin.power_law_wear", &[("k", 1e-4)], &mut v);
    assert_eq!(s.params, [1e-4, 1.0, 1.0, 1e6, 1.0]);
    let wear = law.create_wear(&s).unwrap();
    let mut rate = [0.0];
    wear.wear_rate(
        &WearBatch {
            pressure_pa: &[3e6],
            sliding_speed_m_s: &[0.5],
            hardness_pa: &[2e9],
            in_contact: &[true],
            depth_m: &[0.0],
            sliding_distance_m: &[0.0],
            node: &[0],
            time_step_s: 1e-7,
            time_s: 0.0,
        },
        &mut WearHistory::new(&mut [], 0),
        &mut rate,
    )
    .unwrap();
    assert!(rel(rate[0], 1e-4 * 3e6 * 0.5 / 2e9) < 1e-12);
    assert_eq!(wear.name(), "plugin.power_law_wear");
    assert_eq!(wear.parameters()[1], ("a".to_string(), 1.0));
}
