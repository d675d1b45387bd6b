//! Enumerations selected by name: one list of names, one parser.

/// An enum whose variants have stable snake_case names (see [`crate::named_enum!`]).
pub trait Named: Sized + Copy + 'static {
    /// Every name, in declaration order.
    const NAMES: &'static [&'static str];
    /// Every variant, in the order of [`Named::NAMES`].
    const ALL: &'static [Self];
    /// The variant's name.
    fn name(self) -> &'static str;
    /// The variant called `s`; `-` is read as `_` (`second-order` = `second_order`), so a
    /// command-line spelling and a parameter value parse alike. The only parser.
    fn from_name(s: &str) -> Option<Self> {
        let s = s.trim().replace('-', "_");
        Self::NAMES.iter().position(|n| *n == s).map(|i| Self::ALL[i])
    }
}

/// Declares an enum with a name per variant: implements [`Named`], `FromStr`, `Display`.
///
/// ```
/// params::named_enum! {
///     /// How to react.
///     pub enum Reaction {
///         /// hold still
///         #[default]
///         Hold = "hold",
///         Zero = "zero_torque",
///     }
/// }
/// use params::Named;
/// assert_eq!(Reaction::NAMES, &["hold", "zero_torque"]);
/// assert_eq!("zero-torque".parse::<Reaction>(), Ok(Reaction::Zero));
/// assert_eq!(Reaction::default().name(), "hold");
/// ```
#[macro_export]
macro_rules! named_enum {
    ($(#[$m:meta])* pub enum $E:ident { $( $(#[$vm:meta])* $V:ident = $name:literal ),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
        pub enum $E { $( $(#[$vm])* $V ),* }
        impl $crate::Named for $E {
            const NAMES: &'static [&'static str] = &[$($name),*];
            const ALL: &'static [Self] = &[$($E::$V),*];
            fn name(self) -> &'static str {
                match self { $($E::$V => $name),* }
            }
        }
        impl $E {
            /// Every name, in declaration order (for `Check::OneOf`).
            pub const NAMES: &'static [&'static str] = <$E as $crate::Named>::NAMES;
            /// The variant's name.
            pub fn name(self) -> &'static str {
                <$E as $crate::Named>::name(self)
            }
        }
        impl ::std::str::FromStr for $E {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                <$E as $crate::Named>::from_name(s)
                    .ok_or_else(|| format!("'{s}' is not one of {}", <$E as $crate::Named>::NAMES.join(" | ")))
            }
        }
        impl ::std::fmt::Display for $E {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
