//! Closed-loop claims of issue 3 on the paper scenario (config/scenarios/paper.yaml),
//! through the `hybrid-smc simulate` binary. Each run simulates ≤ 2 s (≈0.3 s wall in
//! release); independent runs go in parallel threads.
use std::path::PathBuf;
use std::process::Command;

use serde_json::Value;

fn scenario() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/scenarios/paper.yaml")
}

struct Run {
    summary: Value,
    /// (t, s1 components from the true state, tau)
    trace: Vec<(f64, Vec<f64>, Vec<f64>)>,
}

fn run(tag: &str, args: &[&str]) -> Run {
    let out = std::env::temp_dir().join(format!("hybrid-smc-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let st = Command::new(env!("CARGO_BIN_EXE_hybrid-smc"))
        .arg("simulate")
        .arg("--scenario")
        .arg(scenario())
        .arg("--out")
        .arg(&out)
        .args(["--no-figures", "--quiet"])
        .args(args)
        .status()
        .expect("run hybrid-smc");
    // exit 1 = not converged (still writes the files); 2 = bad input
    assert!(st.code() == Some(0) || st.code() == Some(1), "{tag}: exit {:?}", st.code());
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let s1_cols: Vec<usize> = head.iter().enumerate().filter(|(_, h)| h.starts_with("s1_") && !h.starts_with("s1_meas")).map(|(i, _)| i).collect();
    let tau_cols: Vec<usize> = head.iter().enumerate().filter(|(_, h)| h.starts_with("tau_")).map(|(i, _)| i).collect();
    let trace = lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[0], s1_cols.iter().map(|&i| f[i]).collect(), tau_cols.iter().map(|&i| f[i]).collect())
        })
        .collect();
    let _ = std::fs::remove_dir_all(&out);
    Run { summary, trace }
}

fn num(v: &Value, k: &str) -> f64 {
    v[k].as_f64().unwrap_or_else(|| panic!("{k} missing or null in {v:#}"))
}

/// max over components of sup |s1_i| for t in [t0, end]
fn s1_sup_from(r: &Run, t0: f64) -> f64 {
    r.trace.iter().filter(|x| x.0 >= t0).flat_map(|x| x.1.iter().map(|s| s.abs())).fold(0.0, f64::max)
}

#[test]
fn paper_scenario_at_1ms_meets_the_claims() {
    // defaults: T = 1 ms, plant masses 1.2x, friction and sensor noise on
    let r = run("paper", &["--duration-s", "2"]);
    let s = &r.summary;
    assert_eq!(s["plant_mass_scale"].as_f64(), Some(1.2));
    assert!(s["converged"].as_bool().unwrap(), "{s:#}");
    assert!(num(s, "s1_settle_time_s") <= 1.0, "{s:#}");
    assert!(num(s, "force_settle_0_5n_time_s") <= 0.5, "{s:#}");
    assert!(num(s, "lambda_min_after_contact_n") >= 0.0, "{s:#}");
    // τ continuous: |Δτ| per period ≤ largest gain × T (α·WM = 90 N·m/s here, K2 = 30)
    let largest_gain = 1.5 * 60.0f64;
    assert!(num(s, "tau_step_max_abs") <= largest_gain * 1e-3 * (1.0 + 1e-9), "{s:#}");
    assert!(num(s, "tau_total_variation_per_s") < 300.0, "{s:#}");
    assert!(num(s, "constraint_residual_max_m") < 1e-6, "{s:#}");
}

#[test]
fn same_gains_converge_over_plant_mass_and_force_range() {
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("m08", vec!["--plant-mass-scale", "0.8"]),
        ("m13", vec!["--plant-mass-scale", "1.3"]),
        ("f05", vec!["--force", "5"]),
        ("f20", vec!["--force", "20"]),
    ];
    let hs: Vec<_> = cases
        .into_iter()
        .map(|(tag, mut a)| {
            std::thread::spawn(move || {
                a.extend(["--duration-s", "2"]);
                (tag, run(tag, &a).summary)
            })
        })
        .collect();
    for h in hs {
        let (tag, s) = h.join().unwrap();
        assert!(s["converged"].as_bool().unwrap(), "{tag}: {s:#}");
        assert!(num(&s, "s1_settle_time_s") <= 1.0, "{tag}: {s:#}");
        assert!(num(&s, "force_band_settle_time_s") <= 0.5, "{tag}: {s:#}");
        assert!(num(&s, "lambda_min_after_contact_n") > 0.0, "{tag}: {s:#}");
    }
}

