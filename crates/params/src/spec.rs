//! The row of a parameter table and its rules.
use std::fmt;

/// Declared type of a parameter (the ROS 2 parameter types the nodes use).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Bool,
    Int,
    Double,
    Str,
    DoubleArray,
    StrArray,
}

impl Kind {
    /// The ROS 2 name of the type (`ros2 param describe`).
    pub fn ros_name(self) -> &'static str {
        match self {
            Kind::Bool => "bool",
            Kind::Int => "int",
            Kind::Double => "double",
            Kind::Str => "string",
            Kind::DoubleArray => "double_array",
            Kind::StrArray => "string_array",
        }
    }
}

/// A numeric interval; each end open or closed (generate_parameter_library's `gt`,
/// `gt_eq`, `lt`, `lt_eq`; for arrays `element_bounds`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
    pub lo_open: bool,
    pub hi_open: bool,
}

impl Interval {
    /// Is `x` inside (NaN never is)?
    pub fn contains(&self, x: f64) -> bool {
        x.is_finite() && (if self.lo_open { x > self.lo } else { x >= self.lo }) && (if self.hi_open { x < self.hi } else { x <= self.hi })
    }
    /// Both ends closed: what ROS's `floating_point_range` / `integer_range` can express.
    pub fn is_closed(&self) -> bool {
        !self.lo_open && !self.hi_open
    }
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}, {}{}", if self.lo_open { "(" } else { "[" }, self.lo, self.hi, if self.hi_open { ")" } else { "]" })
    }
}

/// Validation rule of a parameter's value (for arrays: of every element).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Check {
    /// Anything of the right type (numbers must still be finite).
    Any,
    /// Inside the interval.
    In(Interval),
    /// One of the listed strings (a [`crate::named_enum!`]'s `NAMES`).
    OneOf(&'static [&'static str]),
    /// One of the listed numbers (e.g. a sign: −1 or +1).
    Numbers(&'static [f64]),
    /// A non-empty string.
    NonEmpty,
}

impl Check {
    /// `[lo, hi]`
    pub const fn closed(lo: f64, hi: f64) -> Check {
        Check::In(Interval { lo, hi, lo_open: false, hi_open: false })
    }
    /// `(lo, hi]`
    pub const fn open_closed(lo: f64, hi: f64) -> Check {
        Check::In(Interval { lo, hi, lo_open: true, hi_open: false })
    }
    /// `[lo, hi)`
    pub const fn closed_open(lo: f64, hi: f64) -> Check {
        Check::In(Interval { lo, hi, lo_open: false, hi_open: true })
    }
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Check::Any => write!(f, "any"),
            Check::In(i) => write!(f, "{i}"),
            Check::OneOf(v) => write!(f, "one of {}", v.join(" | ")),
            Check::Numbers(v) => write!(f, "one of {}", v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(" | ")),
            Check::NonEmpty => write!(f, "non-empty"),
        }
    }
}

/// Element count of an array parameter (generate_parameter_library's `fixed_size`),
/// checked once the number of joints n is known ([`crate::Values::check_lengths`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Len {
    /// Any length (scalars, or arrays without a rule).
    Any,
    /// Exactly this many elements.
    Exactly(usize),
    /// Exactly this many, or empty (= "not given").
    ExactlyOrEmpty(usize),
    /// One per joint (n).
    Joints,
    /// One per joint, or empty.
    JointsOrEmpty,
    /// One per position-loop joint q1 (n − 1: every joint but q2).
    Q1,
    /// One per q1 joint, or empty.
    Q1OrEmpty,
}

impl Len {
    /// Does `len` elements meet the rule for an arm of `n` joints?
    pub fn allows(self, len: usize, n: usize) -> bool {
        let n1 = n.saturating_sub(1);
        match self {
            Len::Any => true,
            Len::Exactly(k) => len == k,
            Len::ExactlyOrEmpty(k) => len == k || len == 0,
            Len::Joints => len == n,
            Len::JointsOrEmpty => len == n || len == 0,
            Len::Q1 => len == n1,
            Len::Q1OrEmpty => len == n1 || len == 0,
        }
    }

    /// The rule in words for an arm of `n` joints (None: no rule).
    pub fn describe(self, n: Option<usize>) -> Option<String> {
        let n1 = n.map(|n| n.saturating_sub(1));
        let k = |x: Option<usize>, what: &str| match x {
            Some(v) => format!("{v} ({what})"),
            None => what.to_string(),
        };
        Some(match self {
            Len::Any => return None,
            Len::Exactly(c) => format!("{c} elements"),
            Len::ExactlyOrEmpty(c) => format!("{c} elements or empty"),
            Len::Joints => format!("{} elements", k(n, "one per joint")),
            Len::JointsOrEmpty => format!("{} elements or empty", k(n, "one per joint")),
            Len::Q1 => format!("{} elements", k(n1, "one per q1 joint")),
            Len::Q1OrEmpty => format!("{} elements or empty", k(n1, "one per q1 joint")),
        })
    }
}

/// One row of a parameter table: everything there is to know about one parameter.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    /// ROS name; dots nest (`limits.force_max` is `limits: {force_max: ..}` in YAML).
    pub name: &'static str,
    pub kind: Kind,
    /// Default as a YAML literal, parsed and validated like user input.
    pub default: &'static str,
    pub check: Check,
    pub len: Len,
    /// SI unit of the value (empty: none).
    pub unit: &'static str,
    /// May change at run time (`ros2 param set`); else read-only after start.
    pub live: bool,
    pub doc: &'static str,
}
