//! `hybrid-smc model` end to end: the printed JSON against the Pinocchio reference samples,
//! and every error case (one line on stderr, exit code 2).
use std::process::Command;

use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_hybrid-smc");
const CONFIG_ARM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf");
const REF_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../arm/tests/data");

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(BIN).arg("model").args(args).output().expect("binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

fn list(v: &Value) -> String {
    v.as_array().unwrap().iter().map(|x| format!("{:e}", x.as_f64().unwrap())).collect::<Vec<_>>().join(",")
}

fn f(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: length");
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= 1e-12, "{what}: {x} vs Pinocchio {y}");
    }
}

#[test]
fn json_matches_pinocchio_samples() {
    // part of the repository: missing is a failure, never a skip
    let text = std::fs::read_to_string(format!("{REF_DIR}/pinocchio_reference.json")).expect("crates/arm/tests/data/pinocchio_reference.json");
    let r: Value = serde_json::from_str(&text).unwrap();
    let samples = r["samples"].as_array().unwrap();
    let arm4 = format!("{REF_DIR}/arm4.urdf");
    for (k, s) in samples.iter().enumerate().filter(|(k, _)| k % 7 == 3) {
        let urdf = if k % 2 == 0 { CONFIG_ARM } else { arm4.as_str() };
        let (q, v) = (list(&s["q"]), list(&s["v"]));
        let (code, out, err) = run(&["--urdf", urdf, "--tool", "tool0", "--q", &q, "--v", &v, "--plane", "0,0,1,0.05"]);
        assert_eq!(code, 0, "stderr: {err}");
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines.len(), 1, "one JSON object on one line");
        let j: Value = serde_json::from_str(lines[0]).unwrap();
        assert_eq!(j["joints"], r["meta"]["joint_names"]);
        close(&f(&j["q"]), &f(&s["q"]), "q");
        for (row, want) in j["mass_matrix"].as_array().unwrap().iter().zip(s["M"].as_array().unwrap()) {
            close(&f(row), &f(want), "M");
        }
        close(&f(&j["bias"]), &f(&s["nle"]), "bias");
        close(&f(&j["gravity"]), &f(&s["g"]), "gravity");
        assert_eq!(j["tool"]["link"], "tool0");
        close(&f(&j["tool"]["position"]), &f(&s["tool0_pos"]), "position");
        for (row, want) in j["tool"]["jacobian"].as_array().unwrap().iter().zip(s["jac_pos"].as_array().unwrap()) {
            close(&f(row), &f(want), "jacobian");
        }
        close(&f(&j["tool"]["drift"]), &f(&s["jdot_v_pos"]), "drift");
        let c = &j["constraint"];
        close(&[c["phi"].as_f64().unwrap()], &[s["tool0_z"].as_f64().unwrap() - 0.05], "phi");
        close(&f(&c["jacobian"]), &f(&s["jac_z"]), "constraint jacobian");
        close(&[c["drift"].as_f64().unwrap()], &[s["jdot_v_z"].as_f64().unwrap()], "constraint drift");
    }
}

#[test]
fn velocity_defaults_to_zero_and_no_plane_no_constraint() {
    let (code, out, err) = run(&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "-0.1,0.2,-0.3,0.4"]);
    assert_eq!(code, 0, "{err}");
    let j: Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(f(&j["v"]), vec![0.0; 4]);
    assert_eq!(j["bias"], j["gravity"]);
    assert!(j.get("constraint").is_none());
    assert_eq!(f(&j["tool"]["drift"]), vec![0.0; 3]);
}

#[test]
fn errors_are_one_line_exit_2() {
    let cases: &[(&[&str], &str)] = &[
        (&["--urdf", CONFIG_ARM, "--tool", "nope", "--q", "0,0,0,0"], "nope"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,0,0"], "--q has 3 values"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,0,0,0", "--v", "1,2"], "--v has 2 values"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,NaN,0,0"], "--q"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,x,0,0"], "'x'"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,0,0,0", "--v", "0,0,inf,0"], "--v"),
        (&["--urdf", "/nonexistent/arm.urdf", "--tool", "tool0", "--q", "0,0,0,0"], "/nonexistent/arm.urdf"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,0,0,0", "--plane", "0,0,2,0.1"], "--plane"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,0,0,0", "--plane", "0,0,1"], "--plane needs 4"),
        (&["--urdf", CONFIG_ARM, "--tool", "tool0", "--q", "0,0,0,0", "--plane", "0,0,1,nan"], "--plane"),
    ];
    for (args, needle) in cases {
        let (code, out, err) = run(args);
        assert_eq!(code, 2, "{args:?}: exit {code}, stderr {err}");
        assert!(out.is_empty(), "{args:?}: stdout must be empty");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, got {err:?}");
        assert!(err.contains(needle), "{args:?}: '{err}' should name {needle}");
    }
    // A file that is not URDF.
    let dir = std::env::temp_dir().join(format!("hybrid-smc-model-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.urdf");
    std::fs::write(&bad, "<robot name='x'><link name='a'/><joint name='j' type='floating'><parent link='a'/><child link='b'/></joint><link name='b'/></robot>").unwrap();
    let (code, _, err) = run(&["--urdf", bad.to_str().unwrap(), "--tool", "b", "--q", ""]);
    assert_eq!(code, 2);
    assert!(err.contains("floating") && err.trim_end().lines().count() == 1, "{err}");
    std::fs::write(&bad, "not xml at all <<<").unwrap();
    let (code, _, err) = run(&["--urdf", bad.to_str().unwrap(), "--tool", "b", "--q", "0"]);
    assert_eq!(code, 2);
    assert!(err.contains("parse") && err.trim_end().lines().count() == 1, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}
