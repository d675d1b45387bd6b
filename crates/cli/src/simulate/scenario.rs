//! Scenario file (YAML): the arm, the plane, the start, the controller, the setpoint and
//! the simulated plant. Paths are relative to the scenario file's directory.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Deserialize;

use hybrid::{ControllerConfig, Setpoint, Target, MAX_DOF, MAX_POLY};

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text: what this scenario is and why the numbers.
    #[serde(default)]
    #[allow(dead_code)]
    pub description: String,
    pub urdf: PathBuf,
    #[serde(default = "default_tool")]
    pub tool_frame: String,
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    pub plane: PlaneSpec,
    pub initial: Initial,
    pub duration_s: f64,
    pub controller: ControllerConfig,
    pub setpoint: SetpointSpec,
    #[serde(default)]
    pub sim: sim::SimConfig,
}

fn default_tool() -> String {
    "tool0".into()
}
fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// Unit normal from the surface toward the arm.
    pub normal: [f64; 3],
    /// Offset d: the plane is n·p = d (m).
    pub offset: f64,
}

/// Initial configuration at rest: joint values, or a tool pose on the plane via IK
/// (from `seed`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    #[serde(default)]
    pub q: Option<Vec<f64>>,
    #[serde(default)]
    pub tool: Option<ToolSpec>,
    /// IK seed (joint values) for `tool`.
    #[serde(default)]
    pub seed: Option<Vec<f64>>,
    /// Before the controller takes over, the arm is held (one control period) by the
    /// torque g(q0) − Jᵀ(q0)·preload_n of the nominal model, i.e. pressing the plane with
    /// `preload_n` newtons; with `controller.start: measured_effort` the controller starts
    /// from that effort (bumpless). 0 = start from rest with no holding phase.
    #[serde(default)]
    pub preload_n: f64,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolSpec {
    pub x: f64,
    pub y: f64,
    pub pitch: f64,
}

/// Exactly one of the keys.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// q1d (joint order with q2 removed).
    #[serde(default)]
    pub joint: Option<Vec<f64>>,
    #[serde(default)]
    pub tool: Option<ToolSpec>,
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

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetpointSpec {
    pub lambda_d: f64,
    #[serde(default)]
    pub ramp_time: f64,
    pub target: TargetSpec,
}

impl SetpointSpec {
    pub fn to_setpoint(&self) -> Result<Setpoint> {
        let tg = &self.target;
        let count = tg.joint.is_some() as u8 + tg.tool.is_some() as u8 + tg.circle.is_some() as u8 + tg.polyline.is_some() as u8;
        if count != 1 {
            bail!("setpoint.target needs exactly one of joint, tool, circle, polyline");
        }
        let target = if let Some(q) = &tg.joint {
            {
                if q.len() > MAX_DOF {
                    bail!("setpoint.target.joint has {} entries (max {MAX_DOF})", q.len());
                }
                let mut a = [0.0; MAX_DOF];
                a[..q.len()].copy_from_slice(q);
                Target::Joint { q1d: a }
            }
        } else if let Some(t) = &tg.tool {
            Target::Tool { x: t.x, y: t.y, pitch: t.pitch }
        } else if let Some(c) = &tg.circle {
            Target::Circle { cx: c.cx, cy: c.cy, radius: c.radius, period_s: c.period_s, start_angle: c.start_angle, pitch: c.pitch }
        } else {
            let p = tg.polyline.as_ref().expect("counted");
            if p.points.is_empty() || p.points.len() > MAX_POLY {
                bail!("setpoint.target.polyline needs 1..={MAX_POLY} points");
            }
            return Ok(Setpoint::polyline(self.lambda_d, &p.points, p.speed, p.pitch, self.ramp_time));
        };
        let sp = Setpoint { lambda_d: self.lambda_d, target, ramp_time: self.ramp_time };
        if !sp.is_valid() {
            bail!("setpoint has non-finite or out-of-range values");
        }
        Ok(sp)
    }
}

impl Scenario {
    pub fn load(path: &Path) -> Result<(Scenario, PathBuf)> {
        let text = std::fs::read_to_string(path).with_context(|| format!("reading scenario {}", path.display()))?;
        let sc: Scenario = serde_yaml::from_str(&text).with_context(|| format!("parsing scenario {}", path.display()))?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let urdf = if sc.urdf.is_absolute() { sc.urdf.clone() } else { dir.join(&sc.urdf) };
        if !(sc.duration_s.is_finite() && sc.duration_s > 0.0) {
            bail!("duration_s must be > 0 (is {})", sc.duration_s);
        }
        Ok((sc, urdf))
    }
}
