//! Signal blocks against exact values.

use std::f64::consts::PI;

use percussim_tests::{build_error, rel, run};

/// Largest `|a − b|` over two columns.
fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Sine: `offset + A·sin(2πft + φ)` at every recorded time, and at t = 0.05 s exactly
/// `1 + 2·cos(0.3)`.
#[test]
fn sine_exact_values() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-3
        stop_time_s = 0.2
        [[component]]
        name = "s"
        type = "signal.sine"
        parameters = { amplitude = 2.0, frequency = 5.0, phase = 0.3, offset = 1.0 }
        [record]
        variables = ["s.out"]
    "#);
    let (t, y) = (rec.column(0), rec.column_by_name("s.out").unwrap());
    let expected: Vec<f64> = t
        .iter()
        .map(|t| 1.0 + 2.0 * (2.0 * PI * 5.0 * t + 0.3).sin())
        .collect();
    let err = max_abs_diff(&y, &expected);
    println!("sine_exact_values: max error {err:.2e}");
    assert!(err < 1e-12, "sine off by {err}");
    assert_eq!(
        y[0],
        1.0 + 2.0 * 0.3_f64.sin(),
        "value at t = 0 (written at initialisation)"
    );
    let i = t.iter().position(|&t| (t - 0.05).abs() < 1e-9).unwrap();
    assert!(
        (y[i] - (1.0 + 2.0 * 0.3_f64.cos())).abs() < 1e-12,
        "y(0.05) = {}",
        y[i]
    );
    let i = t.iter().position(|&t| (t - 0.15).abs() < 1e-9).unwrap();
    assert!(
        (y[i] - (1.0 - 2.0 * 0.3_f64.cos())).abs() < 1e-12,
        "y(0.15) = {}",
        y[i]
    );
}

/// Step and ramp: exact values before, during and after.
#[test]
fn step_and_ramp_exact_values() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-3
        stop_time_s = 0.05
        [[component]]
        name = "st"
        type = "signal.step"
        parameters = { y_before = 2.0, y_after = -3.0, t_step = 0.0105 }
        [[component]]
        name = "r"
        type = "signal.ramp"
        parameters = { y_start = 1.0, y_end = 5.0, t_start = 0.01, t_end = 0.03 }
        [record]
        variables = ["st.out", "r.out"]
    "#);
    let t = rec.column(0);
    let (st, r) = (
        rec.column_by_name("st.out").unwrap(),
        rec.column_by_name("r.out").unwrap(),
    );
    for i in 0..t.len() {
        let want_step = if t[i] < 0.0105 { 2.0 } else { -3.0 };
        assert_eq!(st[i], want_step, "step at t = {}", t[i]);
        let want_ramp = if t[i] <= 0.01 {
            1.0
        } else if t[i] >= 0.03 {
            5.0
        } else {
            1.0 + 4.0 * (t[i] - 0.01) / 0.02
        };
        assert!(
            (r[i] - want_ramp).abs() < 1e-12,
            "ramp at t = {}: {} vs {want_ramp}",
            t[i],
            r[i]
        );
    }
    let i = t.iter().position(|&t| (t - 0.02).abs() < 1e-9).unwrap();
    assert!((r[i] - 3.0).abs() < 1e-12, "ramp midpoint {}", r[i]);
    assert_eq!(
        st.iter().filter(|&&v| v == 2.0).count(),
        11,
        "t = 0 … 0.010 before the step"
    );
}

/// Gain, sum (in1 − in2 and in1 + in2) and product against exact arithmetic, on time-varying
/// inputs; the blocks are declared in reverse of their data flow, so a wrong sort order would
/// show as a one-step lag.
#[test]
fn gain_sum_product_exact() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-3
        stop_time_s = 0.1
        [[component]]
        name = "prod"
        type = "signal.product"
        [[component]]
        name = "diff"
        type = "signal.sum"
        parameters = { sign2 = -1.0 }
        [[component]]
        name = "add"
        type = "signal.sum"
        [[component]]
        name = "gain"
        type = "signal.gain"
        parameters = { k = -2.5 }
        [[component]]
        name = "c"
        type = "signal.constant"
        parameters = { value = 3.0 }
        [[component]]
        name = "s"
        type = "signal.sine"
        parameters = { amplitude = 1.5, frequency = 7.0 }
        [network]
        connections = [
            ["s.out", "gain.in"],
            ["gain.out", "diff.in1"], ["c.out", "diff.in2"],
            ["s.out", "add.in1"], ["c.out", "add.in2"],
            ["diff.out", "prod.in1"], ["add.out", "prod.in2"],
        ]
        [record]
        variables = ["gain.out", "diff.out", "add.out", "prod.out"]
    "#);
    let t = rec.column(0);
    let col = |n: &str| rec.column_by_name(n).unwrap();
    let (g, d, a, p) = (
        col("gain.out"),
        col("diff.out"),
        col("add.out"),
        col("prod.out"),
    );
    for i in 0..t.len() {
        let s = 1.5 * (2.0 * PI * 7.0 * t[i]).sin();
        assert_eq!(g[i], -2.5 * s, "gain at t = {}", t[i]);
        assert_eq!(d[i], -2.5 * s - 3.0, "in1 − in2 at t = {}", t[i]);
        assert_eq!(a[i], s + 3.0, "in1 + in2 at t = {}", t[i]);
        assert_eq!(
            p[i],
            (-2.5 * s - 3.0) * (s + 3.0),
            "product at t = {}",
            t[i]
        );
    }
}

