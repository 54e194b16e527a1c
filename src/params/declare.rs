//! The parameter declaration: one row per parameter (name, Rust type, default, allowed values, doc
//! line), from which [`declare_params!`] makes the struct, its `Default`, the table of [`Spec`]s and
//! the `set` parser; the CLI flags, `--help`, the OpenAPI query parameters and README's tables are
//! made from the table.
//!
//! A row reads
//!
//! ```text
//! /// doc line (the meaning shown by --help, the OpenAPI document and README)
//! name: Type = default, kind [, none = "text"] [, expected = "text"];
//! ```
//!
//! with `kind` one of `number(0 < x <= 10000)` (either end `<` or `<=`), `integer(0 <= n <= 10000)`,
//! `one_of(3, 5, 7)` (integers), `choice` (an enum made by [`declare_choices!`]), `flag` (0, 1,
//! false, true) or `parsed` (a type that parses itself, e.g. [`super::Roi`]; tuples like `x,y` go
//! this way, with [`integers`]). The bounds are written as the error message shows them. An
//! `Option` type takes the kind of what it holds and `none` says what leaving it unset means.
//! `expected` replaces the allowed-values text where the kind cannot say it (a bound that is another
//! parameter). The Rust type decides how a value is read ([`ParamType`]): `f64` for numbers,
//! `u16` / `u32` / `usize` for integers, `bool` for flags.
//!
//! A table over a struct that exists already (the stereo parameters, whose matcher settings are the
//! matcher's own type) names each value's place instead of a default, `name: Type => field.path,
//! kind;`, and its defaults are that struct's `Default`.

use super::ParamValue;

/// What a parameter accepts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A finite number between two bounds, each open or closed; the texts are the bounds as declared.
    Number {
        lo: f64,
        hi: f64,
        lo_open: bool,
        hi_open: bool,
        lo_text: &'static str,
        hi_text: &'static str,
    },
    /// A whole number in `[lo, hi]` (written as a number: `3`, `3.0` and `3e0` are all 3).
    Integer {
        lo: u64,
        hi: u64,
        lo_text: &'static str,
        hi_text: &'static str,
    },
    /// A whole number from a list.
    OneOf(&'static [u64]),
    /// One of the names of an enum.
    Choice(&'static [&'static str]),
    /// A boolean: 0, 1, false or true (text, JSON number or JSON boolean).
    Flag,
    /// A value that parses itself; the text says what it accepts.
    Parsed(&'static str),
}

impl Kind {
    /// What the parameter accepts, as error messages and `--help` say it.
    pub fn expected(&self) -> String {
        match *self {
            Self::Number {
                lo_open,
                hi_open,
                lo_text,
                hi_text,
                ..
            } => format!(
                "number in {}{lo_text}, {hi_text}{}",
                if lo_open { "(" } else { "[" },
                if hi_open { ")" } else { "]" }
            ),
            Self::Integer { lo_text, hi_text, .. } => format!("integer in [{lo_text}, {hi_text}]"),
            Self::OneOf(values) => format!(
                "one of {}",
                values.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
            ),
            Self::Choice(names) => format!("one of {}", names.join(", ")),
            Self::Flag => "one of 0, 1, false, true".to_string(),
            Self::Parsed(text) => text.to_string(),
        }
    }
}

/// One parameter's declaration as data: what the parser, the CLI, the OpenAPI document and README's
/// tables are made from.
#[derive(Clone, Copy, Debug)]
pub struct Spec {
    pub name: &'static str,
    pub kind: Kind,
    /// The doc line: what the parameter means.
    pub doc: &'static str,
    /// The allowed values when the kind cannot say them.
    pub expected_text: Option<&'static str>,
    /// What an unset optional parameter means.
    pub none: &'static str,
    /// The default value as text (`None`: unset).
    pub shown_default: fn() -> Option<String>,
}

impl Spec {
    /// What the parameter accepts (the `expected ...` of its error message).
    pub fn expected(&self) -> String {
        self.expected_text
            .map_or_else(|| self.kind.expected(), str::to_string)
    }

