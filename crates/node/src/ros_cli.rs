//! `hybrid-smc call …` / `hybrid-smc param …`: a small ROS 2 client for users without a ROS 2 installation
//! (and for the end-to-end tests), on ros2-client in the Fast DDS request layout
//! (`ServiceMapping::Enhanced`; the nodes' Trigger and parameter servers also answer
//! rmw_cyclonedds' layout, `crate::dual_service`, so `ros2 service call` / `ros2 param`
//! work on either middleware too).
//!
//! ```text
//! hybrid-smc call rearm            # /hybrid_smc_controller/rearm  (std_srvs/srv/Trigger)
//! hybrid-smc call reset            # /constrained_arm_sim/reset    (std_srvs/srv/Trigger)
//! hybrid-smc call /arm1/hybrid_smc_controller/rearm --timeout 10
//! hybrid-smc param get limits.force_max          # rcl_interfaces parameter services
//! hybrid-smc param set gains.k2:=20.0 limits.ramp_policy:=refuse
//! ```
//!
//! `call` prints `success: <bool>` and `message: <text>`. Exit code 0 = success true, 1 = the
//! service answered success false, 2 = bad command line, 3 = no answer (no such service
//! on the domain, or no reply within `--timeout`).
use std::process::ExitCode;
use std::time::Duration;

use ros2_client::{Client, NodeOptions, ServiceMapping, ServiceTypeName};

use crate::dds;
use crate::msgs::{TriggerRequest, TriggerResponse};
use crate::params::RosArgs;

const CALL_USAGE: &str = "usage: hybrid-smc call <rearm | reset | /absolute/service/name> [--ns /namespace] [--timeout SECONDS]\n\
  rearm = <ns>/hybrid_smc_controller/rearm, reset = <ns>/constrained_arm_sim/reset (std_srvs/srv/Trigger).\n\
  Exit 0: success true; 1: success false; 2: usage; 3: no answer within the timeout (default 10 s).";

/// A client participant: a node with a unique name, no parameter services, no rosout.
pub(crate) fn client_node(prefix: &str) -> Result<(ros2_client::Context, ros2_client::Node), String> {
    let name = format!("{prefix}_{}", std::process::id());
    let ra = RosArgs { node_name: Some(name.clone()), ..Default::default() };
    dds::open_node(&ra, &name, NodeOptions::new().enable_rosout(false).start_parameter_services(false))
}

/// Runs `fut` on a current-thread runtime next to the node's spinner; `None` on timeout.
pub(crate) fn run_with_spinner<F: std::future::Future>(spinner: ros2_client::Spinner, timeout: Duration, fut: F) -> Result<Option<F::Output>, String> {
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(|e| format!("tokio: {e}"))?;
    Ok(rt.block_on(async move {
        let task = tokio::spawn(spinner.spin());
        let r = tokio::time::timeout(timeout, fut).await.ok();
        task.abort();
        r
    }))
}

/// One call: sends `req`, returns its reply. The reply topic carries the replies to every
/// client of the service, also in rmw_cyclonedds' layout (`crate::dual_service`), which
/// this Fast DDS-layout client may fail to decode: those are skipped (ros2-client's
/// `async_call_service` would fail on them), the one for this request is kept.
pub(crate) async fn call<Q: ros2_client::Message + 'static, A: ros2_client::Message + 'static>(client: &Client<Q, A>, req: Q) -> Result<A, String> {
    let id = client.async_send_request(req).await.map_err(|e| format!("{e:?}"))?;
    loop {
        match client.async_receive_response(id).await {
            Ok(r) => return Ok(r),
            Err(e) => tracing::debug!("skipped a reply that is not for this client: {e:?}"),
        }
    }
}

/// Expands `rearm` / `reset` to the node-private service names in `ns`.
pub fn service_name(what: &str, ns: &str) -> String {
    let ns = ns.trim_end_matches('/');
    match what {
        "rearm" => format!("{ns}/{}/rearm", crate::controller::NODE_NAME),
        "reset" => format!("{ns}/{}/reset", crate::sim_node::NODE_NAME),
        other => other.to_string(),
    }
}

