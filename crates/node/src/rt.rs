//! Real-time helpers: monotonic clock, absolute-deadline sleep (clock_nanosleep with
//! TIMER_ABSTIME), timer slack, lock-free histograms and the fixed-rate ticker with
//! overrun handling (skip to the next future deadline, never a burst of catch-up
//! steps).
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

/// CLOCK_MONOTONIC in nanoseconds.
#[inline]
pub fn now_ns() -> i64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: valid pointer to a timespec on the stack.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as i64 * 1_000_000_000 + ts.tv_nsec as i64
}

/// CLOCK_REALTIME in nanoseconds since the Unix epoch.
#[inline]
pub fn realtime_ns() -> i64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: valid pointer to a timespec on the stack.
    unsafe { libc::clock_gettime(libc::CLOCK_REALTIME, &mut ts) };
    ts.tv_sec as i64 * 1_000_000_000 + ts.tv_nsec as i64
}

/// A receive time stamped on CLOCK_REALTIME (RustDDS stamps each incoming sample with
/// `Timestamp::now()`) moved onto CLOCK_MONOTONIC, given both clocks read now. Falls
/// back to `now_mono` when the stamp is missing or not within the last second (clock
/// stepped): a sample can never look older than it is by more than the gap between the
/// two clock reads.
#[inline]
pub fn monotonic_from_realtime(recv_rt_ns: Option<i64>, now_rt_ns: i64, now_mono_ns: i64) -> i64 {
    match recv_rt_ns {
        Some(r) => {
            let age = now_rt_ns - r;
            if (0..1_000_000_000).contains(&age) {
                now_mono_ns - age
            } else {
                now_mono_ns
            }
        }
        None => now_mono_ns,
    }
}

/// Sleeps until the absolute CLOCK_MONOTONIC time `deadline_ns` (retries on EINTR).
#[inline]
pub fn sleep_until(deadline_ns: i64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    loop {
        // SAFETY: valid timespec; remaining-time pointer unused with TIMER_ABSTIME.
        let r = unsafe {
            libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut())
        };
        if r != libc::EINTR {
            break;
        }
    }
}

/// Sets this thread's timer slack to 1 ns (default 50 µs would add to every wake-up).
pub fn set_timer_slack_1ns() -> bool {
    // SAFETY: prctl with integer arguments.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) == 0 }
}

/// Opt-in SCHED_FIFO for the calling thread; Err says why the system refused.
pub fn set_fifo_priority(prio: i32) -> Result<(), String> {
    let p = libc::sched_param { sched_priority: prio };
    // SAFETY: plain syscall on the calling thread.
    let r = unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &p) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::from_raw_os_error(r).to_string())
    }
}

/// Default stack of the threads these nodes start (ours and RustDDS's): 512 KiB instead
/// of std's 2 MiB. It matters with `--lock-memory`, where mlockall makes every stack
/// resident: controller RSS 38 MB → 27 MB (8 threads). The threads recurse little (no
/// recursive data in the messages); the e2e tests run every path with it.
pub const THREAD_STACK: usize = 512 * 1024;

/// Sets RUST_MIN_STACK to [`THREAD_STACK`] unless the user set it. Must run before the
/// first thread is spawned: std reads the variable once.
pub fn set_default_thread_stack() {
    if std::env::var_os("RUST_MIN_STACK").is_none() {
        std::env::set_var("RUST_MIN_STACK", THREAD_STACK.to_string());
    }
}

/// Opt-in mlockall(MCL_CURRENT | MCL_FUTURE).
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: plain syscall.
    let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

/// A fixed-rate ticker against absolute deadlines.
///
/// `wait()` sleeps to the next deadline and returns the lateness (ns). If the loop
/// body overran so that one or more deadlines are already past, the ticker advances
/// to the first deadline still in the future (one step, not a burst) and counts the
/// skipped periods as overruns.
pub struct Ticker {
    period_ns: i64,
    next_ns: i64,
    pub overruns: u64,
}

