//! A last check before a result leaves the program: every floating-point number in it is
//! finite.
//!
//! Results are plain data that derive `Serialize`, so the check walks a result through a
//! [`serde::Serializer`] that writes nothing and stops at the first NaN or infinity,
//! reporting where it sits (`resonances[12].amplitudes[3]`). Written here because no
//! serialisation crate offers it: `serde_json` silently turns NaN into `null`, which is
//! indistinguishable from an absent optional value.

use serde::ser::{self, Serialize};

use crate::error::AnalysisError;

/// Where the first non-finite number of `value` sits (a dotted path with `[index]` for
/// sequence elements), or `None` when every number is finite.
pub fn first_non_finite<T: Serialize + ?Sized>(value: &T) -> Option<(String, f64)> {
    let mut walker = Walker { path: Vec::new() };
    match value.serialize(&mut walker) {
        Ok(()) => None,
        Err(Found { path, value }) => Some((path, value)),
    }
}

/// `Ok` when every number of `value` is finite; otherwise the analysis error naming what
/// produced it (`what`, e.g. "the resonance analysis") and where the value sits.
pub fn check<T: Serialize + ?Sized>(what: &str, value: &T) -> Result<(), AnalysisError> {
    match first_non_finite(value) {
        None => Ok(()),
        Some((path, v)) => Err(AnalysisError::IllConditioned(format!(
            "{what} produced {v} at {}: the inputs are valid one by one, but together they overflow double precision",
            if path.is_empty() { "its value" } else { &path }
        ))),
    }
}

/// The "error" that stops the walk: the first non-finite number and its path.
#[derive(Debug)]
struct Found {
    path: String,
    value: f64,
}

impl std::fmt::Display for Found {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at {}", self.value, self.path)
    }
}

impl std::error::Error for Found {}

impl ser::Error for Found {
    fn custom<M: std::fmt::Display>(msg: M) -> Self {
        // A serialisation failure of the value itself, not a non-finite number; it has no
        // number to show, so it is reported as a NaN at a path that carries the message.
        Found {
            path: format!("(not serialisable: {msg})"),
            value: f64::NAN,
        }
    }
}

struct Walker {
    path: Vec<String>,
}

impl Walker {
    fn float(&self, v: f64) -> Result<(), Found> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(Found {
                path: self.render(),
                value: v,
            })
        }
    }

    fn render(&self) -> String {
        let mut out = String::new();
        for p in &self.path {
            if !p.starts_with('[') && !out.is_empty() {
                out.push('.');
            }
            out.push_str(p);
        }
        out
    }

    fn nested<T: Serialize + ?Sized>(&mut self, part: String, value: &T) -> Result<(), Found> {
        self.path.push(part);
        let r = value.serialize(&mut *self);
        self.path.pop();
        r
    }
}

/// A sequence, tuple or map being walked: counts its elements for the path.
struct Compound<'a> {
    walker: &'a mut Walker,
    index: usize,
}

impl<'a> ser::Serializer for &'a mut Walker {
    type Ok = ();
    type Error = Found;
    type SerializeSeq = Compound<'a>;
    type SerializeTuple = Compound<'a>;
    type SerializeTupleStruct = Compound<'a>;
    type SerializeTupleVariant = Compound<'a>;
    type SerializeMap = Compound<'a>;
    type SerializeStruct = Compound<'a>;
    type SerializeStructVariant = Compound<'a>;

