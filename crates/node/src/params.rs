//! ROS 2 style configuration: one declarative parameter table per node, from which
//! parsing (`--params-file`, `-p name:=value`), validation and documentation come —
//! the approach of ros2_controllers' `generate_parameter_library`.
//!
//! A table is declared with [`param_table!`]: each row gives the Rust field, the ROS
//! parameter name (dots for nesting: `limits.force_max` is `limits: {force_max: ..}` in
//! YAML), its type, its default as a YAML literal, a validation rule, whether it may be
//! changed at run time (`ros2 param set`), and a description. The macro generates the
//! typed struct, the table (`&[Spec]`) and `from_values`.
//!
//! Resolution order (later wins, as in rcl): table defaults → each `--params-file` in
//! order (keys `/**`, `/**/<node>`, `<node>`, `/<ns>/<node>`; each with
//! `ros__parameters`) → each `-p name:=value`. Any unknown name, wrong type or value
//! outside its rule is a [`ParamError`] naming the parameter, the allowed range and the
//! source; the executables print it and exit with code 2 before opening DDS.
use std::path::{Path, PathBuf};

pub use ::params::{check, coerce, markdown, parse_literal, yaml_file, Check, Kind, ParamError, Spec, Value, Values};

/// What `--ros-args` carried (plus everything outside it in `other`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    pub node_name: Option<String>,
    pub namespace: Option<String>,
    /// `(from, to)` topic remappings, optionally `node:from:=to` (node filter kept in `.0`).
    pub remaps: Vec<(String, String)>,
    /// `-p name:=value` in order.
    pub params: Vec<(String, String)>,
    pub params_files: Vec<PathBuf>,
    pub log_level: Option<String>,
    /// Arguments outside `--ros-args ... [--]`.
    pub other: Vec<String>,
}

/// An error in the command line itself.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("command line: {0}")]
pub struct ArgError(pub String);

impl RosArgs {
    /// Parses ROS 2 command-line arguments (`--ros-args ... [--]`, repeatable).
    pub fn parse(args: &[String]) -> Result<RosArgs, ArgError> {
        let mut out = RosArgs::default();
        let mut i = 0;
        let mut in_ros = false;
        let need = |i: usize, what: &str| -> Result<String, ArgError> {
            args.get(i + 1).cloned().ok_or_else(|| ArgError(format!("{what} needs a value")))
        };
        while i < args.len() {
            let a = args[i].as_str();
            if !in_ros {
                if a == "--ros-args" {
                    in_ros = true;
                } else {
                    out.other.push(args[i].clone());
                }
                i += 1;
                continue;
            }
            match a {
                "--" => in_ros = false,
                "--ros-args" => {}
                "-p" | "--param" => {
                    let kv = need(i, a)?;
                    let (k, v) = kv
                        .split_once(":=")
                        .ok_or_else(|| ArgError(format!("{a} expects name:=value, got '{kv}'")))?;
                    out.params.push((k.to_string(), v.to_string()));
                    i += 1;
                }
                "--params-file" => {
                    out.params_files.push(PathBuf::from(need(i, a)?));
                    i += 1;
                }
                "-r" | "--remap" => {
                    let kv = need(i, a)?;
                    let (k, v) = kv
                        .split_once(":=")
                        .ok_or_else(|| ArgError(format!("{a} expects from:=to, got '{kv}'")))?;
                    match k {
                        "__ns" => out.namespace = Some(v.to_string()),
                        "__node" | "__name" => out.node_name = Some(v.to_string()),
                        _ => out.remaps.push((k.to_string(), v.to_string())),
                    }
                    i += 1;
                }
                "--log-level" => {
                    out.log_level = Some(need(i, a)?);
                    i += 1;
                }
                "-e" | "--enclave" | "--log-config-file" => i += 1,
                "--disable-rosout-logs" | "--enable-rosout-logs" | "--disable-stdout-logs"
                | "--enable-stdout-logs" | "--disable-external-lib-logs" => {}
                _ => return Err(ArgError(format!("unknown ROS argument '{a}'"))),
            }
            i += 1;
        }
        if let Some(ns) = &out.namespace {
            if !ns.starts_with('/') {
                out.namespace = Some(format!("/{ns}"));
            }
        }
        Ok(out)
    }