/// Table: linear interpolation between breakpoints, clamped outside, driven by a ramp from −1 to 4.
#[test]
fn table_interpolation_and_clamping() {
    let rec = run(r#"
        [simulation]
        time_step_s = 1e-3
        stop_time_s = 1.2
        [[component]]
        name = "r"
        type = "signal.ramp"
        parameters = { y_start = -1.0, y_end = 4.0, t_start = 0.1, t_end = 1.1 }
        [[component]]
        name = "tab"
        type = "signal.table"
        parameters = { x = [0.0, 1.0, 3.0], y = [10.0, 20.0, 0.0] }
        [network]
        connections = [["r.out", "tab.in"]]
        [record]
        variables = ["r.out", "tab.out"]
    "#);
    let (u, y) = (
        rec.column_by_name("r.out").unwrap(),
        rec.column_by_name("tab.out").unwrap(),
    );
    let exact = |u: f64| {
        if u <= 0.0 {
            10.0
        } else if u <= 1.0 {
            10.0 + 10.0 * u
        } else if u <= 3.0 {
            20.0 - 10.0 * (u - 1.0)
        } else {
            0.0
        }
    };
    let expected: Vec<f64> = u.iter().map(|&u| exact(u)).collect();
    let err = max_abs_diff(&y, &expected);
    println!("table_interpolation_and_clamping: max error {err:.2e}");
    assert!(err < 1e-12, "table off by {err}");
    // The ramp covers both clamped ends and both segments.
    assert_eq!(y[0], 10.0);
    assert_eq!(*y.last().unwrap(), 0.0);
    assert!(
        y.iter().any(|&v| (v - 20.0).abs() < 1e-9),
        "passes the peak at x = 1"
    );
    let i = u.iter().position(|&u| (u - 2.0).abs() < 1e-9).unwrap();
    assert!((y[i] - 10.0).abs() < 1e-9, "y(2) = {}", y[i]);
}

/// A table whose x is not strictly increasing is refused with a message naming the offending entry.
#[test]
fn table_refuses_non_increasing_x() {
    let err = build_error(
        r#"
        [simulation]
        time_step_s = 1e-3
        stop_time_s = 1.0
        [[component]]
        name = "c"
        type = "signal.constant"
        [[component]]
        name = "tab"
        type = "signal.table"
        parameters = { x = [0.0, 2.0, 2.0, 3.0], y = [1.0, 2.0, 3.0, 4.0] }
        [network]
        connections = [["c.out", "tab.in"]]
    "#,
    )
    .to_string();
    assert!(
        err.contains("strictly increasing") && err.contains("x[2] = 2"),
        "{err}"
    );
    let err = build_error(
        r#"
        [simulation]
        time_step_s = 1e-3
        stop_time_s = 1.0
        [[component]]
        name = "c"
        type = "signal.constant"
        [[component]]
        name = "tab"
        type = "signal.table"
        parameters = { x = [0.0, 1.0], y = [1.0, 2.0, 3.0] }
        [network]
        connections = [["c.out", "tab.in"]]
    "#,
    )
    .to_string();
    assert!(err.contains("x has 2 values but y has 3"), "{err}");
}

/// First-order low-pass, unit step at t = 0: `1 − exp(−t/τ)` within 1 % at t = τ/2, τ, 2τ, 5τ.
#[test]
fn low_pass_step_response() {
    let f_c = 15.0;
    let tau = 1.0 / (2.0 * PI * f_c);
    let rec = run(&format!(
        r#"
        [simulation]
        time_step_s = 1e-5
        stop_time_s = 0.06
        [[component]]
        name = "st"
        type = "signal.step"
        parameters = {{ y_before = 0.0, y_after = 1.0, t_step = 0.0 }}
        [[component]]
        name = "lp"
        type = "signal.low_pass"
        parameters = {{ f_c = {f_c} }}
        [network]
        connections = [["st.out", "lp.in"]]
        [record]
        variables = ["lp.out", "lp.tau"]
    "#
    ));
    let (t, y) = (rec.column(0), rec.column_by_name("lp.out").unwrap());
    assert!(rel(rec.column_by_name("lp.tau").unwrap()[0], tau) < 1e-12);
    let mut worst = 0.0_f64;
    for k in [0.5, 1.0, 2.0, 5.0] {
        // Interpolate the recording at t = k·τ.
        let tk = k * tau;
        let i = t.iter().position(|&ti| ti >= tk).unwrap();
        let yk = y[i - 1] + (y[i] - y[i - 1]) * (tk - t[i - 1]) / (t[i] - t[i - 1]);
        let exact = 1.0 - (-k).exp();
        worst = worst.max(rel(yk, exact));
        assert!(rel(yk, exact) < 0.01, "y({k}τ) = {yk}, expected {exact}");
    }
    println!("low_pass_step_response: worst relative error {worst:.2e}");
}