impl Ticker {
    pub fn new(period_ns: i64, start_ns: i64) -> Ticker {
        Ticker { period_ns, next_ns: start_ns + period_ns, overruns: 0 }
    }
    pub fn period_ns(&self) -> i64 {
        self.period_ns
    }
    /// The deadline the next `wait` sleeps to.
    pub fn next_deadline(&self) -> i64 {
        self.next_ns
    }
    /// Moves the next deadline (and the grid after it) by `ns`: the phase lock's slow
    /// slew. Lateness and overruns stay measured against the moved deadlines.
    pub fn shift(&mut self, ns: i64) {
        self.next_ns += ns;
    }
    /// The deadline to sleep to when the loop is ready at `now`: the next one, or after
    /// an overrun the first one still in the future (every skipped period counted).
    /// Pure, so the skip rule is tested without timing the machine.
    fn skip_missed(&mut self, now: i64) -> i64 {
        if now > self.next_ns {
            let missed = (now - self.next_ns) / self.period_ns + 1;
            self.overruns += missed as u64;
            self.next_ns += missed * self.period_ns;
        }
        self.next_ns
    }
    /// Sleeps to the next deadline; returns `(deadline, lateness_ns)`.
    pub fn wait(&mut self) -> (i64, i64) {
        let deadline = self.skip_missed(now_ns());
        sleep_until(deadline);
        let late = now_ns() - deadline;
        self.next_ns += self.period_ns;
        (deadline, late)
    }
}

/// Phase lock of the fixed-rate deadlines to a periodic input stream (joint states):
/// like ros2_control's read → update → write, the tick should fall shortly after the
/// sample arrives instead of up to a period later.
///
/// The arrival phase θ = arrival mod period (on CLOCK_MONOTONIC, independent of the
/// deadlines, so moving them does not feed back into the estimate) is averaged as a
/// unit phasor (exponential moving average): its angle is the expected arrival phase,
/// its length R says how consistent the phase is. Locked while R is high (a stream at
/// the control rate, or an integer fraction of it; a stream at an unrelated rate spreads
/// θ and is not followed). While locked, each period the deadline is slewed toward
/// θ̂ + lead by at most `max_step` (a rate change of max_step/period: still absolute
/// deadlines at a fixed rate, never a burst). No samples → no correction: the ticker
/// free-runs on the last phase.
#[derive(Debug, Clone)]
pub struct PhaseLock {
    period_ns: i64,
    lead_ns: i64,
    max_step_ns: i64,
    alpha: f64,
    c: f64,
    s: f64,
    samples: u64,
    last_arrival_ns: i64,
    stale_after_ns: i64,
    locked: bool,
}

impl PhaseLock {
    /// R above this locks, below `UNLOCK_R` unlocks (hysteresis).
    pub const LOCK_R: f64 = 0.6;
    pub const UNLOCK_R: f64 = 0.4;
    /// Samples before the estimate is trusted.
    pub const MIN_SAMPLES: u64 = 20;