    /// Node name after `__node` remapping.
    pub fn node_name<'a>(&'a self, default: &'a str) -> &'a str {
        self.node_name.as_deref().unwrap_or(default)
    }
    /// Namespace after `__ns` remapping (always absolute, no trailing slash except "/").
    pub fn namespace(&self) -> String {
        let ns = self.namespace.clone().unwrap_or_else(|| "/".to_string());
        let t = ns.trim_end_matches('/');
        if t.is_empty() {
            "/".to_string()
        } else {
            t.to_string()
        }
    }

    /// Fully resolves `name` (relative to the namespace, `~` to the node), then applies
    /// the first matching remap rule. Returns an absolute topic name.
    pub fn resolve_topic(&self, node: &str, name: &str) -> String {
        let ns = self.namespace();
        let full = expand(&ns, node, name);
        for (from, to) in &self.remaps {
            let (filter, from) = match from.split_once(':') {
                Some((n, f)) if !f.is_empty() && !n.is_empty() => (Some(n), f),
                _ => (None, from.as_str()),
            };
            if let Some(n) = filter {
                if n != node {
                    continue;
                }
            }
            if expand(&ns, node, from) == full {
                return expand(&ns, node, to);
            }
        }
        full
    }
}

fn expand(ns: &str, node: &str, name: &str) -> String {
    let join = |a: &str, b: &str| {
        if a == "/" {
            format!("/{b}")
        } else {
            format!("{a}/{b}")
        }
    };
    if name.starts_with('/') {
        name.to_string()
    } else if let Some(rest) = name.strip_prefix("~/") {
        join(&join(ns, node), rest)
    } else if name == "~" {
        join(ns, node)
    } else {
        join(ns, name)
    }
}

/// Reads one ROS 2 parameter file and returns the flattened parameters that apply to
/// the node `fqn` (e.g. `/arm1/hybrid_smc_controller`), in file order.
pub fn read_params_file(path: &Path, fqn: &str) -> Result<Vec<(String, serde_yaml::Value)>, ParamError> {
    let src = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ParamError { param: "--params-file".into(), reason: format!("cannot read: {e}"), origin: src.clone() })?;
    let doc: serde_yaml::Value = serde_yaml::from_str(&text)
        .map_err(|e| ParamError { param: "--params-file".into(), reason: format!("not valid YAML: {e}"), origin: src.clone() })?;
    let top = match doc {
        serde_yaml::Value::Mapping(m) => m,
        serde_yaml::Value::Null => return Ok(Vec::new()),
        _ => {
            return Err(ParamError {
                param: "--params-file".into(),
                reason: "top level must be a map of node names".into(),
                origin: src,
            })
        }
    };
    let base = fqn.rsplit('/').next().unwrap_or(fqn);
    let mut out = Vec::new();
    for (k, v) in top.iter() {
        let key = k.as_str().unwrap_or("");
        let applies = key == "/**"
            || key == "**"
            || key == base
            || key == fqn
            || key == format!("/{base}")
            || key == format!("/**/{base}");
        if !applies {
            continue;
        }
        let rp = v.get("ros__parameters").ok_or_else(|| ParamError {
            param: format!("{key}"),
            reason: "missing 'ros__parameters:' under the node name".into(),
            origin: src.clone(),
        })?;
        ::params::flatten("", rp, &mut out);
    }
    Ok(out)
}

/// Resolves all parameters of `table` for node `fqn` from the command line: table
/// defaults → each `--params-file` in order → each `-p name:=value` (later wins, as in
/// rcl). Any unknown name, wrong type or value outside its rule is an error naming the
/// parameter, the allowed range and the source.
pub fn resolve(table: &'static [Spec], args: &RosArgs, fqn: &str) -> Result<Values, ParamError> {
    let mut vals = Values::defaults(table)?;
    for f in &args.params_files {
        let src = f.display().to_string();
        for (name, y) in read_params_file(f, fqn)? {
            // parameters every ROS 2 node has; accepted and ignored if not in the table
            let builtin = name == "use_sim_time" || name == "qos_overrides" || name.starts_with("qos_overrides.");
            if builtin && vals.spec(&name).is_err() {
                continue;
            }
            vals.set_yaml(&name, &y, &src)?;
        }
    }
    for (name, text) in &args.params {
        vals.set_literal(name, text, "-p")?;
    }
    Ok(vals)
}

