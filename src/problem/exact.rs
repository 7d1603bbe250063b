//! Exact shapes for the schema's fixed-size values, in every format.
//!
//! serde's `[f64; N]` reads `N` elements and leaves any further ones to the
//! deserializer: JSON rejects them, TOML silently drops them (`position = [1, 2, 3, 4]`
//! would read as `[1, 2, 3]`). The schema's fixed-size arrays therefore deserialize
//! through [`array`] / [`opt_array`], which read exactly `N` numbers and reject an array
//! of any other length, naming the length found; and tables that serde would also accept
//! as a sequence of their fields (an undocumented positional form) deserialize through
//! [`table`], which accepts the table form only.

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// Reads an array of exactly `N` numbers.
struct ArrayVisitor<const N: usize>;

impl<'de, const N: usize> Visitor<'de> for ArrayVisitor<N> {
    type Value = [f64; N];

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "an array of exactly {N} numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[f64; N], A::Error> {
        let mut out = [0.0; N];
        for (i, slot) in out.iter_mut().enumerate() {
            *slot = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        let mut len = N;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            len += 1;
        }
        if len != N {
            return Err(de::Error::invalid_length(len, &self));
        }
        Ok(out)
    }
}

/// Deserializes `[f64; N]`, rejecting arrays with more (or fewer) than `N` elements.
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    d.deserialize_seq(ArrayVisitor::<N>)
}

/// [`array`] for an optional key (use with `#[serde(default)]`).
pub fn opt_array<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    array(d).map(Some)
}

/// Accepts only the table (map) form of a struct `T`.
struct TableVisitor<T>(PhantomData<T>, &'static str);

impl<'de, T: Deserialize<'de>> Visitor<'de> for TableVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(self.1)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        T::deserialize(de::value::MapAccessDeserializer::new(map))
    }
}

/// Deserializes a struct from its table form only (never from a sequence of its fields);
/// `expecting` describes the table in errors.
pub fn table<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    d: D,
    expecting: &'static str,
) -> Result<T, D::Error> {
    d.deserialize_map(TableVisitor(PhantomData, expecting))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize)]
    struct S {
        #[serde(deserialize_with = "array")]
        a: [f64; 3],
        #[serde(default, deserialize_with = "opt_array")]
        b: Option<[f64; 2]>,
    }

    #[test]
    fn toml_and_json_reject_extra_and_missing_elements() {
        let ok: S = toml::from_str("a = [1, 2, 3]\nb = [4, 5]").unwrap();
        assert_eq!((ok.a, ok.b), ([1.0, 2.0, 3.0], Some([4.0, 5.0])));
        let none: S = toml::from_str("a = [1, 2, 3]").unwrap();
        assert_eq!(none.b, None);
        for bad in [
            "a = [1, 2, 3, 4]",
            "a = [1, 2, 3, \"junk\"]",
            "a = [1, 2]",
            "a = [1, 2, 3]\nb = [1, 2, 3]",
        ] {
            let e = toml::from_str::<S>(bad).unwrap_err().to_string();
            assert!(e.contains("invalid length"), "{bad}: {e}");
        }
        let e = serde_json::from_str::<S>(r#"{"a": [1, 2, 3, 4]}"#).unwrap_err();
        assert!(e.to_string().contains("invalid length 4"), "{e}");
    }
}
