//! Issue 11, the vendored rustdds bounds patch (vendor/rustdds/HYBRID_SMC_PATCH.md): a
//! reliable KEEP_LAST writer is never blocked by a reader that died without
//! unregistering. A reliable reader in a child process is SIGKILLed after it matched;
//! the writer then writes at 1 kHz for 1.5 s with a send window of 100 samples
//! (RESOURCE_LIMITS max_samples 100; the node's writers have the default 8192, the same
//! stall 8.2 s later). A second, live reliable reader must keep getting the stream.
//!
//! Run twice: with `RUSTDDS_KEEP_LAST_REPLACE=0` (upstream) the finding must reproduce
//! (the window fills, every later write blocks for its max_blocking_time and fails, the
//! live reader gets nothing more); with the patch on, no write fails and the live reader
//! gets ≥ 95 % of the samples.
//!
//! It opens DDS participants, so it re-runs itself inside ../shared/tools/netns-run
//! (or $NETNS_RUN) unless it already is inside one.

use std::{
    io::{BufRead, BufReader},
    process::{Command, Stdio},
    sync::{
        atomic::{AtomicBool, Ordering},
        Arc,
    },
    time::{Duration, Instant},
};

use rustdds::{
    policy::{Durability, History, Reliability, ResourceLimits},
    DomainParticipant, QosPolicies, QosPolicyBuilder, TopicKind,
};
use serde::{Deserialize, Serialize};

const TEST: &str = "a_dead_reliable_reader_does_not_block_a_keep_last_writer";
const TOPIC: &str = "keep_last_replace_test";
const WINDOW: i32 = 100;
const N: u32 = 1500;

#[derive(Debug, Serialize, Deserialize)]
struct Sample {
    n: u32,
    pad: Vec<u8>,
}

fn qos() -> QosPolicies {
    QosPolicyBuilder::new()
        .reliability(Reliability::Reliable { max_blocking_time: rustdds::Duration::from_millis(1) })
        .history(History::KeepLast { depth: 10 })
        .resource_limits(ResourceLimits { max_samples: WINDOW, max_instances: 1, max_samples_per_instance: WINDOW })
        .durability(Durability::Volatile)
        .build()
}

#[test]
fn a_dead_reliable_reader_does_not_block_a_keep_last_writer() {
    if std::env::var("NETNS_RUN_INSIDE").as_deref() == Ok("1") {
        match std::env::var("HSMC_KLR_ROLE").as_deref() {
            Ok("reader") => reader_forever(),
            Ok("writer") => exercise(),
            // run directly inside a netns (e.g. tests/run-all.sh): the patched mode only
            _ => exercise(),
        }
        return;
    }
    let netns = std::env::var("NETNS_RUN")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/tools/netns-run").to_string());
    assert!(std::path::Path::new(&netns).exists(), "no netns-run at {netns} (set NETNS_RUN)");
    let exe = std::env::current_exe().unwrap();
    // (replace switch, our participant lease): upstream; the patch; upstream writer with
    // the short lease (the dead reader's participant is dropped within ~2 s)
    for (mode, lease) in [("0", "0"), ("1", "1500"), ("0", "1500")] {
        let out = Command::new("timeout")
            .args(["120", &netns])
            .arg(&exe)
            .args([TEST, "--exact", "--nocapture", "--test-threads=1"])
            .env("RUSTDDS_KEEP_LAST_REPLACE", mode)
            .env("RUSTDDS_PARTICIPANT_LEASE_MS", lease)
            .env("HSMC_KLR_ROLE", "writer")
            .output()
            .expect("run the test under netns-run");
        let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        println!("--- RUSTDDS_KEEP_LAST_REPLACE={mode} RUSTDDS_PARTICIPANT_LEASE_MS={lease}\n{text}");
        assert!(out.status.success(), "RUSTDDS_KEEP_LAST_REPLACE={mode} RUSTDDS_PARTICIPANT_LEASE_MS={lease}: child failed: {text}");
        assert!(text.contains("1 passed"), "RUSTDDS_KEEP_LAST_REPLACE={mode}: the child ran no test: {text}");
    }
}

