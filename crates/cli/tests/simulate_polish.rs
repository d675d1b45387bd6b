//! Polishing along a circle at constant force (config/scenarios/polish-circle.yaml):
//! the trajectory's derivatives enter s1, the tool follows the circle, λ stays at λd.
use std::path::PathBuf;
use std::process::Command;

#[test]
fn circle_at_constant_force_is_tracked() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("hybrid-smc-test-{}-circle", std::process::id()));
    let st = Command::new(env!("CARGO_BIN_EXE_hybrid-smc"))
        .args(["simulate", "--scenario"])
        .arg(dir.join("../../config/scenarios/polish-circle.yaml"))
        .arg("--out")
        .arg(&out)
        .args(["--no-figures", "--quiet", "--duration-s", "3"])
        .status()
        .unwrap();
    assert_eq!(st.code(), Some(0));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["converged"].as_bool().unwrap(), "{s:#}");
    assert!(s["s1_settle_time_s"].as_f64().unwrap() < 1.5, "{s:#}");
    assert!(s["force_band_settle_time_s"].as_f64().unwrap() < 0.5, "{s:#}");
    // the tool on the circle (radius 0.03 m around (0.5, 0)) once on it
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (it, ix, iy) = (col("t"), col("tool_x"), col("tool_y"));
    let mut worst = 0.0f64;
    let mut angle_span = (f64::INFINITY, f64::NEG_INFINITY);
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        if f[it] > 2.0 {
            let (dx, dy) = (f[ix] - 0.5, f[iy]);
            worst = worst.max(((dx * dx + dy * dy).sqrt() - 0.03).abs());
            let a = dy.atan2(dx);
            angle_span = (angle_span.0.min(a), angle_span.1.max(a));
        }
    }
    assert!(worst < 1e-3, "radius error {worst} m");
    assert!(angle_span.1 - angle_span.0 > 3.0, "the tool did not go round: {angle_span:?}");
    let _ = std::fs::remove_dir_all(&out);
}