/// Converts to ros2-client's parameter value.
pub fn to_ros(v: &Value) -> ros2_client::ParameterValue {
    use ros2_client::ParameterValue as P;
    match v {
        Value::Bool(b) => P::Boolean(*b),
        Value::Int(i) => P::Integer(*i),
        Value::Double(x) => P::Double(*x),
        Value::Str(s) => P::String(s.clone()),
        Value::DoubleArray(x) => P::DoubleArray(x.clone()),
        Value::StrArray(x) => P::StringArray(x.clone()),
    }
}

/// Converts from ros2-client's parameter value, checked against `spec`.
pub fn from_ros(spec: &Spec, v: &ros2_client::ParameterValue) -> Result<Value, ParamError> {
    use ros2_client::ParameterValue as P;
    let val = match (spec.kind, v) {
        (Kind::Bool, P::Boolean(b)) => Value::Bool(*b),
        (Kind::Int, P::Integer(i)) => Value::Int(*i),
        (Kind::Double, P::Double(x)) => Value::Double(*x),
        (Kind::Double, P::Integer(i)) => Value::Double(*i as f64),
        (Kind::Str, P::String(s)) => Value::Str(s.clone()),
        (Kind::DoubleArray, P::DoubleArray(x)) => Value::DoubleArray(x.clone()),
        (Kind::StrArray, P::StringArray(x)) => Value::StrArray(x.clone()),
        _ => return Err(ParamError::new(spec.name, format!("expects {}", spec.kind.ros_name()))),
    };
    check(spec, &val)?;
    Ok(val)
}

#[cfg(test)]
mod tests {
    use super::*;