/// Calls a std_srvs/srv/Trigger service; `Ok(None)` = no answer within `timeout`.
pub fn call_trigger(service: &str, timeout: Duration) -> Result<Option<TriggerResponse>, String> {
    let (_ctx, mut node) = client_node("hybrid_smc_call")?;
    let client: Client<TriggerRequest, TriggerResponse> = node
        .create_client(
            ServiceMapping::Enhanced,
            &dds::topic_name(service)?,
            &ServiceTypeName::new("std_srvs", "Trigger"),
            crate::qos::RELIABLE10,
            crate::qos::RELIABLE10,
        )
        .map_err(|e| format!("client {service}: {e:?}"))?;
    let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
    let fut = async {
        client.wait_for_service(&node).await;
        // matched; give the reliable writer a moment to learn the reader's locators
        tokio::time::sleep(Duration::from_millis(50)).await;
        call(&client, TriggerRequest::default()).await
    };
    match run_with_spinner(spinner, timeout, fut)? {
        None => Ok(None),
        Some(Ok(r)) => Ok(Some(r)),
        Some(Err(e)) => Err(format!("call {service}: {e}")),
    }
}

/// Seconds in (0, 3600].
fn timeout_secs(v: &str) -> Result<f64, String> {
    match v.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 && t <= 3600.0 => Ok(t),
        _ => Err(format!("'{v}' is not a number of seconds in (0, 3600]")),
    }
}

/// The command line of `hybrid-smc call` (clap).
#[derive(clap::Args, Debug, Clone)]
#[command(about = "Call a std_srvs/srv/Trigger service of the nodes", after_help = CALL_USAGE)]
pub struct CallArgs {
    /// rearm (= <ns>/hybrid_smc_controller/rearm), reset (= <ns>/constrained_arm_sim/reset) or an absolute service name.
    pub service: String,
    /// Namespace of the node (for rearm / reset).
    #[arg(long, default_value = "/", value_parser = |s: &str| Ok::<_, String>(absolute_name(s)))]
    pub ns: String,
    /// Seconds to wait for the answer.
    #[arg(long, default_value_t = 10.0, value_parser = timeout_secs)]
    pub timeout: f64,
}