    fn serialize_bool(self, _: bool) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i8(self, _: i8) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i16(self, _: i16) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i32(self, _: i32) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_i64(self, _: i64) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u8(self, _: u8) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u16(self, _: u16) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u32(self, _: u32) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_u64(self, _: u64) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_f32(self, v: f32) -> Result<(), Found> {
        self.float(f64::from(v))
    }
    fn serialize_f64(self, v: f64) -> Result<(), Found> {
        self.float(v)
    }
    fn serialize_char(self, _: char) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_str(self, _: &str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_bytes(self, _: &[u8]) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_none(self) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> Result<(), Found> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_unit_struct(self, _: &'static str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_unit_variant(self, _: &'static str, _: u32, _: &'static str) -> Result<(), Found> {
        Ok(())
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _: &'static str,
        _: u32,
        variant: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        self.nested(variant.to_string(), value)
    }
    fn serialize_seq(self, _: Option<usize>) -> Result<Compound<'a>, Found> {
        Ok(Compound {
            walker: self,
            index: 0,
        })
    }
    fn serialize_tuple(self, _: usize) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
    fn serialize_tuple_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
    fn serialize_tuple_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
    fn serialize_map(self, _: Option<usize>) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
    fn serialize_struct(self, _: &'static str, _: usize) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
    fn serialize_struct_variant(
        self,
        _: &'static str,
        _: u32,
        _: &'static str,
        _: usize,
    ) -> Result<Compound<'a>, Found> {
        self.serialize_seq(None)
    }
}

impl Compound<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        let part = format!("[{}]", self.index);
        self.index += 1;
        self.walker.nested(part, value)
    }
}

impl ser::SerializeSeq for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeTuple for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeTupleStruct for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeTupleVariant for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeMap for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), Found> {
        // Keys are walked too (a float key would be checked), at the entry's index.
        let part = format!("[{}]", self.index);
        self.walker.nested(part, key)
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), Found> {
        self.element(value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeStruct for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        self.walker.nested(key.to_string(), value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

impl ser::SerializeStructVariant for Compound<'_> {
    type Ok = ();
    type Error = Found;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), Found> {
        self.walker.nested(key.to_string(), value)
    }
    fn end(self) -> Result<(), Found> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;

    #[derive(Serialize)]
    struct Inner {
        amplitudes: Vec<f64>,
        label: Option<f64>,
    }

    #[derive(Serialize)]
    struct Outer {
        name: String,
        value: f64,
        items: Vec<Inner>,
        pair: (f64, f64),
    }

    fn outer(bad: Option<(usize, usize, f64)>, pair: (f64, f64)) -> Outer {
        let mut items = vec![
            Inner {
                amplitudes: vec![1.0, 2.0],
                label: None,
            },
            Inner {
                amplitudes: vec![3.0, 4.0, 5.0],
                label: Some(1.0),
            },
        ];
        if let Some((i, j, v)) = bad {
            items[i].amplitudes[j] = v;
        }
        Outer {
            name: "x".into(),
            value: 1.0,
            items,
            pair,
        }
    }

    #[test]
    fn finite_values_pass_and_absent_options_are_not_numbers() {
        assert_eq!(first_non_finite(&outer(None, (0.0, -1e308))), None);
        assert!(check("test", &outer(None, (1.0, 2.0))).is_ok());
    }

    #[test]
    fn the_first_non_finite_number_is_found_with_its_path() {
        let (path, v) = first_non_finite(&outer(Some((1, 2, f64::NAN)), (0.0, 0.0))).unwrap();
        assert_eq!(path, "items[1].amplitudes[2]");
        assert!(v.is_nan());
        let (path, v) = first_non_finite(&outer(None, (0.0, f64::NEG_INFINITY))).unwrap();
        assert_eq!(path, "pair[1]");
        assert_eq!(v, f64::NEG_INFINITY);
        let e = check(
            "the test analysis",
            &outer(Some((0, 0, f64::INFINITY)), (0.0, 0.0)),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("the test analysis produced inf at items[0].amplitudes[0]"),
            "{e}"
        );
    }

    #[test]
    fn a_bare_float_and_an_enum_variant_are_walked() {
        assert_eq!(
            first_non_finite(&f64::NAN).map(|(p, _)| p),
            Some(String::new())
        );
        #[derive(Serialize)]
        enum E {
            Speed { sun: f64 },
        }
        assert_eq!(
            first_non_finite(&E::Speed { sun: f64::INFINITY }).map(|(p, _)| p),
            Some("sun".to_string())
        );
    }
}