#[test]
fn second_order_vs_first_order_chattering_and_sampling_accuracy() {
    // ideal sensors so that the accuracy floor is the sampling one; sup |s1| over [1, 2] s
    let cases = [
        ("so1", "second-order", "1"),
        ("so025", "second-order", "0.25"),
        ("fo1", "first-order", "1"),
        ("fo025", "first-order", "0.25"),
    ];
    let hs: Vec<_> = cases
        .iter()
        .map(|&(tag, law, t)| {
            std::thread::spawn(move || {
                let r = run(tag, &["--controller", law, "--period-ms", t, "--noise-scale", "0", "--duration-s", "2"]);
                (s1_sup_from(&r, 1.0), num(&r.summary, "tau_total_variation_per_s_whole_run"))
            })
        })
        .collect();
    let res: Vec<(f64, f64)> = hs.into_iter().map(|h| h.join().unwrap()).collect();
    let (so1, so025, fo1, fo025) = (res[0], res[1], res[2], res[3]);
    let tv_ratio = fo1.1 / so1.1;
    let so_shrink = so1.0 / so025.0;
    let fo_shrink = fo1.0 / fo025.0;
    eprintln!("TV(first)/TV(second) = {tv_ratio:.0}; sup|s1| 1 ms → 0.25 ms: second-order ×{so_shrink:.1}, first-order ×{fo_shrink:.1}");
    assert!(tv_ratio >= 50.0, "TV ratio {tv_ratio} ({fo1:?} vs {so1:?})");
    assert!(so_shrink >= 8.0, "second-order shrink {so_shrink} ({so1:?} → {so025:?})");
    assert!(fo_shrink < 0.5 * so_shrink && fo_shrink < 6.0, "first-order shrink {fo_shrink} ({fo1:?} → {fo025:?})");
}

#[test]
fn known_j_uncertain_j_observer_and_super_twisting_all_run() {
    let cases: Vec<(&str, Vec<&str>, bool)> = vec![
        ("kj", vec!["--mode", "known-j"], true),
        ("uj", vec!["--mode", "uncertain-j"], true),
        ("obs", vec!["--controller", "second-order-observer"], true),
        ("st", vec!["--controller", "super-twisting"], false),
    ];
    let hs: Vec<_> = cases
        .into_iter()
        .map(|(tag, mut a, must)| {
            std::thread::spawn(move || {
                a.extend(["--duration-s", "2"]);
                (tag, run(tag, &a), must)
            })
        })
        .collect();
    for h in hs {
        let (tag, r, must) = h.join().unwrap();
        let s = &r.summary;
        assert!(num(s, "tau_max_abs").is_finite(), "{tag}");
        assert_eq!(num(s, "controller_rejections"), 0.0, "{tag}");
        if must {
            assert!(s["converged"].as_bool().unwrap(), "{tag}: {s:#}");
        }
        eprintln!(
            "{tag}: converged {} s1 settle {:?} force settle {:?} sup|s1| after 1 s {:.2e}",
            s["converged"], s["s1_settle_time_s"], s["force_band_settle_time_s"], s1_sup_from(&r, 1.0)
        );
    }
}

#[test]
fn bad_flags_exit_2() {
    let st = Command::new(env!("CARGO_BIN_EXE_hybrid-smc"))
        .args(["simulate", "--scenario"])
        .arg(scenario())
        .args(["--out", "/tmp/hybrid-smc-never", "--controller", "bang-bang", "--quiet"])
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(2));
}
