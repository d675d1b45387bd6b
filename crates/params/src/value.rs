//! Parameter values: coercion of YAML (a parameter file, `-p name:=value`) into the
//! declared type, the rule checks, and a resolved set of values for one table.
use std::collections::BTreeMap;
use std::fmt;

use crate::spec::{Check, Kind, Spec};

/// A parameter value (the ROS 2 parameter types the nodes use).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Double(f64),
    Str(String),
    DoubleArray(Vec<f64>),
    StrArray(Vec<String>),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Bool(b) => write!(f, "{b}"),
            Value::Int(i) => write!(f, "{i}"),
            Value::Double(x) => write!(f, "{x:?}"),
            Value::Str(s) => write!(f, "\"{s}\""),
            Value::DoubleArray(v) => {
                write!(f, "[")?;
                for (i, x) in v.iter().enumerate() {
                    if i > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{x:?}")?;
                }
                write!(f, "]")
            }
            Value::StrArray(v) => write!(f, "{v:?}"),
        }
    }
}

/// A configuration error: which parameter, what is wrong, where the value came from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter '{param}': {reason}{}", origin_suffix(.origin))]
pub struct ParamError {
    pub param: String,
    pub reason: String,
    pub origin: String,
}

fn origin_suffix(s: &str) -> String {
    if s.is_empty() {
        String::new()
    } else {
        format!(" (from {s})")
    }
}

impl ParamError {
    pub fn new(param: &str, reason: impl Into<String>) -> Self {
        ParamError { param: param.to_string(), reason: reason.into(), origin: String::new() }
    }
    /// Names where the value came from (file, `-p`, scenario), unless already named.
    pub fn from_src(mut self, src: &str) -> Self {
        if self.origin.is_empty() {
            self.origin = src.to_string();
        }
        self
    }
}

/// Parses a YAML value (from a file, or a literal after `:=`) as `spec.kind` and checks
/// it against `spec.check`.
pub fn coerce(spec: &Spec, y: &serde_yaml::Value) -> Result<Value, ParamError> {
    use serde_yaml::Value as Y;
    let describe = |y: &Y| serde_yaml::to_string(y).unwrap_or_default().trim().to_string();
    let bad = |y: &Y| ParamError::new(spec.name, format!("expects {}, got {}", spec.kind.ros_name(), describe(y)));
    // .nan / .inf are numbers to YAML: let them through to be refused by the rule
    let num = |y: &Y| match y {
        Y::Number(n) => n.as_f64(),
        _ => None,
    };
    let v = match spec.kind {
        Kind::Bool => match y {
            Y::Bool(b) => Value::Bool(*b),
            _ => return Err(bad(y)),
        },
        Kind::Int => match y {
            Y::Number(n) if n.is_i64() => Value::Int(n.as_i64().unwrap_or_default()),
            _ => return Err(bad(y)),
        },
        Kind::Double => Value::Double(num(y).ok_or_else(|| bad(y))?),
        Kind::Str => match y {
            Y::String(s) => Value::Str(s.clone()),
            Y::Null => Value::Str(String::new()),
            Y::Number(n) => Value::Str(n.to_string()),
            Y::Bool(b) => Value::Str(b.to_string()),
            _ => return Err(bad(y)),
        },
        Kind::DoubleArray => match y {
            Y::Sequence(s) => Value::DoubleArray(s.iter().map(|e| num(e).ok_or_else(|| bad(y))).collect::<Result<_, _>>()?),
            _ => return Err(bad(y)),
        },
        Kind::StrArray => match y {
            Y::Sequence(s) => Value::StrArray(
                s.iter()
                    .map(|e| match e {
                        Y::String(x) => Ok(x.clone()),
                        _ => Err(bad(y)),
                    })
                    .collect::<Result<_, _>>()?,
            ),
            _ => return Err(bad(y)),
        },
    };
    check(spec, &v)?;
    Ok(v)
}

/// Applies `spec.check` to a value of the right type.
pub fn check(spec: &Spec, v: &Value) -> Result<(), ParamError> {
    let ok = |x: f64| match spec.check {
        Check::In(i) => i.contains(x),
        Check::Numbers(v) => v.contains(&x),
        _ => x.is_finite(),
    };
    let fail = |shown: String| ParamError::new(spec.name, format!("{shown} is outside the allowed range {}", spec.check));
    match v {
        Value::Double(x) if !ok(*x) => return Err(fail(format!("{x}"))),
        Value::Int(i) if !ok(*i as f64) => return Err(fail(format!("{i}"))),
        Value::DoubleArray(xs) => {
            if let Some((k, x)) = xs.iter().enumerate().find(|(_, x)| !ok(**x)) {
                return Err(fail(format!("element {k} = {x}")));
            }
        }
        Value::Str(s) => match spec.check {
            Check::OneOf(opts) if !opts.contains(&s.as_str()) => {
                return Err(ParamError::new(spec.name, format!("\"{s}\" is not allowed; expected {}", spec.check)))
            }
            Check::NonEmpty if s.is_empty() => return Err(ParamError::new(spec.name, "must not be empty")),
            _ => {}
        },
        _ => {}
    }
    Ok(())
}

/// Parses `text` (a YAML scalar or flow sequence, as after `:=`) for `spec`.
pub fn parse_literal(spec: &Spec, text: &str) -> Result<Value, ParamError> {
    let y: serde_yaml::Value = serde_yaml::from_str(text).unwrap_or_else(|_| serde_yaml::Value::String(text.to_string()));
    coerce(spec, &y)
}