/// The reader that will die: matches, says so on its first sample, then never
/// acknowledges anything again (killed).
fn reader_forever() {
    let dp = DomainParticipant::new(0).expect("reader participant");
    let t = dp.create_topic(TOPIC.into(), "Sample".into(), &qos(), TopicKind::NoKey).unwrap();
    let mut r = dp.create_subscriber(&qos()).unwrap().create_datareader_no_key_cdr::<Sample>(&t, None).unwrap();
    let mut said = false;
    loop {
        while let Ok(Some(_)) = r.take_next_sample() {
            if !said {
                println!("DEAD_READER_GOT_ONE");
                said = true;
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn exercise() {
    let patched = std::env::var("RUSTDDS_KEEP_LAST_REPLACE").map(|v| v != "0" && v != "off").unwrap_or(true);
    let short_lease = std::env::var("RUSTDDS_PARTICIPANT_LEASE_MS").map(|v| v != "0" && v != "off").unwrap_or(true);
    // the lease run writes 3 s: the dead participant must be dropped within it
    let n_writes = if !patched && short_lease { 2 * N } else { N };
    let dpw = DomainParticipant::new(0).expect("writer participant");
    let dpr = DomainParticipant::new(0).expect("live reader participant");
    let tw = dpw.create_topic(TOPIC.into(), "Sample".into(), &qos(), TopicKind::NoKey).unwrap();
    let tr = dpr.create_topic(TOPIC.into(), "Sample".into(), &qos(), TopicKind::NoKey).unwrap();
    let writer = dpw.create_publisher(&qos()).unwrap().create_datawriter_no_key_cdr::<Sample>(&tw, None).unwrap();
    let mut live = dpr.create_subscriber(&qos()).unwrap().create_datareader_no_key_cdr::<Sample>(&tr, None).unwrap();

    struct KillOnDrop(std::process::Child);
    impl Drop for KillOnDrop {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([TEST, "--exact", "--nocapture", "--test-threads=1"])
        .env("HSMC_KLR_ROLE", "reader")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn the reader that will die");
    let stdout = child.stdout.take().unwrap();
    let mut child = KillOnDrop(child);
    let dead_matched = Arc::new(AtomicBool::new(false));
    {
        let out = stdout;
        let flag = dead_matched.clone();
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                if l.contains("DEAD_READER_GOT_ONE") {
                    flag.store(true, Ordering::SeqCst);
                }
            }
        });
    }
    let mut got = 0u32;
    let mut drain = |got: &mut u32| {
        while let Ok(Some(_)) = live.take_next_sample() {
            *got += 1;
        }
    };
    // warm up: both readers matched and receiving
    let t0 = Instant::now();
    let mut n = 0u32;
    while !(dead_matched.load(Ordering::SeqCst) && got >= 5) {
        assert!(t0.elapsed() < Duration::from_secs(30), "readers not matched within 30 s (live got {got})");
        let _ = writer.write(Sample { n, pad: vec![1; 64] }, None);
        n += 1;
        std::thread::sleep(Duration::from_millis(5));
        drain(&mut got);
    }
    std::thread::sleep(Duration::from_millis(100));
    drain(&mut got);
    child.0.kill().expect("SIGKILL the reader");
    let _ = child.0.wait();

    // 1 kHz against absolute deadlines for N periods
    let replaced0 = rustdds::bounds_stats().keep_last_replaced_unacked;
    let got0 = got;
    let (mut failed, mut slow, mut max_write) = (0u32, 0u32, Duration::ZERO);
    let mut last_fail: Option<Duration> = None;
    let mut got_at_end_of_stall = None;
    let start = Instant::now();
    for k in 0..n_writes {
        let deadline = start + Duration::from_millis(u64::from(k));
        if let Some(d) = deadline.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
        let w0 = Instant::now();
        let ok = writer.write(Sample { n, pad: vec![1; 64] }, None).is_ok();
        let dt = w0.elapsed();
        n += 1;
        max_write = max_write.max(dt);
        if dt > Duration::from_micros(900) {
            slow += 1;
        }
        if !ok {
            failed += 1;
            last_fail = Some(start.elapsed());
            got_at_end_of_stall = Some(got);
        }
        drain(&mut got);
    }
    let t1 = Instant::now();
    while t1.elapsed() < Duration::from_millis(300) {
        drain(&mut got);
        std::thread::sleep(Duration::from_millis(1));
    }
    let delivered = got - got0;
    let replaced = rustdds::bounds_stats().keep_last_replaced_unacked - replaced0;
    let writes_after_stall = got - got_at_end_of_stall.unwrap_or(got);
    println!(
        "keep_last_replace: patch on={patched}, short lease={short_lease}: last failed write {:.2} s after the kill, \
         live reader got {writes_after_stall} after it",
        last_fail.map_or(0.0, |d| d.as_secs_f64())
    );
    println!(
        "keep_last_replace: patch on={patched}: {n_writes} writes at 1 kHz after SIGKILL of a reliable reader (window {WINDOW}): \
         {failed} failed, {slow} blocked > 0.9 ms (max {:.2} ms); live reader got {delivered} ({:.1} %); \
         {replaced} unacknowledged samples replaced",
        max_write.as_secs_f64() * 1e3,
        100.0 * f64::from(delivered) / f64::from(n_writes)
    );
    if patched {
        assert_eq!(failed, 0, "a write failed with the patch on");
        assert!(delivered >= n_writes * 95 / 100, "the live reader got only {delivered} of {n_writes}");
        assert!(replaced > 0, "the dead reader's unacknowledged samples must have been replaced");
    } else if short_lease {
        // upstream writer, our 1.5 s lease announced by the dead reader: the stall ends
        // when its participant is dropped (lease + the 250 ms lease check)
        let lf = last_fail.expect("the window must have filled before the lease expired").as_secs_f64();
        assert!(lf <= 2.3, "the dead reader was dropped only {lf:.2} s after the kill (lease 1.5 s)");
        assert!(writes_after_stall >= 500, "the stream did not resume after the lease ({writes_after_stall} delivered)");
    } else {
        // the finding of issue 11 reproduced on upstream behaviour
        assert!(failed >= n_writes / 2, "upstream behaviour: expected the stall (writes failing), got {failed} failures of {n_writes}");
        assert!(delivered < n_writes / 2, "upstream behaviour: expected the live reader starved, it got {delivered}");
    }
}
