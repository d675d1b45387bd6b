//! Lock-free hand-over of the newest value between two threads (a triple buffer), for
//! everything the SCHED_FIFO control thread shares: it never takes a lock a normally
//! scheduled thread could hold (no priority inversion), never waits, never allocates.
//!
//! One writer and one reader ([`channel`] gives the two ends; neither is `Clone`). Three
//! slots: the writer owns one, the reader owns one, the third is the shared one. A write
//! fills the writer's slot and swaps it with the shared one (marking it new); a read of
//! something new swaps the reader's slot with the shared one. Each slot is touched by
//! one side at a time, so there are no data races; the swaps are `AcqRel`.
use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

const NEW: usize = 4;

struct Shared<T> {
    slots: [UnsafeCell<T>; 3],
    /// Index of the shared slot (bits 0–1) and NEW (bit 2): written since the last read.
    state: AtomicUsize,
}

// SAFETY: a slot is accessed only by the side whose index it is (module docs); T: Send
// moves between the threads.
unsafe impl<T: Send> Sync for Shared<T> {}
unsafe impl<T: Send> Send for Shared<T> {}

/// The writing end.
pub struct Writer<T: Copy> {
    shared: Arc<Shared<T>>,
    mine: usize,
}

/// The reading end; keeps the value it read last.
pub struct Reader<T: Copy> {
    shared: Arc<Shared<T>>,
    mine: usize,
}

/// A hand-over starting with `init` (read as "nothing new" until the first write).
pub fn channel<T: Copy + Send>(init: T) -> (Writer<T>, Reader<T>) {
    let shared = Arc::new(Shared { slots: [UnsafeCell::new(init), UnsafeCell::new(init), UnsafeCell::new(init)], state: AtomicUsize::new(2) });
    (Writer { shared: shared.clone(), mine: 0 }, Reader { shared, mine: 1 })
}

impl<T: Copy> Writer<T> {
    /// Hands `v` over (replacing a value not read yet). Wait-free.
    pub fn write(&mut self, v: T) {
        // SAFETY: `mine` is the writer's slot: the reader and the shared index are others.
        unsafe { *self.shared.slots[self.mine].get() = v };
        let old = self.shared.state.swap(self.mine | NEW, Ordering::AcqRel);
        self.mine = old & 3;
    }
}

impl<T: Copy> Reader<T> {
    /// The newest value if one was written since the last read (one atomic load when
    /// not). Wait-free.
    #[inline]
    pub fn newer(&mut self) -> Option<T> {
        if self.shared.state.load(Ordering::Acquire) & NEW == 0 {
            return None;
        }
        let old = self.shared.state.swap(self.mine, Ordering::AcqRel);
        self.mine = old & 3;
        // SAFETY: `mine` is now the reader's slot (it held the shared index).
        Some(unsafe { *self.shared.slots[self.mine].get() })
    }

    /// The newest value written (or the last one read, or `init`).
    pub fn latest(&mut self) -> T {
        match self.newer() {
            Some(v) => v,
            // SAFETY: the reader's own slot.
            None => unsafe { *self.shared.slots[self.mine].get() },
        }
    }

    /// Waits (polling every `poll`) until something new is written, at most `timeout`.
    pub fn wait_newer(&mut self, timeout: std::time::Duration, poll: std::time::Duration) -> Option<T> {
        let end = std::time::Instant::now() + timeout;
        loop {
            if let Some(v) = self.newer() {
                return Some(v);
            }
            if std::time::Instant::now() >= end {
                return None;
            }
            std::thread::sleep(poll);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newest_value_once() {
        let (mut w, mut r) = channel(0u64);
        assert_eq!(r.newer(), None);
        assert_eq!(r.latest(), 0);
        w.write(1);
        w.write(2);
        assert_eq!(r.newer(), Some(2), "the newest, older ones replaced");
        assert_eq!(r.newer(), None);
        assert_eq!(r.latest(), 2);
        w.write(3);
        assert_eq!(r.latest(), 3);
    }

    /// Two threads hammering: the reader only ever sees whole values written, in order.
    #[test]
    fn no_torn_or_old_values_across_threads() {
        let (mut w, mut r) = channel([0u64; 16]);
        let h = std::thread::spawn(move || {
            for k in 1..=200_000u64 {
                w.write([k; 16]);
            }
        });
        let mut last = 0;
        while last < 200_000 {
            if let Some(v) = r.newer() {
                assert!(v.iter().all(|x| *x == v[0]), "torn value {v:?}");
                assert!(v[0] > last, "went back: {} after {last}", v[0]);
                last = v[0];
            }
        }
        h.join().unwrap();
    }
}
