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

/// The command line of `hybrid-smc controller` (clap); the ROS arguments follow
/// `--ros-args` as in any ROS 2 node.
#[derive(clap::Parser, Debug, Clone, Default)]
#[command(name = "hybrid-smc controller", about = "ROS 2 node hybrid_smc_controller: the deployed tick at a fixed rate", after_help = "Parameters: --print-params")]
pub struct ControllerArgs {
    /// Print the parameter table (markdown) and exit.
    #[arg(long)]
    pub print_params: bool,
    /// Print every parameter with its default as a ROS 2 parameter file and exit.
    #[arg(long)]
    pub print_params_yaml: bool,
    /// Print the QoS of every topic and exit.
    #[arg(long)]
    pub print_qos: bool,
    /// SCHED_FIFO priority of the control thread; a refusal is fatal (sets rt.priority and rt.priority_required).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(i64).range(1..=99))]
    pub rt_priority: Option<i64>,
    /// mlockall at start (rt.lock_memory).
    #[arg(long)]
    pub lock_memory: bool,
    /// Pin the control thread to these CPUs, e.g. 0,2-3 (rt.cpu_affinity).
    #[arg(long, value_name = "LIST", value_parser = |s: &str| rt::parse_cpu_list(s).map(|_| s.to_string()))]
    pub cpu_affinity: Option<String>,
    /// ROS arguments: --ros-args -p name:=value --params-file FILE -r __ns:=/ns -r __node:=name -r from:=to
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, value_name = "--ros-args ...")]
    pub ros_args: Vec<String>,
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

/// Parses the command line (as after `hybrid-smc controller`) and the parameters; Err =
/// (message, exit code; 0 for the `--print-*` and `--help` answers).
pub fn configure(args: &[String]) -> Result<Configured, (String, u8)> {
    use clap::Parser;
    let a = ControllerArgs::try_parse_from(std::iter::once("controller".to_string()).chain(args.iter().cloned())).map_err(|e| {
        let code = if e.use_stderr() { 2 } else { 0 };
        (e.to_string(), code)
    })?;
    configure_args(&a)
}

/// [`configure`] of parsed arguments.
pub fn configure_args(a: &ControllerArgs) -> Result<Configured, (String, u8)> {
    if a.print_params {
        return Err((params::markdown(TABLE), 0));
    }
    if a.print_params_yaml {
        return Err((params::yaml_file(NODE_NAME, TABLE), 0));
    }
    if a.print_qos {
        return Err((qos::docs().to_string(), 0));
    }
    let ra = RosArgs::parse(&a.ros_args).map_err(|e| (format!("{e} (hybrid-smc controller --help)"), 2))?;
    if let Some(o) = ra.other.first() {
        return Err((format!("unknown argument '{o}' (hybrid-smc controller --help)"), 2));
    }
    let mut extra: Vec<(&str, String)> = Vec::new();
    if let Some(n) = a.rt_priority {
        // asked for on the command line: a refusal is fatal
        extra.push(("rt.priority", n.to_string()));
        extra.push(("rt.priority_required", "true".into()));
    }
    if a.lock_memory {
        extra.push(("rt.lock_memory", "true".into()));
    }
    if let Some(v) = &a.cpu_affinity {
        extra.push(("rt.cpu_affinity", format!("\"{v}\"")));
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
