//! Scenario file (YAML): what a closed-loop run is made of, in the two nodes' own
//! vocabularies — `controller:` holds parameters of `hybrid_smc_controller` (the table
//! of crate `control`, as in config/controller.yaml) and `sim:` parameters of
//! `constrained_arm_sim` (as in config/sim.yaml), so `simulate` and the demo configure
//! the deployed programs with the same declarations and no translation. Plus what only
//! a simulation has: `duration_s`, a `description`, and optionally a `target` the
//! setpoint topics cannot express (circle, polyline), sent before the first period.
//! A relative `urdf` is relative to the scenario file's directory.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Deserialize;

use hybrid::{Setpoint, Target, MAX_DOF, MAX_POLY};
use params::Values;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    /// Free text: what this scenario is and why the numbers.
    #[serde(default)]
    #[allow(dead_code)]
    description: String,
    duration_s: f64,
    #[serde(default)]
    controller: serde_yaml::Value,
    #[serde(default)]
    sim: serde_yaml::Value,
    #[serde(default)]
    target: Option<TargetSpec>,
}

/// A loaded scenario: both parameter sets resolved against their tables.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub path: PathBuf,
    pub duration_s: f64,
    pub controller: Values,
    pub sim: Values,
    /// The scenario's sections with `urdf` made absolute, as `name:=value` overrides
    /// for the two programs (the demo passes them with `-p`).
    pub controller_overrides: Vec<(String, String)>,
    pub sim_overrides: Vec<(String, String)>,
    pub target: Option<TargetSpec>,
}

/// Exactly one of the keys.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// q1d (joint order with q2 removed).
    #[serde(default)]
    pub joint: Option<Vec<f64>>,
    #[serde(default)]
    pub circle: Option<CircleSpec>,
    #[serde(default)]
    pub polyline: Option<PolylineSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CircleSpec {
    pub cx: f64,
    pub cy: f64,
    pub radius: f64,
    pub period_s: f64,
    #[serde(default)]
    pub start_angle: f64,
    pub pitch: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolylineSpec {
    pub points: Vec<[f64; 2]>,
    pub speed: f64,
    pub pitch: f64,
}

impl TargetSpec {
    /// The setpoint with this target, the force `lambda_d` and ramp `ramp_time`.
    pub fn to_setpoint(&self, lambda_d: f64, ramp_time: f64) -> Result<Setpoint> {
        let count = self.joint.is_some() as u8 + self.circle.is_some() as u8 + self.polyline.is_some() as u8;
        if count != 1 {
            bail!("target needs exactly one of joint, circle, polyline");
        }
        let sp = if let Some(q) = &self.joint {
            if q.len() > MAX_DOF {
                bail!("target.joint has {} entries (max {MAX_DOF})", q.len());
            }
            Setpoint::joint(lambda_d, q, ramp_time)
        } else if let Some(c) = &self.circle {
            Setpoint { lambda_d, target: Target::Circle { cx: c.cx, cy: c.cy, radius: c.radius, period_s: c.period_s, start_angle: c.start_angle, pitch: c.pitch }, ramp_time }
        } else {
            let p = self.polyline.as_ref().expect("counted");
            if p.points.is_empty() || p.points.len() > MAX_POLY {
                bail!("target.polyline needs 1..={MAX_POLY} points");
            }
            Setpoint::polyline(lambda_d, &p.points, p.speed, p.pitch, ramp_time)
        };
        if !sp.is_valid() {
            bail!("target has non-finite or out-of-range values");
        }
        Ok(sp)
    }
}

/// `y` as the literal `-p name:=literal` takes.
pub fn literal(y: &serde_yaml::Value) -> String {
    match y {
        serde_yaml::Value::Sequence(xs) => format!("[{}]", xs.iter().map(literal).collect::<Vec<_>>().join(", ")),
        serde_yaml::Value::String(s) => format!("\"{s}\""),
        other => serde_yaml::to_string(other).unwrap_or_default().trim().to_string(),
    }
}

/// The section's parameters as (name, literal), `urdf` made absolute.
fn overrides(section: &serde_yaml::Value, dir: &Path) -> Vec<(String, String)> {
    let mut flat = Vec::new();
    params::flatten("", section, &mut flat);
    flat.into_iter()
        .filter(|(k, v)| !k.is_empty() && !v.is_null())
        .map(|(k, v)| match (k.as_str(), v.as_str()) {
            ("urdf", Some(u)) if !Path::new(u).is_absolute() => (k, format!("\"{}\"", dir.join(u).display())),
            _ => (k, literal(&v)),
        })
        .collect()
}

fn resolve(table: &'static [params::Spec], ov: &[(String, String)], what: &str) -> Result<Values> {
    let mut v = Values::defaults(table).map_err(|e| anyhow::anyhow!("{e}"))?;
    for (k, lit) in ov {
        v.set_literal(k, lit, what).map_err(|e| anyhow::anyhow!("{e}"))?;
    }
    Ok(v)
}

impl Scenario {
    pub fn load(path: &Path) -> Result<Scenario> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading scenario {}", path.display()))?;
        let f: File = serde_yaml::from_str(&text).with_context(|| format!("parsing scenario {}", path.display()))?;
        if !(f.duration_s.is_finite() && f.duration_s > 0.0) {
            bail!("duration_s must be > 0 (is {})", f.duration_s);
        }
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let (co, so) = (overrides(&f.controller, &dir), overrides(&f.sim, &dir));
        let what = |s: &str| format!("scenario {} `{s}:`", path.display());
        Ok(Scenario {
            path: path.to_path_buf(),
            duration_s: f.duration_s,
            controller: resolve(control::TABLE, &co, &what("controller"))?,
            sim: resolve(node::sim_node::SIM_PARAMS, &so, &what("sim"))?,
            controller_overrides: co,
            sim_overrides: so,
            target: f.target,
        })
    }

    /// Applies `name:=value` to the controller (`sim` false) or sim parameters.
    pub fn set(&mut self, sim: bool, name: &str, literal: &str, origin: &str) -> Result<()> {
        let (vals, ov) = if sim { (&mut self.sim, &mut self.sim_overrides) } else { (&mut self.controller, &mut self.controller_overrides) };
        vals.set_literal(name, literal, origin).map_err(|e| anyhow::anyhow!("{e}"))?;
        ov.push((name.to_string(), literal.to_string()));
        Ok(())
    }
}
