//! Logs on `/rosout` (rcl_interfaces/msg/Log), as rcl publishes them: every `tracing`
//! event at INFO or above that passes the process's filter (`RUST_LOG`), at its
//! severity (ERROR 40, WARN 30, INFO 20), named after the node (`ns.name`), with file,
//! line and the event's target as `function`. The rosout writer's QoS is rcl's
//! (vendor/ros2-client: reliable, transient local, keep-last 1000, lifespan 10 s).
//!
//! The [`RosoutLayer`] formats an event on the thread that logs it and hands it to a
//! bounded queue (never waits: when the queue is full the record is dropped and
//! counted); one `rosout` thread publishes. The control thread never feeds it (it calls
//! [`exclude_this_thread`]): it allocates nothing and must not wait, so its
//! rate-limited input-rejection warnings go to stderr and the counters only. Events of
//! RustDDS / ros2-client are not forwarded (a publish that logs would feed itself).

use std::{
    cell::Cell,
    fmt::Write as _,
    sync::{
        atomic::{AtomicU64, Ordering},
        mpsc::{sync_channel, Receiver, SyncSender, TrySendError},
        Mutex,
    },
    thread::JoinHandle,
};

use ros2_client::{builtin_interfaces::Time, rosout::NodeLoggingHandle, Log};
use tracing::{field::Field, Event, Level, Subscriber};
use tracing_subscriber::{layer::Context, Layer};

/// Records the queue holds before it drops (counted in [`dropped`]).
pub const QUEUE_LEN: usize = 256;

struct Record {
    stamp: Time,
    level: u8,
    target: &'static str,
    file: &'static str,
    line: u32,
    msg: String,
}

static QUEUE: Mutex<Option<SyncSender<Record>>> = Mutex::new(None);
static DROPPED: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static EXCLUDED: Cell<bool> = const { Cell::new(false) };
}

/// Events of the calling thread never go to /rosout (the control thread; the rosout
/// thread itself).
pub fn exclude_this_thread() {
    EXCLUDED.with(|e| e.set(true));
}

/// Records dropped because the queue was full.
pub fn dropped() -> u64 {
    DROPPED.load(Ordering::Relaxed)
}

/// rcl_interfaces/msg/Log level of a tracing level; `None` below INFO.
pub fn log_level(l: &Level) -> Option<u8> {
    match *l {
        Level::ERROR => Some(Log::ERROR),
        Level::WARN => Some(Log::WARN),
        Level::INFO => Some(Log::INFO),
        _ => None,
    }
}

/// rcl's logger name of a node: the fully qualified name without the leading `/`,
/// `/` → `.` (`/arm1/hybrid_smc_controller` → `arm1.hybrid_smc_controller`).
pub fn logger_name(fully_qualified: &str) -> String {
    fully_qualified.trim_start_matches('/').replace('/', ".")
}

/// The `tracing` layer feeding /rosout (installed by `init_logging`; a no-op until
/// [`start`]).
pub struct RosoutLayer;

struct Fields(String);

impl tracing::field::Visit for Fields {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            let rest = std::mem::take(&mut self.0);
            let _ = write!(self.0, "{value:?}");
            self.0.push_str(&rest);
        } else {
            let _ = write!(self.0, " {}={value:?}", field.name());
        }
    }
    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.0.insert_str(0, value);
        } else {
            let _ = write!(self.0, " {}={value}", field.name());
        }
    }
}

impl<S: Subscriber> Layer<S> for RosoutLayer {
    fn on_event(&self, event: &Event<'_>, _ctx: Context<'_, S>) {
        let meta = event.metadata();
        let Some(level) = log_level(meta.level()) else { return };
        let target = meta.target();
        if target.starts_with("rustdds") || target.starts_with("ros2_client") || EXCLUDED.with(Cell::get) {
            return;
        }
        let Some(tx) = QUEUE.lock().ok().and_then(|q| q.clone()) else { return };
        let mut f = Fields(String::new());
        event.record(&mut f);
        let rec = Record { stamp: Time::now(), level, target, file: meta.file().unwrap_or(""), line: meta.line().unwrap_or(0), msg: f.0 };
        if let Err(TrySendError::Full(_)) = tx.try_send(rec) {
            DROPPED.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The running rosout thread; dropping it closes the queue and joins the thread (so
/// its writer goes before the node).
pub struct Rosout(Option<JoinHandle<()>>);

impl Drop for Rosout {
    fn drop(&mut self) {
        if let Ok(mut q) = QUEUE.lock() {
            *q = None;
        }
        if let Some(t) = self.0.take() {
            let _ = t.join();
        }
    }
}

fn publish_all(rx: Receiver<Record>, handle: NodeLoggingHandle, name: String) {
    exclude_this_thread();
    while let Ok(r) = rx.recv() {
        let log = Log { stamp: r.stamp, level: r.level, name: name.clone(), msg: r.msg, file: r.file.into(), function: r.target.into(), line: r.line };
        handle.publish(log);
    }
}

/// Starts publishing this process's logs on /rosout through `handle` (a node created
/// with `enable_rosout(true)`), logger name from the node's fully qualified name.
pub fn start(handle: NodeLoggingHandle, fully_qualified: &str) -> Result<Rosout, String> {
    let (tx, rx) = sync_channel(QUEUE_LEN);
    let name = logger_name(fully_qualified);
    let t = std::thread::Builder::new().name("rosout".into()).spawn(move || publish_all(rx, handle, name)).map_err(|e| format!("rosout thread: {e}"))?;
    *QUEUE.lock().map_err(|_| "rosout queue poisoned".to_string())? = Some(tx);
    Ok(Rosout(Some(t)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_and_names_follow_rcl() {
        assert_eq!(log_level(&Level::ERROR), Some(40));
        assert_eq!(log_level(&Level::WARN), Some(30));
        assert_eq!(log_level(&Level::INFO), Some(20));
        assert_eq!(log_level(&Level::DEBUG), None);
        assert_eq!(logger_name("/hybrid_smc_controller"), "hybrid_smc_controller");
        assert_eq!(logger_name("/arm1/hybrid_smc_controller"), "arm1.hybrid_smc_controller");
    }
}
