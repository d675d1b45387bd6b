//! `hybrid-smc model`: evaluate the URDF model at one state and print one JSON object, for
//! users checking their URDF (issue 2, item 7; real descriptions and surfaces, issue 14).
//!
//! Output fields: `robot`, `root_link`, `joints` (actuated, model order), `joint_info`
//! (per joint: type, limits, `<dynamics>` damping and friction), `locked` (joints off the
//! root-to-tool chain, made rigid: name, type, position, `mimics`), `q`, `v`, `mass_matrix`
//! (n×n), `bias` (C(q,v)v + g(q)), `gravity` (g(q)), `tool` {`link`, `position` (world, m),
//! `jacobian` (3×n linear part, world axes), `drift` (J'(q,v)v, linear part, world axes)}.
//! With `--plane` a `constraint` {`phi` = n·p_tool − d, `jacobian` (n), `drift`}; with
//! `--surface` a `surfaces` object: per surface `kind`, `phi`, `gradient`, `jacobian`,
//! `drift`, and the best-conditioned partition at this state with its reduced quantities
//! (`partition` {q2, q1, sigma_min_j2}, `reduced` {h, h_pinv, z, m_star}; ALGORITHM.md §3).
//!
//! Errors (unknown link, a mimic joint on the chain, an unsupported joint type — each named —,
//! wrong length, NaN, unreadable URDF, bad plane or surface): one line on stderr, exit 2.
use std::path::PathBuf;
use std::process::ExitCode;

use arm::{
    compute_all_terms, compute_reduced_terms, Constraint, ConstraintTerms, Data, JointKind, Model, ModelOptions, Partition, Plane,
    PlaneTerms, Reduced,
};
use nalgebra::{DMatrix, Vector3};
use serde_json::{json, Value};

/// Arguments of `hybrid-smc model`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// URDF file of the arm (a tree is fine: joints off the root-to-tool chain are locked).
    #[arg(long)]
    pub urdf: PathBuf,
    /// Tool link (the frame whose origin is the tool point), e.g. tool0 or panda_hand_tcp.
    #[arg(long)]
    pub tool: String,
    /// Joint positions Q1,..,Qn (rad or m) of the actuated joints, model order.
    #[arg(long, allow_hyphen_values = true)]
    pub q: String,
    /// Joint velocities V1,..,Vn (default 0).
    #[arg(long, allow_hyphen_values = true)]
    pub v: Option<String>,
    /// Locked positions of joints off the chain, NAME=VALUE[,NAME=VALUE...] (others 0; a
    /// mimic joint follows its leader), e.g. panda_finger_joint1=0.02.
    #[arg(long, allow_hyphen_values = true)]
    pub lock: Option<String>,
    /// Plane nx,ny,nz,d: unit normal (toward the arm) and offset; adds `constraint`.
    #[arg(long, allow_hyphen_values = true)]
    pub plane: Option<String>,
    /// Surface(s) SPEC[;SPEC] (two make a groove): plane:nx,ny,nz,d, sphere:cx,cy,cz,r,
    /// sphere_inside:.., cylinder:px,py,pz,ax,ay,az,r, cylinder_inside:..,
    /// quadric:a11,a12,a13,a22,a23,a33,b1,b2,b3,c, sine:z0,amplitude,kx,ky,
    /// bump:z0,height,cx,cy,sigma; adds `surfaces`.
    #[arg(long, allow_hyphen_values = true)]
    pub surface: Option<String>,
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

fn parse_locks(s: &str, mut opts: ModelOptions) -> Result<ModelOptions, String> {
    for item in s.split(',') {
        let (name, val) = item.split_once('=').ok_or_else(|| format!("--lock: '{item}' is not NAME=VALUE"))?;
        let x = parse_list("lock", val)?;
        opts = opts.lock(name.trim(), x[0]);
    }
    Ok(opts)
}

fn rows(m: &DMatrix<f64>, r: usize) -> Vec<Vec<f64>> {
    (0..r).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

fn joint_info(model: &Model) -> Vec<Value> {
    (0..model.nv())
        .map(|i| {
            let l = model.joint_limits()[i];
            let d = model.joint_dynamics()[i];
            let kind = match model.joint_kind(i) {
                Some(JointKind::Prismatic) => "prismatic",
                _ if l.lower == f64::NEG_INFINITY => "continuous",
                _ => "revolute",
            };
            let finite = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
            json!({
                "name": model.joint_names()[i], "type": kind, "lower": finite(l.lower), "upper": finite(l.upper),
                "effort": l.effort, "velocity": l.velocity, "damping": d.damping, "friction": d.friction,
            })
        })
        .collect()
}

fn surfaces_json(model: &Model, d: &Data, c: &Constraint, v: &[f64]) -> Result<Value, String> {
    let mut t = ConstraintTerms::new(model, c);
    c.terms(d, &mut t);
    let per: Vec<Value> = c
        .surfaces()
        .iter()
        .enumerate()
        .map(|(i, s)| {
            json!({
                "kind": s.kind(), "phi": t.phi[i], "gradient": t.gradient[i].as_slice(),
                "jacobian": (0..model.nv()).map(|j| t.jacobian[(i, j)]).collect::<Vec<_>>(), "drift": t.drift[i],
            })
        })
        .collect();
    let mut out = json!({ "m": c.m(), "surfaces": per });
    if model.nv() > c.m() {
        let (part, sigma) = Partition::best_at(model, &t).map_err(|e| format!("--surface: {e}"))?;
        let mut r = Reduced::new(model, c.m());
        compute_reduced_terms(model, d, &t, &part, v, &mut r);
        let names = |idx: &[usize]| idx.iter().map(|&i| model.joint_names()[i].clone()).collect::<Vec<_>>();
        out["partition"] = json!({ "q2": names(part.q2()), "q1": names(part.q1()), "sigma_min_j2": sigma });
        out["reduced"] = json!({
            "h": rows(&r.h, r.h.nrows()), "h_pinv": rows(&r.h_pinv, r.h_pinv.nrows()),
            "z": rows(&r.z, r.z.nrows()), "m_star": rows(&r.m_star, r.m_star.nrows()),
        });
    }
    Ok(out)
}

fn evaluate(a: &Args) -> Result<Value, String> {
    let mut opts = ModelOptions::new(a.tool.clone());
    if let Some(s) = &a.lock {
        opts = parse_locks(s, opts)?;
    }
    let model = Model::from_urdf_file_with(&a.urdf, &opts).map_err(|e| e.to_string())?;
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
    let constraint = match &a.surface {
        None => None,
        Some(s) => Some(Constraint::parse(s).map_err(|e| format!("--surface: {e}"))?),
    };
    let mut d = Data::new(&model);
    compute_all_terms(&model, &mut d, &q, &v);
    let locked: Vec<Value> = model
        .locked_joints()
        .iter()
        .map(|l| json!({ "name": l.name, "type": l.joint_type, "position": l.position, "mimics": l.mimics, "parent_link": l.parent_link }))
        .collect();
    let mut out = json!({
        "robot": model.name(),
        "root_link": model.root_link(),
        "joints": model.joint_names(),
        "joint_info": joint_info(&model),
        "locked": locked,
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
    if let Some(c) = constraint {
        out["surfaces"] = surfaces_json(&model, &d, &c, &v)?;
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
