//! Example plugins against equivalent built-ins and against their own laws.

use percussim_core::network::Recording;

use super::build::plugin;
use super::{build_with, column, max_rel_diff, registry_with, run_with};

/// supply (100 bar) → orifice `o1` → volume `vol` (2 ports, filling from 1 bar) → orifice `o2`
/// → tank, with the orifice and volume types given.
fn chain(orifice: &str, orifice_params: &str, volume: &str, volume_params: &str) -> String {
    format!(
        r#"
        [simulation]
        time_step_s = 1e-6
        stop_time_s = 5e-3
        [[component]]
        name = "supply"
        type = "hydraulic.pressure_source"
        parameters = {{ p = 100e5 }}
        [[component]]
        name = "o1"
        type = "{orifice}"
        parameters = {{ {orifice_params} }}
        [[component]]
        name = "vol"
        type = "{volume}"
        parameters = {{ V = 2e-5, beta = 1.2e9, alpha = 0.05, p0 = 1e5 {volume_params} }}
        [[component]]
        name = "o2"
        type = "{orifice}"
        parameters = {{ {orifice_params} }}
        [[component]]
        name = "tank"
        type = "hydraulic.tank"
        [network]
        connections = [["supply.P1", "o1.P1"], ["o1.P2", "vol.P1"], ["vol.P1", "o2.P1"], ["o2.P2", "tank.P1"]]
        [record]
        variables = ["vol.p", "o1.q", "o2.q", "o1.dp"]
        "#
    )
}

const ORIFICE: &str = "A = 2e-6, Cq = 0.65, rho = 870, p_cr = 1e4";

fn assert_same(a: &Recording, b: &Recording, tol: f64, what: &str) -> f64 {
    let mut worst = 0.0_f64;
    for name in ["vol.p", "o1.q", "o2.q"] {
        let d = max_rel_diff(a, b, name, name);
        eprintln!("{what}: {name} max relative difference {d:.3e}");
        assert!(d <= tol, "{what}: {name} differs by {d:e} > {tol:e}");
        worst = worst.max(d);
    }
    worst
}

/// `plugin.turbulent_orifice` (the built-in's law in a plugin) gives the built-in's results
/// through the ABI: same arithmetic, so bit for bit (asserted ≤ 1e-12).
#[test]
fn plugin_turbulent_orifice_equals_builtin() {
    let registry = registry_with(&[&plugin("tabulated-orifice")]);
    let builtin = run_with(
        &chain(
            "hydraulic.turbulent_orifice",
            ORIFICE,
            "hydraulic.volume",
            "",
        ),
        &registry,
    );
    let plugged = run_with(
        &chain("plugin.turbulent_orifice", ORIFICE, "hydraulic.volume", ""),
        &registry,
    );
    let p = column(&builtin, "vol.p");
    assert!(
        p[p.len() - 1] > 30e5,
        "the volume fills: {}",
        p[p.len() - 1]
    );
    assert_same(&plugged, &builtin, 1e-12, "plugin.turbulent_orifice");
}

/// `q = Ks·Δp/(Δp²+p_cr²)^(1/4)` sampled on `0..=dp_max` with `n` points spaced
/// quadratically (dense in the laminar region near 0), as TOML lists.
fn sampled_orifice_table(n: usize, dp_max: f64) -> (Vec<f64>, Vec<f64>, String) {
    let ks = 0.65 * 2e-6 * (2.0_f64 / 870.0).sqrt();
    let p_cr = 1e4_f64;
    let dp: Vec<f64> = (0..n)
        .map(|k| dp_max * (k as f64 / (n - 1) as f64).powi(2))
        .collect();
    let q: Vec<f64> = dp
        .iter()
        .map(|&x| ks * x / (x * x + p_cr * p_cr).sqrt().sqrt())
        .collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let params = format!("dp = [{}], q = [{}]", list(&dp), list(&q));
    (dp, q, params)
}

/// Linear interpolation of an odd-extended table (independent of the plugin's code).
fn table_law(dp: &[f64], q: &[f64], x: f64) -> f64 {
    let (s, x) = (x.signum(), x.abs());
    let k = dp
        .iter()
        .position(|&d| d >= x)
        .unwrap_or(dp.len() - 1)
        .max(1);
    s * (q[k - 1] + (q[k] - q[k - 1]) * (x - dp[k - 1]) / (dp[k] - dp[k - 1]))
}