    /// `lead_ns`: wanted time from the expected arrival to the deadline;
    /// `max_step_ns`: largest deadline move per period.
    pub fn new(period_ns: i64, lead_ns: i64, max_step_ns: i64) -> PhaseLock {
        PhaseLock {
            period_ns,
            lead_ns,
            max_step_ns: max_step_ns.max(0),
            alpha: 0.02,
            c: 0.0,
            s: 0.0,
            samples: 0,
            last_arrival_ns: i64::MIN,
            stale_after_ns: 20 * period_ns,
            locked: false,
        }
    }
    fn angle(&self, t_ns: i64) -> f64 {
        (t_ns.rem_euclid(self.period_ns) as f64 / self.period_ns as f64) * std::f64::consts::TAU
    }
    /// One accepted sample's arrival time (monotonic ns).
    pub fn observe(&mut self, arrival_ns: i64) {
        let a = self.angle(arrival_ns);
        let k = if self.samples < Self::MIN_SAMPLES { 1.0 / (self.samples + 1) as f64 } else { self.alpha };
        self.c += k * (a.cos() - self.c);
        self.s += k * (a.sin() - self.s);
        self.samples += 1;
        self.last_arrival_ns = arrival_ns;
        let r = self.consistency();
        if self.samples >= Self::MIN_SAMPLES && r >= Self::LOCK_R {
            self.locked = true;
        } else if r < Self::UNLOCK_R {
            self.locked = false;
        }
    }
    /// R ∈ [0, 1]: 1 = every arrival at the same phase.
    pub fn consistency(&self) -> f64 {
        (self.c * self.c + self.s * self.s).sqrt()
    }
    /// Locked and the stream alive at `now`.
    pub fn active(&self, now_ns: i64) -> bool {
        self.locked && now_ns.saturating_sub(self.last_arrival_ns) <= self.stale_after_ns
    }
    /// Expected arrival phase in [0, period) ns.
    pub fn arrival_phase_ns(&self) -> i64 {
        let a = self.s.atan2(self.c).rem_euclid(std::f64::consts::TAU);
        ((a / std::f64::consts::TAU) * self.period_ns as f64) as i64 % self.period_ns
    }
    /// Signed distance (ns, in (-period/2, period/2]) from the wanted deadline phase
    /// (expected arrival + lead) to `deadline_ns`: > 0 = the deadline is late.
    pub fn error_ns(&self, deadline_ns: i64) -> i64 {
        let p = self.period_ns;
        let want = self.arrival_phase_ns() + self.lead_ns;
        let mut e = (deadline_ns - want).rem_euclid(p);
        if e > p / 2 {
            e -= p;
        }
        e
    }
    /// The move to apply to the next deadline (0 when not active), |move| ≤ max_step.
    pub fn correction(&self, next_deadline_ns: i64, now_ns: i64) -> i64 {
        if !self.active(now_ns) {
            return 0;
        }
        (-self.error_ns(next_deadline_ns)).clamp(-self.max_step_ns, self.max_step_ns)
    }
}

/// Lock-free histogram with 1 µs buckets up to `N` µs (+ overflow), written by the
/// control thread (one relaxed atomic add per sample), read and reset by the
/// diagnostics thread. Keeps a window (reset on `take_window`) and a total.
pub struct Hist {
    window: Box<[AtomicU32]>,
    total: Box<[AtomicU32]>,
    max_window: AtomicU64,
    max_total: AtomicU64,
}

/// Percentiles of a histogram, µs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Summary {
    pub count: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
    pub mean_us: f64,
}

impl Hist {
    pub const BUCKETS: usize = 20_000;
    pub fn new() -> Hist {
        let mk = || (0..=Self::BUCKETS).map(|_| AtomicU32::new(0)).collect::<Vec<_>>().into_boxed_slice();
        Hist { window: mk(), total: mk(), max_window: AtomicU64::new(0), max_total: AtomicU64::new(0) }
    }
    /// Records one sample (ns; negative values count as 0).
    #[inline]
    pub fn record(&self, ns: i64) {
        let ns = ns.max(0) as u64;
        let b = ((ns / 1000) as usize).min(Self::BUCKETS);
        self.window[b].fetch_add(1, Ordering::Relaxed);
        self.total[b].fetch_add(1, Ordering::Relaxed);
        self.max_window.fetch_max(ns, Ordering::Relaxed);
        self.max_total.fetch_max(ns, Ordering::Relaxed);
    }
    fn summarize(b: &[AtomicU32], max: u64, reset: bool) -> Summary {
        let counts: Vec<u64> = b
            .iter()
            .map(|c| if reset { c.swap(0, Ordering::Relaxed) } else { c.load(Ordering::Relaxed) } as u64)
            .collect();
        let n: u64 = counts.iter().sum();
        if n == 0 {
            return Summary::default();
        }
        let pct = |p: f64| -> f64 {
            let target = ((n as f64) * p).ceil().max(1.0) as u64;
            let mut acc = 0;
            for (i, c) in counts.iter().enumerate() {
                acc += c;
                if acc >= target {
                    return i as f64 + 0.5;
                }
            }
            Self::BUCKETS as f64
        };
        let mean = counts.iter().enumerate().map(|(i, c)| (i as f64 + 0.5) * *c as f64).sum::<f64>() / n as f64;
        Summary { count: n, p50_us: pct(0.5), p99_us: pct(0.99), max_us: max as f64 / 1000.0, mean_us: mean }
    }
    /// Summary of the samples since the last call, and resets the window.
    pub fn take_window(&self) -> Summary {
        let m = self.max_window.swap(0, Ordering::Relaxed);
        Self::summarize(&self.window, m, true)
    }
    /// Summary of every sample so far.
    pub fn total(&self) -> Summary {
        Self::summarize(&self.total, self.max_total.load(Ordering::Relaxed), false)
    }
}

