//! The six `rcl_interfaces` parameter services of a node (`~/get_parameters`,
//! `~/get_parameter_types`, `~/set_parameters`, `~/set_parameters_atomically`,
//! `~/list_parameters`, `~/describe_parameters`), answering both ROS 2 request layouts
//! ([`DualServer`], `crate::dual_service`), so `ros2 param get/set/list/describe` work on
//! rmw_fastrtps and on rmw_cyclonedds alike.
//!
//! ros2-client 0.12.1 serves these services only in the Fast DDS layout (its spinner
//! creates them with `ServiceMapping::Enhanced`, not configurable), so the nodes create
//! themselves with `start_parameter_services(false)` and serve them here, from one thread
//! (`ros-params`). The values stay in ros2-client's parameter store, through its public
//! API: [`Node::get_parameter`], [`Node::list_parameters`] and [`Node::set_parameter`] —
//! the latter runs the same rules as ros2-client's own services (declared names only, no
//! type change, `use_sim_time` boolean, then the validator and the set action of
//! [`ParamRules`]) and publishes `/parameter_events`. So, as before:
//!
//! - get / get_parameter_types: ros2-client's answers (`NOT_SET` for unknown names);
//! - set_parameters: one [`Node::set_parameter`] per parameter, each with its own result
//!   and reason (rclcpp's semantics), one `/parameter_events` sample per accepted change;
//! - list_parameters: rclcpp's prefix/depth rules, as ros2-client's store implements them
//!   ([`list`]: ros2-client does not export that function);
//! - set_parameters_atomically: every parameter is checked first, as ros2-client does
//!   (declared, same type, `use_sim_time` boolean, validator), and additionally the set as
//!   a whole ([`ParamRules::check_together`]: cross-parameter rules of the live
//!   parameters on the combined candidate, which ros2-client cannot know), then applied in
//!   order with [`Node::set_parameter`]. Differences from ros2-client's own service: one
//!   `/parameter_events` sample per parameter instead of one for the whole set (the store's
//!   atomic set is not public); and a set that each parameter alone would pass but
//!   that is invalid as a whole is refused before anything changes, where ros2-client's
//!   set action could fail half-way.
//! - describe_parameters: from the parameter table ([`ParamRules::describe`]: the
//!   description, the allowed range as `floating_point_range` / `integer_range` where ROS
//!   can express it and as text in `additional_constraints`, `read_only` for the
//!   parameters applied at start only) instead of ros2-client's placeholder
//!   ("description missing, not implemented", never read-only, no range).
//!
//! Every request is logged at info, `service <name>: …` with its layout (as the Trigger
//! services do; tests/e2e/params_cyclone.sh counts them).
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces as rcl;
use ros2_client::{Context, Node, ParameterValue, ServiceTypeName};
use rustdds::mio1::{Events, Poll, Token};

use crate::dual_service::DualServer;
use crate::params::ParamRules;

/// The six servers of one node.
pub struct ParamServices {
    get: DualServer<rcl::GetParametersRequest, rcl::GetParametersResponse>,
    types: DualServer<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse>,
    set: DualServer<rcl::SetParametersRequest, rcl::SetParametersResponse>,
    atomic: DualServer<rcl::SetParametersRequest, rcl::SetParametersAtomicallyResponse>,
    list: DualServer<rcl::ListParametersRequest, rcl::ListParametersResponse>,
    describe: DualServer<rcl::DescribeParametersRequest, rcl::DescribeParametersResponse>,
    rules: ParamRules,
}

impl ParamServices {
    /// Creates the servers `<fqn>/get_parameters` … on the node (which must have been
    /// opened with [`ParamRules::node_options`]: parameter services of ros2-client off).
    pub fn new(ctx: &Context, node: &mut Node, fqn: &str, rules: ParamRules) -> Result<Self, String> {
        let svc = |n: &str| format!("{}/{n}", fqn.trim_end_matches('/'));
        let ty = |t: &str| ServiceTypeName::new("rcl_interfaces", t);
        Ok(ParamServices {
            get: DualServer::new(ctx, node, &svc("get_parameters"), &ty("GetParameters"))?,
            types: DualServer::new(ctx, node, &svc("get_parameter_types"), &ty("GetParameterTypes"))?,
            set: DualServer::new(ctx, node, &svc("set_parameters"), &ty("SetParameters"))?,
            atomic: DualServer::new(ctx, node, &svc("set_parameters_atomically"), &ty("SetParametersAtomically"))?,
            list: DualServer::new(ctx, node, &svc("list_parameters"), &ty("ListParameters"))?,
            describe: DualServer::new(ctx, node, &svc("describe_parameters"), &ty("DescribeParameters"))?,
            rules,
        })
    }

