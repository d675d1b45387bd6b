//! The controller's command line and parameters → a validated configuration and the
//! URDF model, before any DDS participant exists (a wrong value: exit 2).
use control::{Config, Params, NODE_NAME, TABLE};

use crate::params::{self, RosArgs, Values};
use crate::{qos, rt};

/// What start-up resolved.
pub struct Configured {
    pub ra: RosArgs,
    /// Every parameter's value (declared on the node for the parameter services).
    pub values: Values,
    pub cfg: Config,
    /// The URDF as loaded (the pipeline applies `gravity`).
    pub urdf: arm::Model,
}

impl Configured {
    pub fn params(&self) -> &Params {
        &self.cfg.params
    }
}

fn usage() -> String {
    format!(
        "usage: hybrid-smc controller [--print-params | --print-params-yaml | --print-qos] [--rt-priority N] [--lock-memory] [--cpu-affinity LIST] [--ros-args -p name:=value --params-file FILE -r __ns:=/ns -r __node:=name -r from:=to]\n\nParameters:\n{}",
        params::markdown(TABLE)
    )
}

/// `/ns/name` of a node.
pub(crate) fn fqn(ra: &RosArgs, default: &str) -> String {
    let ns = ra.namespace();
    let n = ra.node_name(default);
    if ns == "/" {
        format!("/{n}")
    } else {
        format!("{ns}/{n}")
    }
}

/// Loads the URDF (path as given, else relative to the executable's repo).
pub fn load_model(path: &str, tool: &str) -> Result<arm::Model, String> {
    let mut cands = vec![std::path::PathBuf::from(path)];
    if let Ok(exe) = std::env::current_exe() {
        for up in exe.ancestors().skip(1).take(4) {
            cands.push(up.join(path));
        }
    }
    match cands.iter().find(|c| c.exists()) {
        Some(f) => arm::Model::from_urdf_file(f, tool).map_err(|e| format!("parameter 'urdf': {}: {e}", f.display())),
        None => Err(format!("parameter 'urdf': file '{path}' not found")),
    }
}

/// Parameter values → configuration (the table's checks, then the URDF's), as at start
/// and for a run-time candidate.
pub fn config_of(values: &Values) -> Result<(Config, arm::Model), String> {
    let p = Params::from_values(values).map_err(|e| e.to_string())?;
    let urdf = load_model(&p.urdf, &p.tool_frame)?;
    let cfg = Config::from_values(values, &urdf).map_err(|e| e.to_string())?;
    Ok((cfg, urdf))
}

/// Parses the command line and the parameters; Err = (message, exit code; 0 for the
/// `--print-*` and `--help` answers).
pub fn configure(args: &[String]) -> Result<Configured, (String, u8)> {
    let ra = RosArgs::parse(args).map_err(|e| (format!("{e}\n{}", usage()), 2))?;
    // real-time flags (override rt.* parameters): --rt-priority N, --lock-memory, --cpu-affinity LIST
    let mut extra: Vec<(&str, String)> = Vec::new();
    let mut i = 0;
    while i < ra.other.len() {
        let o = ra.other[i].as_str();
        let next = |i: usize| ra.other.get(i + 1).cloned().ok_or_else(|| (format!("{o} needs a value\n{}", usage()), 2u8));
        match o {
            "--help" | "-h" => return Err((usage(), 0)),
            "--print-params" => return Err((params::markdown(TABLE), 0)),
            "--print-params-yaml" => return Err((params::yaml_file(NODE_NAME, TABLE), 0)),
            "--print-qos" => return Err((qos::docs().to_string(), 0)),
            "--rt-priority" => {
                let v = next(i)?;
                let n: i64 = v.parse().map_err(|_| (format!("--rt-priority: '{v}' is not an integer in [1, 99]"), 2u8))?;
                if !(1..=99).contains(&n) {
                    return Err((format!("--rt-priority: {n} is not allowed; allowed: [1, 99]"), 2));
                }
                // asked for on the command line: a refusal is fatal
                extra.push(("rt.priority", n.to_string()));
                extra.push(("rt.priority_required", "true".into()));
                i += 1;
            }
            "--lock-memory" => extra.push(("rt.lock_memory", "true".into())),
            "--cpu-affinity" => {
                let v = next(i)?;
                rt::parse_cpu_list(&v).map_err(|e| (format!("--cpu-affinity: {e}"), 2u8))?;
                extra.push(("rt.cpu_affinity", format!("\"{v}\"")));
                i += 1;
            }
            _ => return Err((format!("unknown argument '{o}'\n{}", usage()), 2)),
        }
        i += 1;
    }
    let mut values = params::resolve(TABLE, &ra, &fqn(&ra, NODE_NAME)).map_err(|e| (e.to_string(), 2))?;
    for (k, v) in &extra {
        values.set_literal(k, v, "command line").map_err(|e| (e.to_string(), 2))?;
    }
    let (cfg, urdf) = config_of(&values).map_err(|e| (e, 2))?;
    if !cfg.params.cpu_affinity.is_empty() {
        rt::parse_cpu_list(&cfg.params.cpu_affinity).map_err(|e| (format!("parameter 'rt.cpu_affinity': {e}"), 2u8))?;
    }
    // the whole tick, built once here: its own checks (law, supervisor) fail at start
    control::build(&values, urdf.clone()).map_err(|e| (e, 2))?;
    Ok(Configured { ra, values, cfg, urdf })
}