/// A nested YAML mapping as dotted names (`limits: {force_max: 5}` → `limits.force_max`),
/// in file order; `prefix` is prepended.
pub fn flatten(prefix: &str, y: &serde_yaml::Value, out: &mut Vec<(String, serde_yaml::Value)>) {
    match y {
        serde_yaml::Value::Mapping(m) => {
            for (k, v) in m {
                let k = match k {
                    serde_yaml::Value::String(s) => s.clone(),
                    other => serde_yaml::to_string(other).unwrap_or_default().trim().to_string(),
                };
                flatten(&if prefix.is_empty() { k } else { format!("{prefix}.{k}") }, v, out);
            }
        }
        _ => out.push((prefix.to_string(), y.clone())),
    }
}

/// The values of one table: every row present (from its default unless set), each
/// checked against its row.
#[derive(Debug, Clone)]
pub struct Values {
    table: &'static [Spec],
    map: BTreeMap<String, Value>,
}

impl PartialEq for Values {
    /// The same values (of the same table).
    fn eq(&self, o: &Values) -> bool {
        std::ptr::eq(self.table, o.table) && self.map == o.map
    }
}

impl Values {
    /// Every row at its default. Err only for a table whose default breaks its own rule
    /// (a unit test of each table calls this).
    pub fn defaults(table: &'static [Spec]) -> Result<Values, ParamError> {
        let mut map = BTreeMap::new();
        for s in table {
            let y: serde_yaml::Value = serde_yaml::from_str(s.default).map_err(|e| ParamError::new(s.name, format!("internal: bad default: {e}")))?;
            map.insert(s.name.to_string(), coerce(s, &y).map_err(|e| e.from_src("table default"))?);
        }
        Ok(Values { table, map })
    }

    /// The table these values belong to.
    pub fn table(&self) -> &'static [Spec] {
        self.table
    }

    /// The row called `name`, or an "unknown parameter" error with near names.
    pub fn spec(&self, name: &str) -> Result<&'static Spec, ParamError> {
        let table = self.table;
        table.iter().find(|s| s.name == name).ok_or_else(|| {
            let last = name.rsplit('.').next().unwrap_or(name);
            let mut near: Vec<&str> = table.iter().map(|s| s.name).filter(|n| n.contains(last) || last.contains(n.rsplit('.').next().unwrap_or(n))).collect();
            near.truncate(4);
            let hint = if near.is_empty() { "see --print-params for the list".to_string() } else { format!("did you mean {}?", near.join(", ")) };
            ParamError::new(name, format!("unknown parameter ({hint})"))
        })
    }

    pub fn get(&self, name: &str) -> Option<&Value> {
        self.map.get(name)
    }

    /// Sets `name` from a YAML value (checked); `origin` names the source in errors.
    pub fn set_yaml(&mut self, name: &str, y: &serde_yaml::Value, origin: &str) -> Result<(), ParamError> {
        let spec = self.spec(name).map_err(|e| e.from_src(origin))?;
        let v = coerce(spec, y).map_err(|e| e.from_src(origin))?;
        self.map.insert(name.to_string(), v);
        Ok(())
    }

    /// Sets `name` from a literal as written after `-p name:=`.
    pub fn set_literal(&mut self, name: &str, text: &str, origin: &str) -> Result<(), ParamError> {
        let spec = self.spec(name).map_err(|e| e.from_src(origin))?;
        let v = parse_literal(spec, text).map_err(|e| e.from_src(origin))?;
        self.map.insert(name.to_string(), v);
        Ok(())
    }

    /// Sets an already typed value (run-time changes), checked against its row.
    pub fn set(&mut self, name: &str, v: Value) -> Result<(), ParamError> {
        let spec = self.spec(name)?;
        let same_kind = matches!(
            (spec.kind, &v),
            (Kind::Bool, Value::Bool(_)) | (Kind::Int, Value::Int(_)) | (Kind::Double, Value::Double(_)) | (Kind::Str, Value::Str(_)) | (Kind::DoubleArray, Value::DoubleArray(_)) | (Kind::StrArray, Value::StrArray(_))
        );
        if !same_kind {
            return Err(ParamError::new(name, format!("expects {}", spec.kind.ros_name())));
        }
        check(spec, &v)?;
        self.map.insert(name.to_string(), v);
        Ok(())
    }

    /// Sets every entry of a nested YAML mapping (a parameter file's `ros__parameters`,
    /// a scenario section). `skip` names entries to ignore (e.g. `use_sim_time`).
    pub fn set_mapping(&mut self, y: &serde_yaml::Value, origin: &str, skip: &dyn Fn(&str) -> bool) -> Result<(), ParamError> {
        let mut flat = Vec::new();
        flatten("", y, &mut flat);
        for (name, v) in flat {
            if !skip(&name) {
                self.set_yaml(&name, &v, origin)?;
            }
        }
        Ok(())
    }

    /// Checks every array's element count against its row's [`crate::Len`] for an arm of
    /// `n` joints.
    pub fn check_lengths(&self, n: usize) -> Result<(), ParamError> {
        for s in self.table {
            let len = match self.map.get(s.name) {
                Some(Value::DoubleArray(v)) => v.len(),
                Some(Value::StrArray(v)) => v.len(),
                _ => continue,
            };
            if !s.len.allows(len, n) {
                let want = s.len.describe(Some(n)).unwrap_or_default();
                return Err(ParamError::new(s.name, format!("has {len} elements; needs {want}")));
            }
        }
        Ok(())
    }

    /// (name, value) in name order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Value)> {
        self.map.iter().map(|(k, v)| (k.as_str(), v))
    }
}