    /// Serves all six on thread `ros-params` until `stop`. Set requests may block while
    /// the set action hands a value over (never on the control thread).
    pub fn spawn(self, node: Arc<Node>, stop: Arc<AtomicBool>) -> Result<std::thread::JoinHandle<()>, String> {
        std::thread::Builder::new().name("ros-params".into()).spawn(move || self.serve(&node, &stop)).map_err(|e| e.to_string())
    }

    fn serve(mut self, node: &Node, stop: &AtomicBool) {
        let Ok(poll) = Poll::new() else {
            tracing::error!("parameter services: mio poll failed; not served");
            return;
        };
        let reg = poll.registry();
        let ok = self.get.register(reg, Token(0)).is_ok()
            && self.types.register(reg, Token(1)).is_ok()
            && self.set.register(reg, Token(2)).is_ok()
            && self.atomic.register(reg, Token(3)).is_ok()
            && self.list.register(reg, Token(4)).is_ok()
            && self.describe.register(reg, Token(5)).is_ok();
        if !ok {
            tracing::error!("parameter services: mio register failed; not served");
            return;
        }
        let mut poll = poll;
        let mut ev = Events::with_capacity(16);
        while !stop.load(Ordering::Relaxed) {
            let _ = poll.poll(&mut ev, Some(Duration::from_millis(100)));
            self.answer_all(node);
        }
    }

    /// Answers whatever is waiting on any of the six.
    fn answer_all(&mut self, node: &Node) {
        let rules = &self.rules;
        let n = self.get.name().to_string();
        self.get.answer_pending(|layout, r| {
            let values = r.names.iter().map(|k| raw::ParameterValue::from(node.get_parameter(k).unwrap_or(ParameterValue::NotSet))).collect();
            tracing::info!(layout = layout.name(), "service {n}: get {:?}", r.names);
            rcl::GetParametersResponse { values }
        });
        let n = self.types.name().to_string();
        self.types.answer_pending(|layout, r| {
            let values = r.names.iter().map(|k| ParameterValue::to_parameter_type_raw(&node.get_parameter(k).unwrap_or(ParameterValue::NotSet))).collect();
            tracing::info!(layout = layout.name(), "service {n}: types of {:?}", r.names);
            rcl::GetParameterTypesResponse { values }
        });
        let n = self.set.name().to_string();
        self.set.answer_pending(|layout, r| {
            let results = r
                .parameter
                .into_iter()
                .map(|p| {
                    let name = p.name.clone();
                    let res = node.set_parameter(&name, ParameterValue::from(p.value));
                    log_set(&n, layout.name(), &name, &res);
                    raw::SetParametersResult::from(res)
                })
                .collect();
            rcl::SetParametersResponse { results }
        });
        let n = self.atomic.name().to_string();
        self.atomic.answer_pending(|layout, r| {
            let params: Vec<(String, ParameterValue)> = r.parameter.into_iter().map(|p| (p.name, ParameterValue::from(p.value))).collect();
            let res = set_atomically(node, rules, &params);
            let names: Vec<&str> = params.iter().map(|(k, _)| k.as_str()).collect();
            log_set(&n, layout.name(), &names.join(", "), &res);
            rcl::SetParametersAtomicallyResponse { result: res.into() }
        });
        let n = self.list.name().to_string();
        self.list.answer_pending(|layout, r| {
            let result = list(&node.list_parameters(), &r.prefixes, r.depth);
            tracing::info!(layout = layout.name(), "service {n}: list (prefixes {:?}, depth {}): {} names", r.prefixes, r.depth, result.names.len());
            rcl::ListParametersResponse { result }
        });
        let n = self.describe.name().to_string();
        self.describe.answer_pending(|layout, r| {
            let values = r.names.iter().map(|k| raw::ParameterDescriptor::from(rules.describe(k, node.get_parameter(k).as_ref()))).collect();
            tracing::info!(layout = layout.name(), "service {n}: describe {:?}", r.names);
            rcl::DescribeParametersResponse { values }
        });
    }
}

fn log_set(service: &str, layout: &str, what: &str, res: &Result<(), String>) {
    match res {
        Ok(()) => tracing::info!(layout, "service {service}: set {what}: accepted"),
        Err(e) => tracing::warn!(layout, "service {service}: set {what}: refused: {e}"),
    }
}