/// `hybrid-smc call …`
pub fn call_main(a: CallArgs) -> ExitCode {
    crate::init_logging();
    let CallArgs { service: what, ns, timeout } = a;
    let service = service_name(&what, &ns);
    if !service.starts_with('/') {
        eprintln!("hybrid-smc call: '{what}' is neither rearm, reset nor an absolute service name\n{CALL_USAGE}");
        return ExitCode::from(2);
    }
    match call_trigger(&service, Duration::from_secs_f64(timeout)) {
        Ok(Some(r)) => {
            println!("service: {service}\nsuccess: {}\nmessage: {}", r.success, r.message);
            if r.success {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Ok(None) => {
            eprintln!("hybrid-smc call: no answer from {service} within {timeout} s (is the node running on this ROS_DOMAIN_ID?)");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("hybrid-smc call: {e}");
            ExitCode::from(3)
        }
    }
}

const PARAM_USAGE: &str = "usage: hybrid-smc param <list | get NAME... | set NAME:=VALUE...> [--node /fully/qualified/node] [--timeout SECONDS]\n\
  Node default /hybrid_smc_controller. VALUE is a YAML literal (15.0, [1.0, 2.0], stretch); an integer\n\
  given for a double parameter is sent as a double. Exit 0: all answered and accepted; 1: a set was\n\
  refused or a name is unknown (the reason is printed); 2: usage; 3: no answer within the timeout (default 10 s).";

/// A value for the wire: `text` parsed as YAML, shaped by the declared type `ptype`
/// (rcl_interfaces/ParameterType; 0 = unknown: by the literal's own type).
pub fn param_value(text: &str, ptype: u8) -> Result<ros2_client::ParameterValue, String> {
    use ros2_client::parameters::raw::ParameterType as T;
    use ros2_client::ParameterValue as P;
    use serde_yaml::Value as Y;
    let y: Y = serde_yaml::from_str(text).unwrap_or_else(|_| Y::String(text.to_string()));
    let num = |y: &Y| y.as_f64().ok_or_else(|| format!("'{text}' is not a number"));
    Ok(match (ptype, &y) {
        (T::BOOL, Y::Bool(b)) => P::Boolean(*b),
        (T::INTEGER, Y::Number(n)) if n.is_i64() => P::Integer(n.as_i64().unwrap_or_default()),
        (T::DOUBLE, _) => P::Double(num(&y)?),
        (T::STRING, Y::String(s)) => P::String(s.clone()),
        (T::STRING, _) => P::String(text.to_string()),
        (T::DOUBLE_ARRAY, Y::Sequence(s)) => P::DoubleArray(s.iter().map(num).collect::<Result<_, _>>()?),
        (T::STRING_ARRAY, Y::Sequence(s)) => P::StringArray(s.iter().map(|e| e.as_str().map(str::to_string).ok_or_else(|| format!("'{text}' is not a list of strings"))).collect::<Result<_, _>>()?),
        (T::NOT_SET, Y::Bool(b)) => P::Boolean(*b),
        (T::NOT_SET, Y::Number(n)) if n.is_i64() => P::Integer(n.as_i64().unwrap_or_default()),
        (T::NOT_SET, Y::Number(_)) => P::Double(num(&y)?),
        (T::NOT_SET, Y::Sequence(s)) => P::DoubleArray(s.iter().map(num).collect::<Result<_, _>>()?),
        (T::NOT_SET, _) => P::String(text.to_string()),
        _ => return Err(format!("'{text}' does not fit the parameter's type ({ptype})")),
    })
}

/// A parameter value as text (YAML-like, as `ros2 param get` shows it).
pub fn show(v: &ros2_client::ParameterValue) -> String {
    use ros2_client::ParameterValue as P;
    match v {
        P::NotSet => "(not set)".into(),
        P::Boolean(b) => b.to_string(),
        P::Integer(i) => i.to_string(),
        P::Double(x) => format!("{x:?}"),
        P::String(s) => s.clone(),
        P::ByteArray(b) => format!("{b:?}"),
        P::BooleanArray(b) => format!("{b:?}"),
        P::IntegerArray(i) => format!("{i:?}"),
        P::DoubleArray(x) => format!("[{}]", x.iter().map(|e| format!("{e:?}")).collect::<Vec<_>>().join(", ")),
        P::StringArray(s) => format!("{s:?}"),
    }
}

/// What `hybrid-smc param` does.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamVerb {
    List,
    Get,
    Set,
}

/// The command line of `hybrid-smc param` (clap).
#[derive(clap::Args, Debug, Clone)]
#[command(about = "list | get NAME... | set NAME:=VALUE... on a node's parameter services", after_help = PARAM_USAGE)]
pub struct ParamArgs {
    pub verb: ParamVerb,
    /// Names (get) or NAME:=VALUE (set).
    pub items: Vec<String>,
    /// The node (default /hybrid_smc_controller).
    #[arg(long, value_parser = |s: &str| Ok::<_, String>(absolute_name(s)))]
    pub node: Option<String>,
    /// Seconds to wait for the answers.
    #[arg(long, default_value_t = 10.0, value_parser = timeout_secs)]
    pub timeout: f64,
}

/// `hybrid-smc param …`
pub fn param_main(a: ParamArgs) -> ExitCode {
    use ros2_client::rcl_interfaces as rcl;
    crate::init_logging();
    let node_fqn = a.node.clone().unwrap_or_else(|| format!("/{}", crate::controller::NODE_NAME));
    let timeout = a.timeout;
    let items = a.items.clone();
    let verb = match a.verb {
        ParamVerb::List => "list",
        ParamVerb::Get => "get",
        ParamVerb::Set => "set",
    }
    .to_string();
    let mut sets: Vec<(String, String)> = vec![];
    match a.verb {
        ParamVerb::List if items.is_empty() => {}
        ParamVerb::Get if !items.is_empty() => {}
        ParamVerb::Set if !items.is_empty() => {
            for it in &items {
                match it.split_once(":=") {
                    Some((k, v)) if !k.is_empty() => sets.push((k.to_string(), v.to_string())),
                    _ => {
                        eprintln!("hybrid-smc param set: expected NAME:=VALUE, got '{it}'");
                        return ExitCode::from(2);
                    }
                }
            }
        }
        _ => {
            eprintln!("hybrid-smc param: bad command line\n{PARAM_USAGE}");
            return ExitCode::from(2);
        }
    }
    let run = || -> Result<Option<u8>, String> {
        let (_ctx, mut node) = client_node("hybrid_smc_param")?;
        let svc = |n: &str| dds::topic_name(&format!("{node_fqn}/{n}"));
        let q = crate::qos::RELIABLE10;
        let list: Client<rcl::ListParametersRequest, rcl::ListParametersResponse> = node
            .create_client(ServiceMapping::Enhanced, &svc("list_parameters")?, &ServiceTypeName::new("rcl_interfaces", "ListParameters"), q.clone(), q.clone())
            .map_err(|e| format!("{e:?}"))?;
        let get: Client<rcl::GetParametersRequest, rcl::GetParametersResponse> = node
            .create_client(ServiceMapping::Enhanced, &svc("get_parameters")?, &ServiceTypeName::new("rcl_interfaces", "GetParameters"), q.clone(), q.clone())
            .map_err(|e| format!("{e:?}"))?;
        let types: Client<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse> = node
            .create_client(ServiceMapping::Enhanced, &svc("get_parameter_types")?, &ServiceTypeName::new("rcl_interfaces", "GetParameterTypes"), q.clone(), q.clone())
            .map_err(|e| format!("{e:?}"))?;
        let set: Client<rcl::SetParametersRequest, rcl::SetParametersResponse> = node
            .create_client(ServiceMapping::Enhanced, &svc("set_parameters")?, &ServiceTypeName::new("rcl_interfaces", "SetParameters"), q.clone(), q)
            .map_err(|e| format!("{e:?}"))?;
        let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
        let verb = verb.clone();
        let fut = async {
            let mut bad = false;
            match verb.as_str() {
                "list" => {
                    list.wait_for_service(&node).await;
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    let r = call(&list, rcl::ListParametersRequest { prefixes: vec![], depth: 0 }).await?;
                    let mut names = r.result.names;
                    names.sort();
                    for n in names {
                        println!("{n}");
                    }
                }
                "get" => {
                    get.wait_for_service(&node).await;
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    let r = call(&get, rcl::GetParametersRequest { names: items.clone() }).await?;
                    for (k, n) in items.iter().enumerate() {
                        let v = r.values.get(k).cloned().map(ros2_client::ParameterValue::from).unwrap_or(ros2_client::ParameterValue::NotSet);
                        if v == ros2_client::ParameterValue::NotSet {
                            bad = true;
                        }
                        println!("{n}: {}", show(&v));
                    }
                }
                _ => {
                    types.wait_for_service(&node).await;
                    set.wait_for_service(&node).await;
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    let names: Vec<String> = sets.iter().map(|(k, _)| k.clone()).collect();
                    let t = call(&types, rcl::GetParameterTypesRequest { names }).await?;
                    let mut params = vec![];
                    for (k, (n, v)) in sets.iter().enumerate() {
                        let pv = param_value(v, t.values.get(k).copied().unwrap_or(0)).map_err(|e| format!("{n}: {e}"))?;
                        params.push(ros2_client::parameters::raw::Parameter { name: n.clone(), value: pv.into() });
                    }
                    let r = call(&set, rcl::SetParametersRequest { parameter: params }).await?;
                    for (k, (n, v)) in sets.iter().enumerate() {
                        match r.results.get(k) {
                            Some(x) if x.successful => println!("{n}: set to {v}"),
                            Some(x) => {
                                bad = true;
                                println!("{n}: refused: {}", x.reason);
                            }
                            None => {
                                bad = true;
                                println!("{n}: no result");
                            }
                        }
                    }
                }
            }
            Ok::<bool, String>(bad)
        };
        match run_with_spinner(spinner, Duration::from_secs_f64(timeout), fut)? {
            None => Ok(None),
            Some(Ok(bad)) => Ok(Some(if bad { 1 } else { 0 })),
            Some(Err(e)) => Err(e),
        }
    };
    match run() {
        Ok(Some(code)) => ExitCode::from(code),
        Ok(None) => {
            eprintln!("hybrid-smc param: no answer from {node_fqn} within {timeout} s (is the node running on this ROS_DOMAIN_ID?)");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("hybrid-smc param: {e}");
            ExitCode::from(3)
        }
    }
}

/// A ROS name made absolute (a leading `/` added when missing).
fn absolute_name(name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else {
        format!("/{name}")
    }
}

