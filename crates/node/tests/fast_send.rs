//! The vendored rustdds patch (vendor/rustdds/HYBRID_SMC_PATCH.md): a DataWriter sends
//! a fresh sample from the writing thread when it can, and a reliable reader still gets
//! every sample once, in order, also when fragmented samples (which stay on the event
//! loop) are interleaved; a best-effort reader gets them in order and loses none of the
//! fragmented ones (it does when the fast send overtakes them: checked by removing the
//! ordering guard in WriterSendBuffer::try_claim_fast). Run once with the patch switched off (RUSTDDS_FAST_SEND=0: no
//! sample may take the fast path) and once on (nearly all must).
//!
//! It opens DDS participants, so it re-runs itself inside ../shared/tools/netns-run
//! (or $NETNS_RUN) unless it already is inside one.

use std::{
    process::Command,
    time::{Duration, Instant},
};

use rustdds::{
    policy::{Durability, History, Reliability},
    DomainParticipant, QosPolicyBuilder, TopicKind,
};
use serde::{Deserialize, Serialize};

const TEST: &str = "fast_send_is_taken_and_readers_get_samples_in_order";
const N: u32 = 3000;
// Every BIG_EVERY-th sample is larger than one datagram (fragmented: event loop path),
// and the writes right after it find the event loop still sending it (no fast path
// until it is done, or they would overtake it).
const BIG_EVERY: u32 = 300;

#[derive(Debug, Serialize, Deserialize)]
struct Sample {
    n: u32,
    pad: Vec<u8>,
}

#[test]
fn fast_send_is_taken_and_readers_get_samples_in_order() {
    if std::env::var("NETNS_RUN_INSIDE").as_deref() == Ok("1") {
        if std::env::var("HSMC_FAST_SEND_CHILD").is_ok() || std::env::var("RUSTDDS_FAST_SEND").is_err() {
            exercise();
        }
        return;
    }
    let netns = std::env::var("NETNS_RUN")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/tools/netns-run").to_string());
    assert!(std::path::Path::new(&netns).exists(), "no netns-run at {netns} (set NETNS_RUN)");
    let exe = std::env::current_exe().unwrap();
    for mode in ["0", "1"] {
        let out = Command::new("timeout")
            .args(["120", &netns])
            .arg(&exe)
            .args([TEST, "--exact", "--nocapture", "--test-threads=1"])
            .env("RUSTDDS_FAST_SEND", mode)
            .env("HSMC_FAST_SEND_CHILD", "1")
            .output()
            .expect("run the test under netns-run");
        let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        println!("--- RUSTDDS_FAST_SEND={mode}\n{text}");
        assert!(out.status.success(), "RUSTDDS_FAST_SEND={mode}: child failed: {text}");
        assert!(text.contains("1 passed"), "RUSTDDS_FAST_SEND={mode}: the child ran no test: {text}");
    }
}

fn exercise() {
    let fast_on = std::env::var("RUSTDDS_FAST_SEND").as_deref() != Ok("0");
    exercise_topic(fast_on, true);
    exercise_topic(fast_on, false);
}

