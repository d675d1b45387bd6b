//! DDS plumbing shared by the nodes: context (ROS_DOMAIN_ID), node, topics by resolved
//! name, mailbox.
use std::sync::{Arc, Condvar, Mutex, OnceLock};
use std::time::Duration;

use ros2_client::{entities_info::DiscoveryLayout, Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};

use crate::params::RosArgs;

/// `ROS_DOMAIN_ID` from the environment (0 when unset); Err on a bad value.
pub fn domain_id() -> Result<u16, String> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => match s.trim().parse::<u16>() {
            Ok(d) if d <= 232 => Ok(d),
            _ => Err(format!("ROS_DOMAIN_ID='{s}' is not an integer in [0, 232]")),
        },
    }
}

/// The REP 2016 type hash (`RIHS01_…`) of a DDS type name, for the types the nodes use
/// (crate `typehash`); `None` for others.
pub fn type_hash(dds_type: &str) -> Option<String> {
    static REGISTRY: OnceLock<Option<typehash::Registry>> = OnceLock::new();
    REGISTRY.get_or_init(|| typehash::Registry::standard().ok()).as_ref()?.hash_for_dds_type(dds_type)
}

/// The Gid layout of the `ros_discovery_info` the nodes publish: Humble's (24 octets)
/// if `HYBRID_SMC_ROS_DISTRO` — or, when that is unset, `ROS_DISTRO` — is `humble`
/// (or `galactic`, `foxy`), Jazzy's (16) otherwise. Humble and Jazzy peers cannot
/// read each other's; the nodes read both.
pub fn discovery_layout() -> DiscoveryLayout {
    let distro = std::env::var("HYBRID_SMC_ROS_DISTRO").or_else(|_| std::env::var("ROS_DISTRO")).unwrap_or_default();
    DiscoveryLayout::for_distro(&distro)
}

/// The DDS context every process of this project opens: `ROS_DOMAIN_ID`, every
/// endpoint announcing its type hash in USER_DATA as ROS 2 Jazzy's rmw do (REP 2016),
/// `ros_discovery_info` in the layout of [`discovery_layout`].
pub fn open_context() -> Result<Context, String> {
    let dom = domain_id()?;
    let opts = ContextOptions::new().domain_id(dom).type_hashes(Arc::new(type_hash)).discovery_layout(discovery_layout());
    Context::with_options(opts).map_err(|e| format!("DDS: {e:?}"))
}

/// Opens the DDS participant and the ROS node.
pub fn open_node(args: &RosArgs, default_name: &str, opts: NodeOptions) -> Result<(Context, Node), String> {
    let ctx = open_context()?;
    let ns = args.namespace();
    let name = args.node_name(default_name);
    let nn = NodeName::new(&ns, name).map_err(|e| format!("node name '{ns}/{name}': {e:?}"))?;
    let node = ctx.new_node(nn, opts).map_err(|e| format!("node: {e:?}"))?;
    Ok((ctx, node))
}

/// Longest name / frame id the input size limits allow for (bytes).
const NAME_MAX: usize = 256;
/// Largest accepted serialized samples per input (issue 11): RustDDS refuses larger ones
/// before decoding or allocating (`rustdds::set_max_sample_size`), counted per topic
/// (`/diagnostics` `rejected.<topic>_oversize`). Twice the CDR size of the largest valid
/// message: a JointState of `MAX_JOINTS` joints (header, names, position, velocity,
/// effort) with names and frame id of `NAME_MAX` bytes is ≈ 2.6 kB (limit 5.1 kB).
pub const JOINT_STATE_MAX_BYTES: usize =
    2 * (4 + 8 + 4 + NAME_MAX + 4 + crate::msgs::MAX_JOINTS * (4 + NAME_MAX) + 3 * (8 + 8 * crate::msgs::MAX_JOINTS));
/// WrenchStamped: header + 6 doubles.
pub const WRENCH_MAX_BYTES: usize = 2 * (4 + 8 + 4 + NAME_MAX + 8 + 6 * 8);
/// Setpoints, re-arm, commands: Float64, PointStamped, HybridSetpoint, Empty,
/// Float64MultiArray of ≤ MAX_JOINTS values (with a layout of a few labelled dims).
pub const SMALL_MAX_BYTES: usize = 4096;

fn limited() -> &'static Mutex<Vec<(String, String)>> {
    static L: std::sync::OnceLock<Mutex<Vec<(String, String)>>> = std::sync::OnceLock::new();
    L.get_or_init(Default::default)
}

/// Limits the serialized size of the samples a subscription of the resolved topic
/// `full` accepts (call before creating it). `key` names the counter.
pub fn limit_sample_size(full: &str, key: &str, max_bytes: usize) {
    let dds = format!("rt/{}", full.trim_start_matches('/'));
    rustdds::set_max_sample_size(&dds, max_bytes);
    limited().lock().unwrap_or_else(|e| e.into_inner()).push((format!("{key}_oversize"), dds));
}