    /// The doc line without the doc comment's leading space.
    pub fn meaning(&self) -> &'static str {
        self.doc.trim()
    }

    /// The default as shown to people: the value, or what leaving it unset means.
    pub fn default_text(&self) -> String {
        (self.shown_default)().unwrap_or_else(|| self.none.to_string())
    }

    /// The one-line help: meaning, default, allowed values (`--help` and the OpenAPI query
    /// parameters).
    pub fn help(&self) -> String {
        format!(
            "{} [default: {}]; {}",
            self.meaning(),
            self.default_text(),
            self.expected()
        )
    }

    /// The CLI flag: the name with dashes, without the leading `--`.
    pub fn flag(&self) -> String {
        self.name.replace('_', "-")
    }
}

/// A Rust type a parameter can have: how a source value becomes one, and how it is shown.
pub trait ParamType: Sized {
    /// The names of an enum ([`Kind::Choice`]).
    const CHOICES: &'static [&'static str] = &[];
    /// What a self-parsing type accepts ([`Kind::Parsed`]).
    const EXPECTED: &'static str = "";
    /// The value, if `value` is one the kind allows.
    fn parse(value: &ParamValue<'_>, kind: &Kind) -> Option<Self>;
    /// The value as a person would type it; `None` for an unset option.
    fn show(&self) -> Option<String>;
}

/// A finite number from text (trimmed) or JSON (a number or a string holding one).
pub(crate) fn number(value: &ParamValue<'_>) -> Option<f64> {
    let x = match value {
        ParamValue::Text(s) => s.trim().parse::<f64>().ok()?,
        ParamValue::Json(v) => match v {
            serde_json::Value::Number(n) => n.as_f64()?,
            serde_json::Value::String(s) => s.trim().parse::<f64>().ok()?,
            _ => return None,
        },
    };
    x.is_finite().then_some(x)
}

/// The text of a text value or a JSON string, trimmed.
pub(crate) fn text(value: &ParamValue<'_>) -> Option<String> {
    match value {
        ParamValue::Text(s) => Some(s.trim().to_string()),
        ParamValue::Json(serde_json::Value::String(s)) => Some(s.trim().to_string()),
        ParamValue::Json(_) => None,
    }
}

/// `N` non-negative 32-bit integers: comma-separated text (in a text value or a JSON string) or a
/// JSON array. For tuple parameters (`roi`).
pub(crate) fn integers<const N: usize>(value: &ParamValue<'_>) -> Option<[u32; N]> {
    let from_text = |s: &str| {
        s.split(',')
            .map(|p| p.trim().parse::<u32>().ok())
            .collect::<Option<Vec<u32>>>()
    };
    let parts: Vec<u32> = match value {
        ParamValue::Text(s) => from_text(s)?,
        ParamValue::Json(serde_json::Value::String(s)) => from_text(s)?,
        ParamValue::Json(serde_json::Value::Array(a)) => a
            .iter()
            .map(|v| v.as_u64().and_then(|x| u32::try_from(x).ok()))
            .collect::<Option<_>>()?,
        ParamValue::Json(_) => return None,
    };
    parts.try_into().ok()
}

impl ParamType for f64 {
    fn parse(value: &ParamValue<'_>, kind: &Kind) -> Option<Self> {
        let Kind::Number {
            lo,
            hi,
            lo_open,
            hi_open,
            ..
        } = *kind
        else {
            return None;
        };
        let x = number(value)?;
        let above = if lo_open { x > lo } else { x >= lo };
        let below = if hi_open { x < hi } else { x <= hi };
        (above && below).then_some(x)
    }

    fn show(&self) -> Option<String> {
        Some(self.to_string())
    }
}

macro_rules! integer_value {
    ($($t:ty),*) => {$(
        impl ParamType for $t {
            fn parse(value: &ParamValue<'_>, kind: &Kind) -> Option<Self> {
                let x = number(value)?;
                let ok = match *kind {
                    Kind::Integer { lo, hi, .. } => x.fract() == 0.0 && x >= lo as f64 && x <= hi as f64,
                    Kind::OneOf(values) => x.fract() == 0.0 && values.iter().any(|&v| v as f64 == x),
                    _ => false,
                };
                // Every declared bound fits the type, so the conversion is exact.
                ok.then_some(x as $t)
            }

            fn show(&self) -> Option<String> {
                Some(self.to_string())
            }
        }
    )*};
}

integer_value!(u16, u32, usize);