/// `plugin.tabulated_orifice` with a table sampled from the built-in's smooth law: (a) at every
/// recorded step its flow is the exact table law of its pressure drop (≤ 1e-9 relative to the
/// largest flow); (b) the whole run follows the built-in `hydraulic.turbulent_orifice` up to the
/// interpolation error of the 4001-point table (≤ 1e-5).
#[test]
fn tabulated_orifice_follows_table_law_and_builtin() {
    let registry = registry_with(&[&plugin("tabulated-orifice")]);
    let (dp, q, table) = sampled_orifice_table(4001, 120e5);
    let tab = run_with(
        &chain("plugin.tabulated_orifice", &table, "hydraulic.volume", ""),
        &registry,
    );
    let (q1, dp1) = (column(&tab, "o1.q"), column(&tab, "o1.dp"));
    let q_scale = q1.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let law_err = q1
        .iter()
        .zip(&dp1)
        .map(|(&qv, &d)| (qv - table_law(&dp, &q, d)).abs() / q_scale)
        .fold(0.0_f64, f64::max);
    eprintln!("tabulated orifice vs exact table law: max relative error {law_err:.3e}");
    assert!(law_err <= 1e-9, "table law error {law_err:e}");

    let builtin = run_with(
        &chain(
            "hydraulic.turbulent_orifice",
            ORIFICE,
            "hydraulic.volume",
            "",
        ),
        &registry,
    );
    assert_same(&tab, &builtin, 1e-5, "tabulated orifice vs built-in");
}

/// A table given for negative and positive Δp is used as given; flow reverses through it.
#[test]
fn tabulated_orifice_full_table_and_reverse_flow() {
    let registry = registry_with(&[&plugin("tabulated-orifice")]);
    // A laminar law q = 1e-11·Δp, steeper for reverse flow (a crude check valve).
    let model = r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 1e-3
        [[component]]
        name = "high"
        type = "hydraulic.pressure_source"
        parameters = { p = 20e5 }
        [[component]]
        name = "low"
        type = "hydraulic.pressure_source"
        parameters = { p = 100e5 }
        [[component]]
        name = "o"
        type = "plugin.tabulated_orifice"
        parameters = { dp = [-1e7, 0, 1e7], q = [-4e-4, 0, 1e-4] }
        [network]
        connections = [["high.P1", "o.P1"], ["o.P2", "low.P1"]]
        "#;
    let rec = run_with(model, &registry);
    let q = column(&rec, "o.q");
    let expected = -4e-4 * 80e5 / 1e7;
    let err = (q[q.len() - 1] / expected - 1.0).abs();
    eprintln!("full-table reverse flow: relative error {err:.3e}");
    assert!(err < 1e-12, "q = {} expected {expected}", q[q.len() - 1]);
}

/// `plugin.aerated_volume` with `x_air = 0` is `hydraulic.volume`, bit for bit (≤ 1e-12
/// asserted), with two ports (the chain) and with one (a flow source filling it).
#[test]
fn aerated_volume_without_air_equals_builtin_volume() {
    let registry = registry_with(&[&plugin("aerated-cavity")]);
    let builtin = run_with(
        &chain(
            "hydraulic.turbulent_orifice",
            ORIFICE,
            "hydraulic.volume",
            "",
        ),
        &registry,
    );
    let aerated = run_with(
        &chain(
            "hydraulic.turbulent_orifice",
            ORIFICE,
            "plugin.aerated_volume",
            ", x_air = 0",
        ),
        &registry,
    );
    assert_same(
        &aerated,
        &builtin,
        1e-12,
        "aerated volume (x_air = 0, 2 ports)",
    );

    let single = |ty: &str, extra: &str| {
        format!(
            r#"
            [simulation]
            time_step_s = 1e-6
            stop_time_s = 2e-3
            [[component]]
            name = "pump"
            type = "hydraulic.flow_source"
            parameters = {{ q = 1e-5 }}
            [[component]]
            name = "vol"
            type = "{ty}"
            parameters = {{ V = 1e-4, beta = 1.4e9, alpha = 0.1, p0 = 1e5 {extra} }}
            [network]
            connections = [["pump.P1", "vol.P1"]]
            [record]
            variables = ["vol.p"]
            "#
        )
    };
    let a = run_with(&single("plugin.aerated_volume", ", x_air = 0"), &registry);
    let b = run_with(&single("hydraulic.volume", ""), &registry);
    let d = max_rel_diff(&a, &b, "vol.p", "vol.p");
    eprintln!("aerated volume (x_air = 0, 1 port): max relative difference {d:.3e}");
    assert!(d <= 1e-12);
}

/// `β_eff(p) = (1+r)/(1/β + r/(n·p))`, `r = x/(1−x)·(p_ref/p)^(1/n)` (written independently).
fn beta_eff(p: f64, beta: f64, x: f64, p_ref: f64, n: f64) -> f64 {
    let r = x / (1.0 - x) * (p_ref / p).powf(1.0 / n);
    (1.0 + r) / (1.0 / beta + r / (n * p))
}