/// `(counter key, refused samples)` of every limited input.
pub fn oversize_refused() -> Vec<(String, u64)> {
    limited().lock().unwrap_or_else(|e| e.into_inner()).iter().map(|(k, t)| (k.clone(), rustdds::refused_samples(t))).collect()
}

/// Splits an absolute resolved topic name into a ros2-client `Name`.
pub fn topic_name(full: &str) -> Result<Name, String> {
    let (ns, base) = match full.rfind('/') {
        Some(0) => ("/", &full[1..]),
        Some(i) => (&full[..i], &full[i + 1..]),
        None => ("/", full),
    };
    Name::new(ns, base).map_err(|e| format!("topic name '{full}': {e:?}"))
}

/// Creates a topic by its (already resolved) absolute name.
pub fn topic(node: &Node, full: &str, pkg: &str, ty: &str, qos: &QosProfile) -> Result<ros2_client::dds::rustdds::Topic, String> {
    node.create_topic(&topic_name(full)?, MessageTypeName::new(pkg, ty), qos)
        .map_err(|e| format!("topic {full}: {e:?}"))
}

/// Single-slot mailbox for `Copy` samples: the writer overwrites, the reader copies the
/// newest. The lock is held only for the copy (never across I/O); `wait_newer` lets a
/// reader block for the next sample (lock-step mode).
pub struct Mailbox<T: Copy> {
    slot: Mutex<(u64, T)>,
    cv: Condvar,
}

impl<T: Copy> Mailbox<T> {
    pub fn new(v: T) -> Self {
        Mailbox { slot: Mutex::new((0, v)), cv: Condvar::new() }
    }
    /// Stores a new sample and wakes a waiting reader.
    pub fn put(&self, v: T) {
        let mut g = self.slot.lock().unwrap_or_else(|e| e.into_inner());
        g.0 += 1;
        g.1 = v;
        drop(g);
        self.cv.notify_all();
    }
    /// `(sequence, value)`; sequence 0 = never written.
    #[inline]
    pub fn get(&self) -> (u64, T) {
        *self.slot.lock().unwrap_or_else(|e| e.into_inner())
    }
    /// Waits until the sequence is above `seen` or the timeout passes.
    pub fn wait_newer(&self, seen: u64, timeout: Duration) -> (u64, T) {
        let g = self.slot.lock().unwrap_or_else(|e| e.into_inner());
        let (g, _) = self
            .cv
            .wait_timeout_while(g, timeout, |s| s.0 <= seen)
            .unwrap_or_else(|e| e.into_inner());
        *g
    }
}

/// How often the spinner is polled. The ros2-client spinner also subscribes `/clock`
/// (for its own sim time, which these nodes do not use): woken per sample, it cost the
/// controller ≈ 1000 thread wake-ups/s and ≈ 5 % of a core beside a simulator
/// publishing `/clock` at 1 kHz. Polled at this period instead, graph events wait at
/// most this long; `/clock` samples just overwrite the reader's keep-last-1 slot in
/// between. (The parameter services are not the spinner's: `crate::param_service`.)
pub const SPIN_POLL: Duration = Duration::from_millis(20);

/// Starts the ros2-client spinner on its own thread (needed for discovery/matching,
/// graph events and rosout), polled every [`SPIN_POLL`] with a no-op waker (the
/// spinner is executor-agnostic: every poll re-checks all its streams). Returns the
/// thread handle; it ends when `stop` is set.
pub fn spawn_spinner(node: &mut Node, stop: std::sync::Arc<std::sync::atomic::AtomicBool>) -> Result<std::thread::JoinHandle<()>, String> {
    let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
    let h = std::thread::Builder::new()
        .name("ros-spinner".into())
        .spawn(move || {
            use std::future::Future;
            use std::task::{Context, Poll};
            let mut fut = Box::pin(spinner.spin());
            let mut cx = Context::from_waker(futures::task::noop_waker_ref());
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                if let Poll::Ready(r) = fut.as_mut().poll(&mut cx) {
                    if let Err(e) = r {
                        tracing::error!("spinner ended: {e:?}");
                    }
                    return;
                }
                std::thread::sleep(SPIN_POLL);
            }
        })
        .map_err(|e| e.to_string())?;
    Ok(h)
}

/// Installs SIGINT/SIGTERM handlers that set the returned flag.
pub fn stop_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    let f = FLAG.get_or_init(|| Arc::new(AtomicBool::new(false))).clone();
    extern "C" fn on_signal(_: libc::c_int) {
        if let Some(f) = FLAG.get() {
            f.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    }
    // SAFETY: the handler only does an atomic store (async-signal-safe).
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
    f
}
