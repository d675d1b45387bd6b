//! Preallocated ring buffer of past plant samples, for the measurement delay.

/// Fixed-capacity history of `(t, record)` samples, each record `width` floats.
/// `push` overwrites the oldest sample once full; nothing allocates after `new`.
#[derive(Clone, Debug)]
pub struct DelayLine {
    width: usize,
    cap: usize,
    head: usize, // index of the next write
    len: usize,
    t: Vec<f64>,
    data: Vec<f64>,
}

impl DelayLine {
    pub fn new(width: usize, capacity: usize) -> Self {
        let cap = capacity.max(1);
        DelayLine { width, cap, head: 0, len: 0, t: vec![0.0; cap], data: vec![0.0; cap * width] }
    }

    pub fn capacity(&self) -> usize {
        self.cap
    }
    pub fn len(&self) -> usize {
        self.len
    }
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    /// Append a sample (copied from `rec`, which must have `width` elements).
    pub fn push(&mut self, t: f64, rec: &[f64]) {
        let w = self.width;
        self.t[self.head] = t;
        self.data[self.head * w..(self.head + 1) * w].copy_from_slice(&rec[..w]);
        self.head = (self.head + 1) % self.cap;
        self.len = (self.len + 1).min(self.cap);
    }

    /// Newest sample with stamp `≤ t_query + eps`; if every stored sample is newer,
    /// the oldest one (the history does not reach back far enough yet).
    /// Returns `(stamp, record)`, or `None` when empty.
    pub fn at_or_before(&self, t_query: f64, eps: f64) -> Option<(f64, &[f64])> {
        if self.len == 0 {
            return None;
        }
        let w = self.width;
        let mut idx_oldest = 0;
        for k in 0..self.len {
            // k = 0 newest
            let idx = (self.head + self.cap - 1 - k) % self.cap;
            idx_oldest = idx;
            if self.t[idx] <= t_query + eps {
                return Some((self.t[idx], &self.data[idx * w..(idx + 1) * w]));
            }
        }
        Some((self.t[idx_oldest], &self.data[idx_oldest * w..(idx_oldest + 1) * w]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delayed_lookup() {
        let mut d = DelayLine::new(2, 4);
        assert!(d.at_or_before(0.0, 0.0).is_none());
        for k in 0..10 {
            d.push(k as f64, &[k as f64, -(k as f64)]);
        }
        assert_eq!(d.len(), 4); // holds 6,7,8,9
        assert_eq!(d.at_or_before(9.0, 1e-9).unwrap().0, 9.0);
        assert_eq!(d.at_or_before(8.5, 1e-9).unwrap(), (8.0, &[8.0, -8.0][..]));
        assert_eq!(d.at_or_before(7.0 - 1e-12, 1e-9).unwrap().0, 7.0);
        // older than history: the oldest
        assert_eq!(d.at_or_before(2.0, 1e-9).unwrap().0, 6.0);
        d.clear();
        assert!(d.is_empty());
    }
}