impl Default for Hist {
    fn default() -> Self {
        Self::new()
    }
}

/// Resident set size and CPU time (user+system, s) of this process, from /proc.
pub fn rss_and_cpu() -> (f64, f64) {
    let rss_mb = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|x| x.parse::<f64>().ok()))
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(0.0);
    let cpu = std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit(')').next()?.to_string();
            let f: Vec<&str> = rest.split_whitespace().collect();
            let ut: f64 = f.get(11)?.parse().ok()?;
            let st: f64 = f.get(12)?.parse().ok()?;
            // SAFETY: sysconf is always safe.
            let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
            Some((ut + st) / hz)
        })
        .unwrap_or(0.0);
    (rss_mb, cpu)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticker_skips_instead_of_bursting() {
        // Deterministic: the skip rule on given times, not on the machine's scheduling.
        let mut t = Ticker::new(1_000_000, 0);
        assert_eq!(t.skip_missed(500_000), 1_000_000, "on time: the next deadline");
        assert_eq!(t.overruns, 0);
        t.next_ns += t.period_ns; // as after the sleep
        // ready 5.3 ms late: deadlines 2..=7 ms are past, sleep to 8 ms, six skipped
        assert_eq!(t.skip_missed(7_300_000), 8_000_000);
        assert_eq!(t.overruns, 6);
        t.next_ns += t.period_ns;
        // back on time: exactly one period later, no burst of catch-up deadlines
        assert_eq!(t.skip_missed(8_100_000), 9_000_000);
        assert_eq!(t.overruns, 6);
        // ready exactly at the deadline is not an overrun
        t.next_ns += t.period_ns;
        assert_eq!(t.skip_missed(10_000_000), 10_000_000);
        assert_eq!(t.overruns, 6);
    }

    #[test]
    fn ticker_wait_sleeps_to_future_deadlines() {
        // Only ordering facts that hold on any machine, however loaded.
        let mut t = Ticker::new(1_000_000, now_ns());
        let (d1, _) = t.wait();
        std::thread::sleep(std::time::Duration::from_millis(3));
        let before = now_ns();
        let (d2, late) = t.wait();
        assert!(d2 >= before, "slept to a past deadline");
        assert!(t.overruns >= 2, "overruns {}", t.overruns);
        assert_eq!((d2 - d1) % 1_000_000, 0, "deadlines stay on the period grid");
        assert!(late >= 0);
    }

    #[test]
    fn realtime_stamp_to_monotonic() {
        // received 300 µs ago on the realtime clock -> 300 µs before now on monotonic
        assert_eq!(monotonic_from_realtime(Some(10_000_000), 10_300_000, 5_000_000), 4_700_000);
        assert_eq!(monotonic_from_realtime(None, 10_300_000, 5_000_000), 5_000_000);
        // from the future (clock read order) or absurdly old (clock stepped): now
        assert_eq!(monotonic_from_realtime(Some(10_300_500), 10_300_000, 5_000_000), 5_000_000);
        assert_eq!(monotonic_from_realtime(Some(0), 10_000_000_000, 5_000_000), 5_000_000);
    }

    /// Drives a ticker + phase lock on given times: a stream arriving at phase
    /// `arr_phase` of the period with deterministic jitter. Returns the deadlines.
    fn run_lock(pl: &mut PhaseLock, t: &mut Ticker, periods: i64, arr_phase: i64, stream: bool) -> Vec<i64> {
        let p = t.period_ns();
        let mut ds = Vec::new();
        for k in 0..periods {
            let d = t.skip_missed(t.next_deadline() - 1);
            ds.push(d);
            t.next_ns += p; // as after the sleep
            if stream {
                pl.observe(k * p + arr_phase + ((k * 7919) % 41 - 20) * 1000); // ±20 µs jitter
            }
            let c = pl.correction(t.next_deadline(), d);
            t.shift(c);
        }
        ds
    }

    #[test]
    fn phase_lock_slews_to_arrival_plus_lead() {
        let p = 1_000_000;
        let mut t = Ticker::new(p, 0);
        let mut pl = PhaseLock::new(p, 100_000, 10_000);
        // arrivals at phase 600 µs; deadlines start at phase 0: 500 µs to slew
        let ds = run_lock(&mut pl, &mut t, 400, 600_000, true);
        assert!(pl.active(*ds.last().unwrap()));
        for w in ds.windows(2) {
            let step = w[1] - w[0];
            assert!((step - p).abs() <= 10_000, "period changed by more than the slew: {step}");
        }
        let ph = ds.last().unwrap().rem_euclid(p);
        assert!((ph - 700_000).abs() < 15_000, "deadline phase {ph}, want ≈ 700 µs");
        assert_eq!(t.overruns, 0);
    }

    #[test]
    fn phase_lock_free_runs_without_stream_and_ignores_unrelated_rates() {
        let p = 1_000_000;
        let mut t = Ticker::new(p, 0);
        let mut pl = PhaseLock::new(p, 100_000, 10_000);
        run_lock(&mut pl, &mut t, 300, 300_000, true);
        let ph = t.next_deadline().rem_euclid(p);
        // stream stops: the grid keeps its phase, exactly one period per tick
        let ds = run_lock(&mut pl, &mut t, 100, 0, false);
        assert!(ds.windows(2).all(|w| w[1] - w[0] == p));
        assert_eq!(t.next_deadline().rem_euclid(p), ph);
        // a stream at 1.37 × the period: phases spread, no lock
        let mut pl2 = PhaseLock::new(p, 100_000, 10_000);
        for k in 0..2000i64 {
            pl2.observe(k * 1_370_000);
        }
        assert!(!pl2.active(2000 * 1_370_000), "R = {}", pl2.consistency());
        // a stream at twice the period is followed (same phase mod the period)
        let mut pl3 = PhaseLock::new(p, 100_000, 10_000);
        for k in 0..200i64 {
            pl3.observe(k * 2_000_000 + 250_000);
        }
        assert!(pl3.active(199 * 2_000_000 + 250_000));
        assert!((pl3.arrival_phase_ns() - 250_000).abs() < 1_000);
    }

    #[test]
    fn hist_percentiles() {
        let h = Hist::new();
        for i in 0..100 {
            h.record(i * 1000);
        }
        let s = h.take_window();
        assert_eq!(s.count, 100);
        assert!((s.p50_us - 49.5).abs() < 1.0, "{s:?}");
        assert!((s.p99_us - 98.5).abs() < 1.0, "{s:?}");
        assert_eq!(h.take_window().count, 0);
        assert_eq!(h.total().count, 100);
    }
}

