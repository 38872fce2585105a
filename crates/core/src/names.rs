//! Enums that are chosen by name (on the command line, in configuration files, from Python):
//! one list of variants and names per enum, from which [`named_enum!`](crate::named_enum)
//! derives everything else (`ALL`, `NAMES`, `name()`, `FromStr`, `Display`, serde), so that a
//! name is written once.

/// A name that is none of an enum's names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{name}' (expected {})", expected.join(", "))]
pub struct UnknownName {
    /// What the name was for (`"inversion method"`, ...).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The names known.
    pub expected: &'static [&'static str],
}

/// Define an enum chosen by name:
///
/// ```ignore
/// named_enum! {
///     /// Docs.
///     #[derive(Default)]
///     pub enum Method: "inversion method" {
///         /// Docs.
///         #[default]
///         Exact = "exact",
///         /// Docs.
///         Paper = "paper",
///     }
/// }
/// ```
#[macro_export]
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident : $what:literal {
            $(
                $(#[$vmeta:meta])*
                $variant:ident = $text:literal
            ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $(
                $(#[$vmeta])*
                $variant
            ),+
        }

        impl $name {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];
            /// Every variant's name, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];

            /// The variant's name.
            pub fn name(self) -> &'static str {
                match self {
                    $($name::$variant => $text),+
                }
            }
        }

        impl ::std::str::FromStr for $name {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($text => Ok($name::$variant),)+
                    other => Err($crate::names::UnknownName {
                        what: $what,
                        name: other.to_string(),
                        expected: $name::NAMES,
                    }),
                }
            }
        }

        impl ::std::fmt::Display for $name {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::serde::Serialize for $name {
            fn serialize<S: ::serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }

        impl<'de> ::serde::Deserialize<'de> for $name {
            fn deserialize<D: ::serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = <::std::borrow::Cow<'de, str> as ::serde::Deserialize>::deserialize(d)?;
                s.parse().map_err(::serde::de::Error::custom)
            }
        }
    };
}

#[cfg(test)]
mod tests {
    crate::named_enum! {
        /// A test enum.
        #[derive(Default)]
        pub enum Colour: "colour" {
            /// Red.
            #[default]
            Red = "red",
            /// Dark blue.
            DarkBlue = "dark-blue",
        }
    }

    #[test]
    fn names_round_trip_everywhere() {
        for (c, n) in Colour::ALL.iter().zip(Colour::NAMES) {
            assert_eq!(c.name(), *n);
            assert_eq!(n.parse::<Colour>().unwrap(), *c);
            assert_eq!(c.to_string(), *n);
            let json = serde_json::to_string(c).unwrap();
            assert_eq!(json, format!("\"{n}\""));
            assert_eq!(serde_json::from_str::<Colour>(&json).unwrap(), *c);
        }
        let e = "green".parse::<Colour>().unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown colour 'green' (expected red, dark-blue)"
        );
        let e = serde_json::from_str::<Colour>("\"green\"")
            .unwrap_err()
            .to_string();
        assert!(e.contains("green") && e.contains("dark-blue"), "{e}");
        assert_eq!(Colour::default(), Colour::Red);
    }
}
