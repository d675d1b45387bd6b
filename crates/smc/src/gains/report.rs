//! The structured report every check returns: conditions with value, requirement,
//! margin and verdict; printable.
use super::*;

/// Whether a condition decides certification.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConditionKind {
    /// Part of the sufficient conditions: all must hold for [`GainReport::certified`].
    Certificate,
    /// A rule of thumb or a rule from the paper that is reported but not required.
    Advisory,
}

/// One checked inequality `value > required` (or `≥` when not strict).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// The channel it concerns (`None` = global).
    pub channel: Option<usize>,
    /// Certificate or advisory.
    pub kind: ConditionKind,
    /// The inequality in words/symbols, e.g. `"WM > 4H/(3αd1 − d2)"`.
    pub text: &'static str,
    /// Where it comes from, e.g. `"eq. (4)"`.
    pub source: &'static str,
    /// Left-hand side (the gain or quantity being checked).
    pub value: f64,
    /// Right-hand side (the required value; +∞ when unattainable).
    pub required: f64,
    /// `>` (true) or `≥` (false).
    pub strict: bool,
    /// Whether it holds.
    pub holds: bool,
}

impl Condition {
    pub(crate) fn new(
        channel: Option<usize>,
        kind: ConditionKind,
        text: &'static str,
        source: &'static str,
        value: f64,
        required: f64,
        strict: bool,
    ) -> Self {
        let holds = if strict {
            value > required
        } else {
            value >= required
        };
        Condition {
            channel,
            kind,
            text,
            source,
            value,
            required,
            strict,
            holds,
        }
    }

    /// `value − required` (positive when it holds with room to spare).
    pub fn margin(&self) -> f64 {
        self.value - self.required
    }

    /// `(value − required)/|required|`, or `None` when required is 0 or not finite.
    pub fn relative_margin(&self) -> Option<f64> {
        if self.required.is_finite() && self.required != 0.0 {
            Some(self.margin() / self.required.abs())
        } else {
            None
        }
    }
}

/// The result of a gain check: each condition with its margin, plus notes.
#[derive(Debug, Clone, PartialEq)]
pub struct GainReport {
    /// What was checked.
    pub title: String,
    /// The conditions, in order.
    pub conditions: Vec<Condition>,
    /// Derived quantities and explanations (contraction factor, reaching time, …).
    pub notes: Vec<String>,
}

impl GainReport {
    pub(crate) fn new(title: impl Into<String>) -> Self {
        GainReport {
            title: title.into(),
            conditions: Vec::new(),
            notes: Vec::new(),
        }
    }

    pub(crate) fn push(&mut self, c: Condition) {
        self.conditions.push(c);
    }

    /// True when there is at least one certificate condition and all of them hold: the
    /// gains are **certified** for the declared bounds. False: merely tuned.
    pub fn certified(&self) -> bool {
        let mut any = false;
        for c in &self.conditions {
            if c.kind == ConditionKind::Certificate {
                any = true;
                if !c.holds {
                    return false;
                }
            }
        }
        any
    }

    /// True when all certificate conditions of channel `i` and all global ones hold.
    pub fn channel_certified(&self, i: usize) -> bool {
        let mut any = false;
        for c in &self.conditions {
            if c.kind == ConditionKind::Certificate && (c.channel.is_none() || c.channel == Some(i))
            {
                any = true;
                if !c.holds {
                    return false;
                }
            }
        }
        any
    }

    /// Bit i set when [`channel_certified`](Self::channel_certified)`(i)`, for i < n ≤ 32.
    pub fn certified_mask(&self, n: usize) -> u32 {
        (0..n.min(32)).fold(0, |m, i| {
            if self.channel_certified(i) {
                m | (1 << i)
            } else {
                m
            }
        })
    }

    /// The certificate conditions that do not hold.
    pub fn violations(&self) -> impl Iterator<Item = &Condition> {
        self.conditions
            .iter()
            .filter(|c| c.kind == ConditionKind::Certificate && !c.holds)
    }

    /// Appends another report's conditions and notes (e.g. position and force loops).
    pub fn merge(&mut self, other: GainReport) {
        self.conditions.extend(other.conditions);
        self.notes.extend(other.notes);
    }
}

pub(super) fn fmt_num(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "+inf" } else { "-inf" }.into()
    } else if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-3) {
        format!("{x:.4e}")
    } else {
        format!("{x:.4}")
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let status = match (self.holds, self.kind) {
            (true, _) => "ok       ",
            (false, ConditionKind::Certificate) => "VIOLATED ",
            (false, ConditionKind::Advisory) => "advisory!",
        };
        let ch = match self.channel {
            Some(i) => format!("ch{i}"),
            None => "all".into(),
        };
        let rel = match self.relative_margin() {
            Some(r) => format!(", {:+.1}%", 100.0 * r),
            None => String::new(),
        };
        write!(
            f,
            "[{status}] {ch:<3} {:<10} {:<34} value {} {} required {} (margin {}{rel})",
            self.source,
            self.text,
            fmt_num(self.value),
            if self.strict { ">" } else { ">=" },
            fmt_num(self.required),
            fmt_num(self.margin()),
        )
    }
}

impl fmt::Display for GainReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let nv = self.violations().count();
        let nc = self
            .conditions
            .iter()
            .filter(|c| c.kind == ConditionKind::Certificate)
            .count();
        if self.certified() {
            writeln!(
                f,
                "{}: CERTIFIED (all {nc} sufficient conditions hold for the declared bounds)",
                self.title
            )?;
        } else {
            writeln!(
                f,
                "{}: NOT CERTIFIED ({nv} of {nc} sufficient conditions violated; the gains are merely tuned)",
                self.title
            )?;
        }
        for c in &self.conditions {
            writeln!(f, "  {c}")?;
        }
        for n in &self.notes {
            writeln!(f, "  note: {n}")?;
        }
        Ok(())
    }
}
