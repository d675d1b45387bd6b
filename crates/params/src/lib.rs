//! One declaration per parameter, in the manner of ros2_controllers'
//! `generate_parameter_library`: a node's parameters are a table of [`Spec`] rows (name,
//! type, default, allowed range, array length rule, unit, whether it may change at run
//! time, description), declared once with [`param_table!`]. From that table come the
//! typed struct and its `from_values`, the validation of every value (type, range,
//! length — [`Values`]), the ROS parameter descriptors (the node crate) and the
//! documentation tables ([`markdown`], [`yaml_file`]).
//!
//! Enumerations that a parameter selects are declared with [`named_enum!`]: one list of
//! names per enum, one parser ([`std::str::FromStr`]), used by the table's
//! [`Check::OneOf`], by the typed struct and by command-line parsers alike.
//!
//! Pure: no file or network I/O (reading a parameter file is the caller's job; this
//! crate coerces the YAML values it holds).
mod docs;
mod named;
mod spec;
mod table;
mod value;

pub use docs::{markdown, yaml_file};
pub use named::Named;
pub use spec::{Check, Interval, Kind, Len, Spec};
pub use table::FromValue;
pub use value::{check, coerce, flatten, parse_literal, ParamError, Value, Values};