/// A constant flow into an aerated volume: the pressure follows `dp/dt = β_eff(p)·q/V`
/// (integrated by RK4 on a fine step) within 1 %, and the recorded rate matches
/// `β_eff(p)·q/V` within 1 % along the way, from 1 bar (air-dominated, β_eff ≈ 7 MPa) up to
/// where the oil dominates.
#[test]
fn aerated_volume_follows_dp_dt_law() {
    let registry = registry_with(&[&plugin("aerated-cavity")]);
    let (v, q, beta, x, p_ref, n, p0) = (1e-4, 1e-3, 1.4e9, 0.02, 1e5, 1.4, 1e5);
    let dt = 1e-6;
    let stop = 2.5e-3;
    let model = format!(
        r#"
        [simulation]
        time_step_s = {dt:e}
        stop_time_s = {stop:e}
        [[component]]
        name = "pump"
        type = "hydraulic.flow_source"
        parameters = {{ q = {q:e} }}
        [[component]]
        name = "vol"
        type = "plugin.aerated_volume"
        parameters = {{ V = {v:e}, beta = {beta:e}, x_air = {x}, p_ref = {p_ref:e}, n = {n}, alpha = 0, p0 = {p0:e} }}
        [network]
        connections = [["pump.P1", "vol.P1"]]
        [record]
        variables = ["vol.p", "vol.beta_eff"]
        "#
    );
    let rec = run_with(&model, &registry);
    let (t, p, be) = (
        column(&rec, "time_s"),
        column(&rec, "vol.p"),
        column(&rec, "vol.beta_eff"),
    );
    // Reference: RK4 of dp/dt = β_eff(p)·q/V with h = Δt/10.
    let f = |p: f64| beta_eff(p, beta, x, p_ref, n) * q / v;
    let (mut pr, h) = (p0, dt / 10.0);
    let mut worst_p = 0.0_f64;
    let mut worst_rate = 0.0_f64;
    let mut k = 0usize;
    for i in 1..t.len() {
        while (k as f64) * h < t[i] - 0.5 * h {
            let k1 = f(pr);
            let k2 = f(pr + 0.5 * h * k1);
            let k3 = f(pr + 0.5 * h * k2);
            let k4 = f(pr + h * k3);
            pr += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            k += 1;
        }
        worst_p = worst_p.max((p[i] / pr - 1.0).abs());
        if i + 1 < t.len() && i % 500 == 0 {
            let rate = (p[i + 1] - p[i - 1]) / (t[i + 1] - t[i - 1]);
            let law = f(p[i]);
            worst_rate = worst_rate.max((rate / law - 1.0).abs());
            assert!((be[i] / beta_eff(p[i], beta, x, p_ref, n) - 1.0).abs() < 1e-12);
        }
    }
    let p_end = p[p.len() - 1];
    eprintln!(
        "aerated volume: p {:.3e} → {:.3e} Pa, β_eff {:.3e} → {:.3e} Pa; max error vs RK4 {worst_p:.3e}, \
         max dp/dt error {worst_rate:.3e}",
        p[0],
        p_end,
        be[0],
        be[be.len() - 1]
    );
    assert!(p_end > 50e5, "the volume pressurises: {p_end}");
    assert!(be[be.len() - 1] > 20.0 * be[0], "β_eff rises with pressure");
    assert!(worst_p < 0.01, "pressure error {worst_p:e}");
    assert!(worst_rate < 0.01, "rate error {worst_rate:e}");
}

/// Two plugins in one process, both types in one model: equal to the built-in model.
#[test]
fn two_plugins_in_one_model() {
    let registry = registry_with(&[&plugin("tabulated-orifice"), &plugin("aerated-cavity")]);
    let both = run_with(
        &chain(
            "plugin.turbulent_orifice",
            ORIFICE,
            "plugin.aerated_volume",
            ", x_air = 0",
        ),
        &registry,
    );
    let builtin = run_with(
        &chain(
            "hydraulic.turbulent_orifice",
            ORIFICE,
            "hydraulic.volume",
            "",
        ),
        &registry,
    );
    assert_same(&both, &builtin, 1e-12, "two plugins");
    // And a tabulated orifice feeding an aerated volume runs and fills it.
    let (_, _, table) = sampled_orifice_table(201, 120e5);
    let built = build_with(
        &chain(
            "plugin.tabulated_orifice",
            &table,
            "plugin.aerated_volume",
            ", x_air = 0.01",
        ),
        &registry,
    );
    let mut sim = built.simulation;
    sim.run_until(built.stop_time_s, &mut |_| {}).unwrap();
    let p = column(&sim.recorder.recording, "vol.p");
    assert!(p[p.len() - 1] > 10e5 && p[p.len() - 1] < 100e5);
}