impl ParamType for bool {
    /// The echo shows a flag as a JSON boolean, so a boolean (or its text) is taken back as well
    /// as 0 / 1.
    fn parse(value: &ParamValue<'_>, kind: &Kind) -> Option<Self> {
        if *kind != Kind::Flag {
            return None;
        }
        if let ParamValue::Json(serde_json::Value::Bool(b)) = value {
            return Some(*b);
        }
        match text(value).as_deref() {
            Some("true") => return Some(true),
            Some("false") => return Some(false),
            _ => {}
        }
        let x = number(value)?;
        (x == 0.0 || x == 1.0).then_some(x == 1.0)
    }

    fn show(&self) -> Option<String> {
        Some(self.to_string())
    }
}

impl<T: ParamType> ParamType for Option<T> {
    const CHOICES: &'static [&'static str] = T::CHOICES;
    const EXPECTED: &'static str = T::EXPECTED;

    fn parse(value: &ParamValue<'_>, kind: &Kind) -> Option<Self> {
        T::parse(value, kind).map(Some)
    }

    fn show(&self) -> Option<String> {
        self.as_ref().and_then(T::show)
    }
}

/// The [`Kind`] of a row's `kind` tokens.
macro_rules! __param_kind {
    ($ty:ty; number($lo:literal <= x <= $hi:literal)) => {
        $crate::params::declare::__param_kind!(@number $lo, $hi, false, false)
    };
    ($ty:ty; number($lo:literal < x <= $hi:literal)) => {
        $crate::params::declare::__param_kind!(@number $lo, $hi, true, false)
    };
    ($ty:ty; number($lo:literal <= x < $hi:literal)) => {
        $crate::params::declare::__param_kind!(@number $lo, $hi, false, true)
    };
    ($ty:ty; number($lo:literal < x < $hi:literal)) => {
        $crate::params::declare::__param_kind!(@number $lo, $hi, true, true)
    };
    (@number $lo:literal, $hi:literal, $lo_open:literal, $hi_open:literal) => {
        $crate::params::Kind::Number {
            lo: $lo as f64,
            hi: $hi as f64,
            lo_open: $lo_open,
            hi_open: $hi_open,
            lo_text: stringify!($lo),
            hi_text: stringify!($hi),
        }
    };
    ($ty:ty; integer($lo:literal <= n <= $hi:literal)) => {
        $crate::params::Kind::Integer {
            lo: $lo,
            hi: $hi,
            lo_text: stringify!($lo),
            hi_text: stringify!($hi),
        }
    };
    ($ty:ty; one_of($($v:literal),+)) => {
        $crate::params::Kind::OneOf(&[$($v),+])
    };
    ($ty:ty; choice) => {
        $crate::params::Kind::Choice(<$ty as $crate::params::ParamType>::CHOICES)
    };
    ($ty:ty; flag) => {
        $crate::params::Kind::Flag
    };
    ($ty:ty; parsed) => {
        $crate::params::Kind::Parsed(<$ty as $crate::params::ParamType>::EXPECTED)
    };
}

/// The first of the given literals, else `none`.
macro_rules! __param_none {
    () => {
        "none"
    };
    ($text:literal) => {
        $text
    };
}

/// `Some(text)` when given.
macro_rules! __param_expected {
    () => {
        None
    };
    ($text:literal) => {
        Some($text)
    };
}

/// The `set` parser of a declaration: find the row, parse the value with its kind, store it.
macro_rules! __param_set {
    ($table:ident; $($name:ident: $ty:ty => $($place:ident).+;)*) => {
        /// Set one parameter from a source value, validating it against its declaration.
        pub fn set(
            &mut self,
            name: &str,
            value: $crate::params::ParamValue<'_>,
        ) -> Result<(), $crate::error::InputError> {
            let Some(spec) = $table.iter().find(|s| s.name == name) else {
                return Err($crate::error::InputError::UnknownParameter {
                    name: name.to_string(),
                    known: $crate::params::known_names($table),
                });
            };
            let bad = || $crate::error::InputError::invalid(name, value.display(), spec.expected());
            $(
                if name == stringify!($name) {
                    self.$($place).+ =
                        <$ty as $crate::params::ParamType>::parse(&value, &spec.kind).ok_or_else(bad)?;
                    return Ok(());
                }
            )*
            unreachable!("every row of {} is a case", stringify!($table))
        }
    };
}