/// set_parameters_atomically (module docs): all checked alone and together, then applied.
pub fn set_atomically(node: &Node, rules: &ParamRules, params: &[(String, ParameterValue)]) -> Result<(), String> {
    for (name, v) in params {
        store_rules(node.get_parameter(name).as_ref(), name, v)?;
        if name != USE_SIM_TIME {
            rules.validate(name, v)?;
        }
    }
    rules.check_together(params)?;
    for (name, v) in params {
        node.set_parameter(name, v.clone())?;
    }
    Ok(())
}

/// ros2-client's built-in parameter (`ParameterStore::USE_SIM_TIME`, crate-private).
const USE_SIM_TIME: &str = "use_sim_time";

/// The checks ros2-client's store makes before the validator (`ParameterStore::validate`
/// and `check_value`, crate-private there; same messages), for a node that does not allow
/// undeclared parameters. `existing` = the current value.
fn store_rules(existing: Option<&ParameterValue>, name: &str, v: &ParameterValue) -> Result<(), String> {
    let Some(existing) = existing else {
        return Err(format!("Setting undeclared parameter '{name}' is not allowed."));
    };
    if !matches!(v, ParameterValue::NotSet) && !matches!(existing, ParameterValue::NotSet) && std::mem::discriminant(existing) != std::mem::discriminant(v) {
        return Err(format!("Cannot change type of parameter '{name}' from {:?} to {:?}.", existing.to_parameter_type(), v.to_parameter_type()));
    }
    if name == USE_SIM_TIME && !matches!(v, ParameterValue::Boolean(_)) {
        return Err(format!("Parameter '{name}' must be Boolean."));
    }
    Ok(())
}

/// A `ListParameters` answer over `names` with rclcpp's semantics (ros2-client's
/// `ParameterStore::list`, which it does not export): with no `prefixes`, the names with
/// fewer than `depth` dots (0 = unlimited); otherwise the names equal to a prefix or
/// under `prefix.` within `depth` further levels. `prefixes` of the answer: the distinct
/// namespaces (up to the last dot) of the listed names.
pub fn list(names: &[String], prefixes: &[String], depth: u64) -> rcl::ListParametersResult {
    let within_depth = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
    let mut result = rcl::ListParametersResult { names: vec![], prefixes: vec![] };
    let mut sorted: Vec<&String> = names.iter().collect();
    sorted.sort();
    for name in sorted {
        let get_all = prefixes.is_empty() && within_depth(name);
        let prefix_matches = prefixes.iter().any(|prefix| {
            name == prefix || name.strip_prefix(prefix.as_str()).and_then(|rest| rest.strip_prefix('.')).is_some_and(|rest| within_depth(&format!(".{rest}")))
        });
        if get_all || prefix_matches {
            result.names.push(name.clone());
            if let Some((namespace, _)) = name.rsplit_once('.') {
                if !result.prefixes.iter().any(|p| p == namespace) {
                    result.prefixes.push(namespace.to_string());
                }
            }
        }
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_matches_rclcpp_as_ros2_client_does() {
        // ros2-client 0.12.1 parameters.rs `list_matches_rclcpp`, same cases
        let names: Vec<String> = ["a", "a.b", "a.b.c", "ab", "x.y", "use_sim_time"].iter().map(|s| s.to_string()).collect();
        let l = |p: &[&str], d| list(&names, &p.iter().map(|s| s.to_string()).collect::<Vec<_>>(), d);
        let all = l(&[], 0);
        assert_eq!(all.names, ["a", "a.b", "a.b.c", "ab", "use_sim_time", "x.y"]);
        assert_eq!(all.prefixes, ["a", "a.b", "x"]);
        assert_eq!(l(&[], 1).names, ["a", "ab", "use_sim_time"]);
        assert_eq!(l(&["a"], 0).names, ["a", "a.b", "a.b.c"]);
        assert_eq!(l(&["a"], 1).names, ["a"]);
        assert_eq!(l(&["a"], 2).names, ["a", "a.b"]);
    }

    #[test]
    fn store_rules_are_ros2_clients() {
        use ParameterValue as P;
        assert_eq!(store_rules(None, "q", &P::Integer(1)).unwrap_err(), "Setting undeclared parameter 'q' is not allowed.");
        let e = store_rules(Some(&P::Double(1.0)), "gains.k2", &P::Integer(2)).unwrap_err();
        assert!(e.starts_with("Cannot change type of parameter 'gains.k2'"), "{e}");
        assert!(store_rules(Some(&P::Boolean(false)), USE_SIM_TIME, &P::Boolean(true)).is_ok());
        assert!(store_rules(Some(&P::Double(1.0)), "gains.k2", &P::Double(2.0)).is_ok());
        assert!(store_rules(Some(&P::Double(1.0)), "gains.k2", &P::NotSet).is_ok(), "NotSet is the validator's to refuse");
    }
}
