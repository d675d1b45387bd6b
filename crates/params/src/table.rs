//! The declaration macro and the conversion of values into typed struct fields.
use crate::named::Named;
use crate::value::{ParamError, Value};

/// Conversion from a resolved [`Value`] into a typed struct field.
pub trait FromValue: Sized {
    fn from_value(name: &str, v: Option<&Value>) -> Result<Self, ParamError>;
}

fn unexpected(name: &str, v: Option<&Value>) -> ParamError {
    ParamError::new(name, format!("internal: unexpected {v:?}"))
}

macro_rules! from_value {
    ($t:ty, $pat:ident, $conv:expr) => {
        impl FromValue for $t {
            fn from_value(name: &str, v: Option<&Value>) -> Result<Self, ParamError> {
                match v {
                    Some(Value::$pat(x)) => Ok($conv(x)),
                    other => Err(unexpected(name, other)),
                }
            }
        }
    };
}
from_value!(bool, Bool, |x: &bool| *x);
from_value!(i64, Int, |x: &i64| *x);
from_value!(f64, Double, |x: &f64| *x);
from_value!(String, Str, |x: &String| x.clone());
from_value!(Vec<f64>, DoubleArray, |x: &Vec<f64>| x.clone());
from_value!(Vec<String>, StrArray, |x: &Vec<String>| x.clone());

impl<T: Named> FromValue for T {
    fn from_value(name: &str, v: Option<&Value>) -> Result<Self, ParamError> {
        match v {
            Some(Value::Str(s)) => T::from_name(s).ok_or_else(|| ParamError::new(name, format!("\"{s}\" is not one of {}", T::NAMES.join(" | ")))),
            other => Err(unexpected(name, other)),
        }
    }
}

/// Declares a node's typed parameter struct and its table in one place.
///
/// Each row: `field: Type = "ros.name", Kind, "default (YAML)", check, len, "unit", live, "doc";`
/// (`live`: may change at run time). `Type` is `bool`, `i64`, `f64`, `String`,
/// `Vec<f64>`, `Vec<String>` or a [`crate::named_enum!`] (with `Str` and
/// `Check::OneOf(E::NAMES)`).
///
/// ```
/// use params::{param_table, Check, Len};
/// param_table! {
///     pub struct P; pub const TABLE;
///     rate: f64 = "rate_hz", Double, "1000.0", Check::closed(1.0, 1e4), Len::Any, "Hz", false, "Loop rate";
/// }
/// let v = params::Values::defaults(TABLE).unwrap();
/// assert_eq!(P::from_values(&v).unwrap().rate, 1000.0);
/// ```
#[macro_export]
macro_rules! param_table {
    ($(#[$m:meta])* pub struct $S:ident; pub const $T:ident;
     $( $field:ident : $ty:ty = $name:literal, $kind:ident, $default:literal, $check:expr, $len:expr, $unit:literal, $live:literal, $doc:literal; )*) => {
        $(#[$m])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $S { $( #[doc = $doc] pub $field: $ty, )* }
        /// The declarative parameter table: one row per parameter.
        pub const $T: &[$crate::Spec] = &[ $( $crate::Spec {
            name: $name, kind: $crate::Kind::$kind, default: $default, check: $check, len: $len,
            unit: $unit, live: $live, doc: $doc } ),* ];
        impl $S {
            /// The typed struct from values resolved against the table.
            pub fn from_values(v: &$crate::Values) -> Result<Self, $crate::ParamError> {
                Ok($S { $( $field: <$ty as $crate::FromValue>::from_value($name, v.get($name))?, )* })
            }
            /// Every parameter at its default.
            pub fn defaults() -> Self {
                let v = $crate::Values::defaults($T).expect("parameter table defaults are valid");
                Self::from_values(&v).expect("parameter table defaults are typed")
            }
        }
    };
}