// Reliable: every sample exactly once, in order. Best effort: nothing may be
// reordered or duplicated, and no fragmented sample lost (on a paced loopback
// nothing is), so a fast send that overtook the event loop's fragmented sample,
// making the reader drop or misplace it, fails this.
fn exercise_topic(fast_on: bool, reliable: bool) {
    let kind = if reliable { "reliable" } else { "best effort" };
    let reliability = if reliable {
        Reliability::Reliable { max_blocking_time: rustdds::Duration::from_millis(2000) }
    } else {
        Reliability::BestEffort
    };
    let qos = QosPolicyBuilder::new()
        .reliability(reliability)
        .history(History::KeepAll)
        .durability(Durability::Volatile)
        .build();
    let topic = format!("fast_send_test_{reliable}");
    let dpw = DomainParticipant::new(0).expect("writer participant");
    let dpr = DomainParticipant::new(0).expect("reader participant");
    let tw = dpw.create_topic(topic.clone(), "Sample".into(), &qos, TopicKind::NoKey).unwrap();
    let tr = dpr.create_topic(topic, "Sample".into(), &qos, TopicKind::NoKey).unwrap();
    let writer = dpw.create_publisher(&qos).unwrap().create_datawriter_no_key_cdr::<Sample>(&tw, None).unwrap();
    let mut reader = dpr.create_subscriber(&qos).unwrap().create_datareader_no_key_cdr::<Sample>(&tr, None).unwrap();

    let mut next = 0u32; // next n to write
    // Next n the reader must deliver (reliable), or the lowest it may deliver (best
    // effort). Samples written before the match are not delivered (volatile): the
    // first one received sets the start.
    let mut expected: Option<u32> = None;
    let mut got = 0u32;
    let mut big_got = 0u32;
    let mut drain = |expected: &mut Option<u32>, got: &mut u32, big_got: &mut u32| {
        while let Some(s) = reader.take_next_sample().expect("take") {
            let n = s.into_value().n;
            let e = expected.unwrap_or(n);
            if reliable {
                assert_eq!(n, e, "{kind}: reader got sample {n}, expected {e} (lost, duplicated or reordered)");
            } else {
                assert!(n >= e, "{kind}: reader got sample {n} after {} (duplicated or reordered)", e - 1);
            }
            *expected = Some(n + 1);
            *got += 1;
            if n % BIG_EVERY == 5 {
                *big_got += 1;
            }
        }
    };
    let write = |n: u32| {
        let pad = if n % BIG_EVERY == 5 { vec![7u8; 100_000] } else { vec![1u8; 64] };
        writer.write(Sample { n, pad }, None).map_err(|e| format!("{e:?}")).expect("write");
    };

    // Warm up until matched and (fast mode) the writer's route is resolved: a write then
    // goes out from this thread.
    let t0 = Instant::now();
    let f_start = rustdds::fast_send_stats().0;
    loop {
        let (f, _) = rustdds::fast_send_stats();
        if got >= 5 && (!fast_on || f > f_start) {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "{kind}: no match / no fast route within 30 s (delivered up to {expected:?})");
        write(next);
        next += 1;
        std::thread::sleep(Duration::from_millis(20));
        drain(&mut expected, &mut got, &mut big_got);
    }

    let (f0, s0) = rustdds::fast_send_stats();
    let (first, got0, big0) = (next, got, big_got);
    for _ in 0..N {
        write(next);
        next += 1;
        // Paced and drained as we go: the reader's cache keeps only the newest few
        // dozen untaken samples, and a sample lost to a full receive buffer is
        // delivered after the ones that overtook it once repaired. Order is what this
        // checks (repair under loss: tests/e2e/fault_loss.sh). Taking after every
        // write also lets a sample that overtook a fragmented one be seen out of
        // order (the reader sorts only what is in its cache).
        drain(&mut expected, &mut got, &mut big_got);
        if next % 10 == 0 {
            std::thread::sleep(Duration::from_micros(500));
        }
    }
    let (f1, s1) = rustdds::fast_send_stats();
    let t1 = Instant::now();
    while expected < Some(next) && t1.elapsed() < Duration::from_secs(if reliable { 30 } else { 2 }) {
        drain(&mut expected, &mut got, &mut big_got);
        std::thread::sleep(Duration::from_millis(1));
    }
    let (fast, slow) = (f1 - f0, s1 - s0);
    let big = N / BIG_EVERY;
    println!(
        "fast_send: {kind}, fast send on={fast_on}: {N} writes from {first}: {fast} from the writing thread, {slow} via the event loop; \
         delivered {} of them, {} of {big} fragmented",
        got - got0,
        big_got - big0
    );
    if reliable {
        assert_eq!(expected, Some(next), "{kind}: the reader did not get every sample within 30 s");
    } else {
        assert!(big_got - big0 >= big, "{kind}: a fragmented sample was lost ({} of {big})", big_got - big0);
        assert!(got - got0 >= N * 9 / 10, "{kind}: only {} of {N} delivered", got - got0);
    }
    if fast_on {
        assert!(slow >= u64::from(big), "{kind}: fragmented samples must take the event loop ({slow} < {big})");
        assert!(fast >= u64::from(N) * 9 / 10, "{kind}: fast path taken for only {fast} of {N} writes");
    } else {
        assert_eq!(fast, 0, "{kind}: RUSTDDS_FAST_SEND=0 must keep every write on the event loop");
    }
}
