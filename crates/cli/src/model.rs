//! `hybrid-smc model`: evaluate the URDF model at one state and print one JSON object, for
//! users checking their URDF (issue 2, item 7).
//!
//! Output fields: `joints` (model order), `q`, `v`, `mass_matrix` (n×n), `bias`
//! (C(q,v)v + g(q)), `gravity` (g(q)), `tool` {`link`, `position` (world, m), `jacobian`
//! (3×n linear part, world axes), `drift` (J'(q,v)v, linear part, world axes)}, and with
//! `--plane` a `constraint` {`phi` = n·p_tool − d, `jacobian` (n), `drift`} (ALGORITHM.md §3).
//!
//! Errors (unknown link, wrong length, NaN, unreadable URDF, bad plane): one line naming the
//! problem on stderr, exit code 2.
use std::path::PathBuf;
use std::process::ExitCode;

use arm::{compute_all_terms, Data, Model, Plane, PlaneTerms};
use nalgebra::Vector3;
use serde_json::{json, Value};

/// Arguments of `hybrid-smc model`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// URDF file of the arm.
    #[arg(long)]
    pub urdf: PathBuf,
    /// Tool link (the frame whose origin is the tool point), e.g. tool0.
    #[arg(long)]
    pub tool: String,
    /// Joint positions Q1,..,Qn (rad or m), model order.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Joint velocities V1,..,Vn (default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub v: Option<String>,
    /// Plane nx,ny,nz,d: unit normal (toward the arm) and offset; adds `constraint`.
    #[arg(long, allow_hyphen_values = true)]
    pub plane: Option<String>,
}

fn parse_list(what: &str, s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|t| {
            let t = t.trim();
            let x: f64 = t.parse().map_err(|_| format!("--{what}: '{t}' is not a number"))?;
            if !x.is_finite() {
                return Err(format!("--{what}: '{t}' is not a finite number"));
            }
            Ok(x)
        })
        .collect()
}

fn evaluate(a: &Args) -> Result<Value, String> {
    let model = Model::from_urdf_file(&a.urdf, &a.tool).map_err(|e| e.to_string())?;
    let n = model.nv();
    let q = parse_list("q", &a.q)?;
    if q.len() != n {
        return Err(format!("--q has {} values, the model has {n} joints ({})", q.len(), model.joint_names().join(", ")));
    }
    let v = match &a.v {
        Some(s) => parse_list("v", s)?,
        None => vec![0.0; n],
    };
    if v.len() != n {
        return Err(format!("--v has {} values, the model has {n} joints ({})", v.len(), model.joint_names().join(", ")));
    }
    let plane = match &a.plane {
        None => None,
        Some(s) => {
            let p = parse_list("plane", s)?;
            if p.len() != 4 {
                return Err(format!("--plane needs 4 values nx,ny,nz,d, got {}", p.len()));
            }
            Some(Plane::new(Vector3::new(p[0], p[1], p[2]), p[3]).map_err(|e| format!("--plane: {e}"))?)
        }
    };
    let mut d = Data::new(&model);
    compute_all_terms(&model, &mut d, &q, &v);
    let rows = |m: &nalgebra::DMatrix<f64>, r: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
    };
    let mut out = json!({
        "joints": model.joint_names(),
        "q": q,
        "v": v,
        "mass_matrix": rows(&d.mass_matrix, n),
        "bias": d.bias.as_slice(),
        "gravity": d.gravity_torque.as_slice(),
        "tool": {
            "link": model.tool_frame(),
            "position": d.tool_position.as_slice(),
            "jacobian": rows(&d.tool_jacobian, 3),
            "drift": &d.tool_drift.as_slice()[0..3],
        },
    });
    if let Some(p) = plane {
        let mut t = PlaneTerms::new(&model);
        p.terms(&d, &mut t);
        out["constraint"] = json!({ "phi": t.phi, "jacobian": t.jacobian.as_slice(), "drift": t.drift });
    }
    Ok(out)
}

/// Run `hybrid-smc model`: JSON on stdout and exit 0, or a one-line error and exit 2.
pub fn run(a: Args) -> ExitCode {
    match evaluate(&a) {
        Ok(v) => {
            println!("{v}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("hybrid-smc model: {}", e.replace('\n', " "));
            ExitCode::from(2)
        }
    }
}