    use ::params::Len;
    const T: &[Spec] = &[
        Spec { name: "rate_hz", kind: Kind::Double, default: "1000.0", check: Check::closed(10.0, 20000.0), len: Len::Any, unit: "Hz", live: false, doc: "rate" },
        Spec { name: "mode", kind: Kind::Str, default: "realtime", check: Check::OneOf(&["realtime", "lockstep"]), len: Len::Any, unit: "", live: false, doc: "mode" },
        Spec { name: "gains.k", kind: Kind::DoubleArray, default: "[1.0, 2.0]", check: Check::closed(0.0, 100.0), len: Len::Any, unit: "", live: true, doc: "k" },
        Spec { name: "n", kind: Kind::Int, default: "3", check: Check::closed(1.0, 8.0), len: Len::Any, unit: "", live: false, doc: "n" },
    ];
    fn args(v: &[&str]) -> RosArgs {
        RosArgs::parse(&v.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn defaults_and_overrides() {
        let v = resolve(T, &args(&["--ros-args", "-p", "rate_hz:=500", "-p", "gains.k:=[3, 4.5]"]), "/x").unwrap();
        assert_eq!(v.get("rate_hz"), Some(&Value::Double(500.0)));
        assert_eq!(v.get("gains.k"), Some(&Value::DoubleArray(vec![3.0, 4.5])));
        assert_eq!(v.get("mode"), Some(&Value::Str("realtime".into())));
    }

    #[test]
    fn out_of_range_names_parameter_and_range() {
        let e = resolve(T, &args(&["--ros-args", "-p", "rate_hz:=5"]), "/x").unwrap_err();
        assert_eq!(e.param, "rate_hz");
        assert!(e.to_string().contains("[10, 20000]"), "{e}");
        let e = resolve(T, &args(&["--ros-args", "-p", "mode:=fast"]), "/x").unwrap_err();
        assert!(e.to_string().contains("realtime | lockstep"), "{e}");
        let e = resolve(T, &args(&["--ros-args", "-p", "gains.k:=[1, .nan]"]), "/x").unwrap_err();
        assert!(e.to_string().contains("element 1"), "{e}");
        let e = resolve(T, &args(&["--ros-args", "-p", "n:=2.5"]), "/x").unwrap_err();
        assert!(e.to_string().contains("expects int"), "{e}");
        let e = resolve(T, &args(&["--ros-args", "-p", "rate:=5"]), "/x").unwrap_err();
        assert!(e.to_string().contains("unknown parameter"), "{e}");
    }

    #[test]
    fn params_file_keys_and_nesting() {
        let dir = std::env::temp_dir().join(format!("params-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("p.yaml");
        std::fs::write(&f, "/**:\n  ros__parameters:\n    rate_hz: 200.0\nctl:\n  ros__parameters:\n    gains:\n      k: [7.0]\nother:\n  ros__parameters:\n    rate_hz: 1.0\n").unwrap();
        let a = args(&["--ros-args", "--params-file", f.to_str().unwrap(), "-p", "n:=4"]);
        let v = resolve(T, &a, "/arm1/ctl").unwrap();
        assert_eq!(v.get("rate_hz"), Some(&Value::Double(200.0)));
        assert_eq!(v.get("gains.k"), Some(&Value::DoubleArray(vec![7.0])));
        assert_eq!(v.get("n"), Some(&Value::Int(4)));
        std::fs::write(&f, "ctl:\n  ros__parameters:\n    rate_hz: 0.5\n").unwrap();
        let e = resolve(T, &a, "/ctl").unwrap_err();
        assert!(e.to_string().contains("p.yaml"), "{e}");
    }

    #[test]
    fn names_and_remaps() {
        let a = args(&["--ros-args", "-r", "__ns:=/arm1", "-r", "__node:=c2", "-r", "wrench:=/ft/wrench", "-r", "/arm1/joint_states:=js"]);
        assert_eq!(a.namespace(), "/arm1");
        assert_eq!(a.node_name("x"), "c2");
        assert_eq!(a.resolve_topic("c2", "wrench"), "/ft/wrench");
        assert_eq!(a.resolve_topic("c2", "joint_states"), "/arm1/js");
        assert_eq!(a.resolve_topic("c2", "/clock"), "/clock");
        assert_eq!(a.resolve_topic("c2", "~/state"), "/arm1/c2/state");
        let b = args(&["--foo", "--ros-args", "-p", "a:=1", "--", "--bar"]);
        assert_eq!(b.other, vec!["--foo".to_string(), "--bar".to_string()]);
        assert!(RosArgs::parse(&["--ros-args".into(), "-x".into()]).is_err());
    }
}

/// Run-time changes of the parameters marked `dynamic` (see [`ParamRules`]).
pub trait LiveParams: Send + Sync {
    /// Is `v` (already type- and range-checked against the table) acceptable now, given
    /// the other current values? `Ok` for the current value itself.
    fn check(&self, name: &str, v: &Value) -> Result<(), String>;
    /// Are these changes (each already accepted by [`LiveParams::check`] alone)
    /// acceptable together, applied at once? (set_parameters_atomically)
    fn check_together(&self, changes: &[(&str, Value)]) -> Result<(), String>;
    /// Applies an accepted value (hands it to the threads that use it).
    fn apply(&self, name: &str, v: &Value) -> Result<(), String>;
}

/// How a node's parameters behave at run time: every resolved value is declared, so
/// `ros2 param list/get/describe` answer; `ros2 param set` of a `dynamic` parameter goes
/// through `live` (the table's type and range as at start, then [`LiveParams::check`];
/// applied by [`LiveParams::apply`]); every other change is refused with a message naming
/// the parameter: applied at start only (restart with `-p`). Without `live` every change
/// is refused. Used by ros2-client's parameter store (validator and set action,
/// [`ParamRules::node_options`]) and by the parameter services
/// (`crate::param_service`: set_parameters_atomically, describe).
#[derive(Clone)]
pub struct ParamRules {
    table: &'static [Spec],
    start: Values,
    live: Option<std::sync::Arc<dyn LiveParams>>,
}

impl ParamRules {
    pub fn new(table: &'static [Spec], vals: &Values, live: Option<std::sync::Arc<dyn LiveParams>>) -> ParamRules {
        ParamRules { table, start: vals.clone(), live }
    }

    fn spec(&self, name: &str) -> Option<&'static Spec> {
        self.table.iter().find(|s| s.name == name)
    }

    /// May `name` change at run time?
    fn is_live(&self, spec: &Spec) -> bool {
        spec.live && self.live.is_some()
    }

    /// The validator: may `name` take `v` now?
    pub fn validate(&self, name: &str, v: &ros2_client::ParameterValue) -> Result<(), String> {
        let Some(spec) = self.spec(name) else {
            return Err(format!("unknown parameter '{name}'"));
        };
        let x = from_ros(spec, v).map_err(|e| e.to_string())?;
        match &self.live {
            Some(l) if spec.live => l.check(name, &x).map_err(|e| format!("parameter '{name}': {e}")),
            _ if self.start.get(name) == Some(&x) => Ok(()), // the declaration itself
            _ => Err(format!("parameter '{name}' is applied at start only; restart with -p {name}:=...")),
        }
    }

    /// The set action: hands an accepted value over.
    pub fn apply(&self, name: &str, v: &ros2_client::ParameterValue) -> Result<(), String> {
        match (&self.live, self.spec(name)) {
            (Some(l), Some(spec)) if spec.live => {
                let x = from_ros(spec, v).map_err(|e| e.to_string())?;
                l.apply(name, &x)
            }
            _ => Ok(()),
        }
    }

    /// Changes that each passed [`ParamRules::validate`], checked together
    /// (set_parameters_atomically): the live ones go to [`LiveParams::check_together`].
    pub fn check_together(&self, changes: &[(String, ros2_client::ParameterValue)]) -> Result<(), String> {
        let Some(l) = &self.live else { return Ok(()) };
        let mut live = Vec::new();
        for (name, v) in changes {
            if let Some(spec) = self.spec(name).filter(|s| s.live) {
                live.push((name.as_str(), from_ros(spec, v).map_err(|e| e.to_string())?));
            }
        }
        if live.len() < 2 {
            return Ok(());
        }
        l.check_together(&live).map_err(|e| {
            let names: Vec<&str> = live.iter().map(|(n, _)| *n).collect();
            format!("parameters {} together: {e}", names.join(", "))
        })
    }

    /// NodeOptions: rosout on, every resolved value declared, the validator and set action
    /// above, and ros2-client's parameter services OFF — `crate::param_service` serves
    /// them in both request layouts (ros2-client's answer the Fast DDS layout only).
    pub fn node_options(&self) -> ros2_client::NodeOptions {
        let mut o = ros2_client::NodeOptions::new().enable_rosout(true).start_parameter_services(false);
        for spec in self.table {
            if let Some(v) = self.start.get(spec.name) {
                o = o.declare_parameter(spec.name, to_ros(v));
            }
        }
        let (r1, r2) = (self.clone(), self.clone());
        o.parameter_validator(Box::new(move |name: &str, v: &ros2_client::ParameterValue| r1.validate(name, v)))
            .parameter_set_action(Box::new(move |name: &str, v: &ros2_client::ParameterValue| r2.apply(name, v)))
    }

    /// `describe_parameters` of `name` whose current value is `current` (None = no such
    /// parameter: ros2-client's "unknown parameter" descriptor). From the table: type,
    /// description, the rule (`floating_point_range` / `integer_range` for inclusive
    /// ranges; always as text in `additional_constraints`), read-only unless the
    /// parameter can change at run time. Names outside the table (ros2-client's built-in
    /// `use_sim_time`): ros2-client's descriptor.
    pub fn describe(&self, name: &str, current: Option<&ros2_client::ParameterValue>) -> ros2_client::parameters::ParameterDescriptor {
        use ros2_client::parameters::{NumericRange, ParameterDescriptor};
        let Some(v) = current else {
            return ParameterDescriptor::unknown(name);
        };
        let Some(spec) = self.spec(name) else {
            return ParameterDescriptor::from_value(name, v);
        };
        // ROS ranges are closed: an open end is given as text only
        let range = match (spec.kind, spec.check) {
            (Kind::Double | Kind::DoubleArray, Check::In(i)) if i.is_closed() => NumericRange::FloatingPointRange { from_value: i.lo, to_value: i.hi, step: 0.0 },
            (Kind::Int, Check::In(i)) if i.is_closed() => NumericRange::IntegerRange { from_value: i.lo.ceil() as i64, to_value: i.hi.floor() as i64, step: 0 },
            _ => NumericRange::NotSpecified,
        };
        let live = self.is_live(spec);
        let elems = if spec.kind == Kind::DoubleArray { "each element " } else { "" };
        let mut additional_constraints = match spec.check {
            Check::Any => String::new(),
            c => format!("{elems}{c}"),
        };
        if let Some(l) = spec.len.describe(None) {
            let sep = if additional_constraints.is_empty() { "" } else { "; " };
            additional_constraints = format!("{additional_constraints}{sep}{l}");
        }
        if !spec.unit.is_empty() {
            let sep = if additional_constraints.is_empty() { "" } else { "; " };
            additional_constraints = format!("{additional_constraints}{sep}unit {}", spec.unit);
        }
        let additional_constraints = if live {
            additional_constraints
        } else {
            let sep = if additional_constraints.is_empty() { "" } else { "; " };
            format!("{additional_constraints}{sep}applied at start only (restart with -p {name}:=...)")
        };
        ParameterDescriptor {
            name: name.to_string(),
            param_type: v.to_parameter_type(),
            description: spec.doc.to_string(),
            additional_constraints,
            read_only: !live,
            dynamic_typing: false,
            range,
        }
    }
}