/// Parses a CPU list like `0,2-3` (Linux cpuset syntax) into CPU numbers.
pub fn parse_cpu_list(s: &str) -> Result<Vec<usize>, String> {
    let mut out = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let a: usize = a.parse().map_err(|_| format!("'{part}' is not a CPU number or range (e.g. 0,2-3)"))?;
        let b: usize = b.parse().map_err(|_| format!("'{part}' is not a CPU number or range (e.g. 0,2-3)"))?;
        if a > b || b >= 1024 {
            return Err(format!("'{part}': allowed CPUs are 0..1023, ranges low-high"));
        }
        out.extend(a..=b);
    }
    if out.is_empty() {
        return Err(format!("'{s}': empty CPU list"));
    }
    Ok(out)
}

/// Pins the calling thread to `cpus`; Err says why the system refused.
pub fn set_affinity(cpus: &[usize]) -> Result<(), String> {
    // SAFETY: cpu_set_t is plain data; sched_setaffinity on the calling thread.
    let r = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for &c in cpus {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if r == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error().to_string())
    }
}

#[cfg(test)]
mod cpu_list_tests {
    use super::parse_cpu_list;
    #[test]
    fn cpu_lists() {
        assert_eq!(parse_cpu_list("0,2-3").unwrap(), vec![0, 2, 3]);
        assert_eq!(parse_cpu_list("1").unwrap(), vec![1]);
        assert!(parse_cpu_list("3-1").is_err());
        assert!(parse_cpu_list("x").is_err());
        assert!(parse_cpu_list("").is_err());
    }
}