/// Declare parameters: see the module doc for the row syntax.
///
/// `struct` form: makes the struct (fields in row order, which is the echo's order) and its
/// `Default`, then goes on as the `impl` form with each field as its own place. `impl` form: the
/// `pub const` table and `set` over a struct that exists, each row naming its place in it.
macro_rules! declare_params {
    (
        $(#[$meta:meta])*
        pub struct $struct:ident, table $table:ident {
            $(
                $(#[doc = $doc:literal])*
                $name:ident: $ty:ty = $default:expr,
                    $kind:ident $(($($arg:tt)*))?
                    $(, none = $none:literal)?
                    $(, expected = $expected:literal)?;
            )*
        }
    ) => {
        $(#[$meta])*
        pub struct $struct {
            $(
                $(#[doc = $doc])*
                #[schema(default = json!(<$struct as Default>::default().$name))]
                pub $name: $ty,
            )*
        }

        impl Default for $struct {
            fn default() -> Self {
                Self {
                    $($name: $default,)*
                }
            }
        }

        $crate::params::declare::declare_params! {
            impl $struct, table $table {
                $(
                    $(#[doc = $doc])*
                    $name: $ty => $name, $kind $(($($arg)*))? $(, none = $none)? $(, expected = $expected)?;
                )*
            }
        }
    };
    (
        impl $struct:ident, table $table:ident {
            $(
                $(#[doc = $doc:literal])*
                $name:ident: $ty:ty => $($place:ident).+,
                    $kind:ident $(($($arg:tt)*))?
                    $(, none = $none:literal)?
                    $(, expected = $expected:literal)?;
            )*
        }
    ) => {
        #[doc = concat!("The declaration of every parameter of [`", stringify!($struct), "`], in row order.")]
        pub const $table: &[$crate::params::Spec] = &[
            $(
                $crate::params::Spec {
                    name: stringify!($name),
                    kind: $crate::params::declare::__param_kind!($ty; $kind $(($($arg)*))?),
                    doc: concat!($($doc),*),
                    expected_text: $crate::params::declare::__param_expected!($($expected)?),
                    none: $crate::params::declare::__param_none!($($none)?),
                    shown_default: {
                        fn shown() -> Option<String> {
                            $crate::params::ParamType::show(&<$struct as Default>::default().$($place).+)
                        }
                        shown
                    },
                },
            )*
        ];

        impl $struct {
            $crate::params::declare::__param_set!($table; $($name: $ty => $($place).+;)*);
        }
    };
}

/// Declare an enum parameter's type: each variant with its wire name (serde's and the parser's).
macro_rules! declare_choices {
    (
        $(#[$meta:meta])*
        pub enum $enum:ident {
            $(
                $(#[doc = $doc:literal])*
                // `tt`, not `literal`: a literal fragment reaches derive macros wrapped in an
                // invisible group, which utoipa's serde-attribute reader does not see through.
                $variant:ident = $wire:tt,
            )*
        }
    ) => {
        $(#[$meta])*
        pub enum $enum {
            $(
                $(#[doc = $doc])*
                #[serde(rename = $wire)]
                $variant,
            )*
        }

        impl $crate::params::ParamType for $enum {
            const CHOICES: &'static [&'static str] = &[$($wire),*];

            fn parse(value: &$crate::params::ParamValue<'_>, kind: &$crate::params::Kind) -> Option<Self> {
                if !matches!(kind, $crate::params::Kind::Choice(_)) {
                    return None;
                }
                match $crate::params::declare::text(value)?.as_str() {
                    $($wire => Some(Self::$variant),)*
                    _ => None,
                }
            }

            fn show(&self) -> Option<String> {
                Some(match self {
                    $(Self::$variant => $wire,)*
                }.to_string())
            }
        }
    };
}

pub(crate) use {__param_expected, __param_kind, __param_none, __param_set, declare_choices, declare_params};

/// The names of a table, comma separated (for error messages).
pub fn known_names(table: &[Spec]) -> String {
    table.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
}

/// A table as README shows it: name, default, allowed values, meaning.
pub fn markdown_table(table: &[Spec]) -> String {
    let mut out = String::from("| parameter | default | allowed | meaning |\n|---|---|---|---|\n");
    for spec in table {
        out += &format!(
            "| `{}` | {} | {} | {} |\n",
            spec.name,
            spec.default_text(),
            spec.expected(),
            spec.meaning()
        );
    }
    out
}
