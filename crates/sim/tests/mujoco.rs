//! The simulator against MuJoCo 4.0 (crates/arm/tests/data/mujoco_plane_trajectory.json):
//! the same arm (arm4.urdf), constant torques `meta.tau_constant`, joint damping 1 N·m·s/rad,
//! tool0 on the plane z = 0.05 from `meta.q0` at rest, gravity 9.81, 10 s.
//!
//! Tolerance: MuJoCo's constraints are soft, so it is not an exact oracle; its own spread
//! (`meta.error_bar`: contact vs eq variant, and dt 1 ms vs 0.1 ms) is the yardstick: we
//! require the larger of the two spreads, no margin (0.217 mm tip, 7.5e-4 rad joints),
//! against both variants, over the full 10 s, and the contact force within 0.05 N of
//! MuJoCo's (its range is 8.3–10.3 N). The observed differences are printed.
mod common;

use arm::Model;
use serde_json::Value;
use sim::{ContactModel, Integrator, PlantConfig, SimConfig, Simulator};

struct Run {
    t: Vec<f64>,
    q: Vec<[f64; 4]>,
    tool: Vec<[f64; 3]>,
    lam: Vec<Option<f64>>,
}

/// The reference data is part of the repository: missing is a failure, never a skip.
fn load() -> Option<(Value, Run, Run)> {
    let path = format!("{}/mujoco_plane_trajectory.json", common::REF_DIR);
    let txt = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reference data {path}: {e}"));
    let v: Value = serde_json::from_str(&txt).expect("valid JSON");
    let run = |k: &str| {
        let r = &v[k];
        let arr = |f: &str| r[f].as_array().unwrap().clone();
        Run {
            t: arr("t").iter().map(|x| x.as_f64().unwrap()).collect(),
            q: arr("q").iter().map(|x| {
                let a: Vec<f64> = x.as_array().unwrap().iter().map(|y| y.as_f64().unwrap()).collect();
                [a[0], a[1], a[2], a[3]]
            }).collect(),
            tool: arr("tool0").iter().map(|x| {
                let a: Vec<f64> = x.as_array().unwrap().iter().map(|y| y.as_f64().unwrap()).collect();
                [a[0], a[1], a[2]]
            }).collect(),
            lam: arr("lam").iter().map(|x| x.as_f64()).collect(),
        }
    };
    let c = run("contact");
    let e = run("eq");
    Some((v, c, e))
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

/// Simulate and return the max tip / joint deviation from `r` and the λ deviation.
fn compare(model: &Model, meta: &Value, r: &Run, cfg: SimConfig) -> (f64, f64, f64) {
    let tau = f64s(&meta["tau_constant"]);
    let q0 = f64s(&meta["q0"]);
    let v0 = f64s(&meta["v0"]);
    let plane = arm::Plane::new(nalgebra::Vector3::new(0.0, 0.0, 1.0), meta["plane_z_tool0"].as_f64().unwrap()).unwrap();
    let mut s = Simulator::new(model, plane, cfg).unwrap();
    s.reset(&q0, &v0).unwrap();
    let (mut dtip, mut dq, mut dlam) = (0.0f64, 0.0f64, 0.0f64);
    let sample_dt = meta["sample_dt"].as_f64().unwrap();
    let steps_per_sample = (sample_dt / s.config().dt).round() as usize;
    for k in 0..r.t.len() {
        if k > 0 {
            for _ in 0..steps_per_sample {
                s.step(&tau).unwrap();
            }
        }
        assert!((s.time() - r.t[k]).abs() < 1e-9);
        let p = s.tool_position();
        let e = ((p[0] - r.tool[k][0]).powi(2) + (p[1] - r.tool[k][1]).powi(2) + (p[2] - r.tool[k][2]).powi(2)).sqrt();
        dtip = dtip.max(e);
        for i in 0..4 {
            dq = dq.max((s.q()[i] - r.q[k][i]).abs());
        }
        if let (Some(l), true) = (r.lam[k], k > 0) {
            dlam = dlam.max((s.lambda() - l).abs());
        }
    }
    (dtip, dq, dlam)
}

#[test]
fn matches_mujoco_contact_and_eq() {
    let (v, contact, eq) = load().expect("reference runs in the data");
    let meta = &v["meta"];
    let model = Model::from_urdf_file(format!("{}/arm4.urdf", common::REF_DIR), "tool0").unwrap();
    let g = meta["gravity"].as_array().unwrap();
    assert_eq!(g[2].as_f64().unwrap(), model.gravity()[2]);
    let eb = &meta["error_bar"];
    let tip_tol = eb["max_tip_diff_contact_vs_eq_m"].as_f64().unwrap().max(eb["max_tip_diff_dt1ms_vs_dt0.1ms_m"].as_f64().unwrap());
    let q_tol = eb["max_q_diff_contact_vs_eq_rad"].as_f64().unwrap().max(eb["max_q_diff_dt1ms_vs_dt0.1ms_rad"].as_f64().unwrap());
    let damping = meta["joint_damping"].as_f64().unwrap();
    let base = SimConfig {
        plant: PlantConfig { viscous: vec![damping], ..PlantConfig::default() },
        ..SimConfig::default()
    };
    let cases: Vec<(&str, SimConfig)> = vec![
        ("bilateral rk4 0.1ms", base.clone()),
        ("unilateral rk4 0.1ms", SimConfig { contact: ContactModel::Unilateral { landing_tolerance_m: 1e-9 }, ..base.clone() }),
        ("bilateral rk45 1ms", SimConfig { dt: 1e-3, integrator: Integrator::Rk45 { rtol: 1e-9, atol: 1e-10 }, ..base.clone() }),
    ];
    for (name, cfg) in cases {
        for (vname, r) in [("contact", &contact), ("eq", &eq)] {
            let (dtip, dq, dlam) = compare(&model, meta, r, cfg.clone());
            println!("{name:22} vs MuJoCo {vname:7}: max tip {:.4} mm (tol {:.4}), max q {:.2e} rad (tol {:.2e}), max λ {:.4} N",
                     dtip * 1e3, tip_tol * 1e3, dq, q_tol, dlam);
            assert!(dtip <= tip_tol, "{name} vs {vname}: tip {dtip} > {tip_tol}");
            assert!(dq <= q_tol, "{name} vs {vname}: q {dq} > {q_tol}");
            assert!(dlam <= 0.05, "{name} vs {vname}: λ {dlam}");
        }
    }
}
