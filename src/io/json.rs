//! Every command's `--format json`: one writer, one document shape, one schema rule
//! (docs/CLI.md "Machine output", docs/schema/).
//!
//! - A document is the command's output object with `schema_version` ([`SCHEMA_VERSION`])
//!   as its first key ([`Document`]).
//! - Numbers are written at full precision: the shortest decimal that reads back to the
//!   same f64 (serde_json's `ryu`), never rounded; a value that is not finite is `null`.
//! - No negative zero: `-0.0` is written `0.0` ([`NoNegativeZero`]), so a reader that
//!   compares text, or prints the value, never sees `-0`.
//! - The JSON Schema of a document is generated from its Rust type ([`schema_of`], schemars),
//!   so the schema cannot drift from what is written; `gyrosurvey schema COMMAND` prints
//!   it and docs/schema/ holds them (checked by tests/schema.rs).

use schemars::JsonSchema;
use serde::Serialize;
use serde_json::ser::{Formatter, PrettyFormatter};
use std::io::{self, Write};

/// The version of the output documents' shape: the major part changes when a key is
/// removed or changes meaning, the minor part when keys are added.
pub const SCHEMA_VERSION: &str = "1.0";

/// A command's output document: `schema_version`, then the body's keys.
#[derive(Debug, Serialize, JsonSchema)]
pub struct Document<T> {
    /// The version of this document's shape ([`SCHEMA_VERSION`]).
    pub schema_version: &'static str,
    #[serde(flatten)]
    pub body: T,
}

impl<T> Document<T> {
    pub fn new(body: T) -> Self {
        Document {
            schema_version: SCHEMA_VERSION,
            body,
        }
    }
}

/// Writes `body` as a pretty-printed [`Document`] and a newline.
pub fn write<T: Serialize>(w: &mut dyn Write, body: &T) -> io::Result<()> {
    write_with(w, body, PrettyFormatter::with_indent(b"  "))
}

/// Writes `body` as a [`Document`] on one line and a newline (large documents).
pub fn write_compact<T: Serialize>(w: &mut dyn Write, body: &T) -> io::Result<()> {
    write_with(w, body, serde_json::ser::CompactFormatter)
}

fn write_with<T: Serialize, F: Formatter>(w: &mut dyn Write, body: &T, formatter: F) -> io::Result<()> {
    let mut ser = serde_json::Serializer::with_formatter(&mut *w, NoNegativeZero(formatter));
    Document::new(body).serialize(&mut ser).map_err(io::Error::from)?;
    writeln!(w)
}

/// A JSON value as text in the documents' rules (full precision, no `-0`), one line: for
/// writers that assemble a document by hand (the trajectory listing's fast path).
pub fn to_text<T: Serialize + ?Sized>(value: &T) -> io::Result<String> {
    let mut out = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut out, NoNegativeZero(serde_json::ser::CompactFormatter));
    value.serialize(&mut ser).map_err(io::Error::from)?;
    String::from_utf8(out).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))
}

/// A JSON object with its members in the order written (serde_json's own map sorts its
/// keys): a JSON Lines log's row, or a document's row read back so that the CSV and table
/// forms take their columns from the one JSON shape.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonObject(pub Vec<(String, serde_json::Value)>);

impl JsonObject {
    /// `value` as written by [`to_text`] (full precision, no `-0`), read back in order.
    pub fn of<T: Serialize + ?Sized>(value: &T) -> io::Result<JsonObject> {
        serde_json::from_str(&to_text(value)?).map_err(io::Error::from)
    }
}

impl<'de> serde::Deserialize<'de> for JsonObject {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Members;
        impl<'de> serde::de::Visitor<'de> for Members {
            type Value = JsonObject;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<JsonObject, A::Error> {
                let mut members = Vec::new();
                while let Some(kv) = m.next_entry()? {
                    members.push(kv);
                }
                Ok(JsonObject(members))
            }
        }
        d.deserialize_map(Members)
    }
}

/// The JSON Schema (draft 2020-12) of the [`Document`] whose body is a `T`, titled `title`.
pub fn schema_of<T: JsonSchema>(title: &str) -> serde_json::Value {
    let mut schema = schemars::schema_for!(Document<T>).to_value();
    if let Some(map) = schema.as_object_mut() {
        map.insert("title".into(), serde_json::Value::String(title.into()));
    }
    schema
}

/// A serde_json [`Formatter`] that writes a negative zero as `0.0` and otherwise defers to
/// the formatter it wraps (the other methods are the wrapped formatter's, one for one).
pub struct NoNegativeZero<F>(pub F);

impl<F: Formatter> Formatter for NoNegativeZero<F> {
    fn write_f64<W: ?Sized + Write>(&mut self, writer: &mut W, value: f64) -> io::Result<()> {
        // `+ 0.0` turns -0.0 into 0.0 and leaves every other value as it is.
        self.0.write_f64(writer, value + 0.0)
    }
    fn write_f32<W: ?Sized + Write>(&mut self, writer: &mut W, value: f32) -> io::Result<()> {
        self.0.write_f32(writer, value + 0.0)
    }
    fn begin_array<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.begin_array(writer)
    }
    fn end_array<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.end_array(writer)
    }
    fn begin_array_value<W: ?Sized + Write>(&mut self, writer: &mut W, first: bool) -> io::Result<()> {
        self.0.begin_array_value(writer, first)
    }
    fn end_array_value<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.end_array_value(writer)
    }
    fn begin_object<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.begin_object(writer)
    }
    fn end_object<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.end_object(writer)
    }
    fn begin_object_key<W: ?Sized + Write>(&mut self, writer: &mut W, first: bool) -> io::Result<()> {
        self.0.begin_object_key(writer, first)
    }
    fn end_object_key<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.end_object_key(writer)
    }
    fn begin_object_value<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.begin_object_value(writer)
    }
    fn end_object_value<W: ?Sized + Write>(&mut self, writer: &mut W) -> io::Result<()> {
        self.0.end_object_value(writer)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, JsonSchema)]
    struct Body {
        a_m: f64,
        b: Vec<f64>,
        c: Option<f64>,
    }

    fn text(body: &Body) -> String {
        let mut out = Vec::new();
        write(&mut out, body).unwrap();
        String::from_utf8(out).unwrap()
    }

    #[test]
    fn schema_version_first_full_precision_and_no_negative_zero() {
        let x = 0.1 + 0.2;
        let t = text(&Body {
            a_m: x,
            b: vec![-0.0, -1e-300, f64::NAN],
            c: Some(-0.0),
        });
        let v: serde_json::Value = serde_json::from_str(&t).unwrap();
        assert!(t.trim_start().starts_with("{\n  \"schema_version\": \"1.0\","), "{t}");
        assert_eq!(v["a_m"].as_f64(), Some(x), "{t}");
        assert!(t.contains("0.30000000000000004"), "{t}");
        assert!(!t.contains("-0.0") && !t.contains("-0,"), "{t}");
        assert!(t.contains("-1e-300"), "{t}");
        assert_eq!(v["b"][2], serde_json::Value::Null);
        assert_eq!(to_text(&[-0.0f64, 2.5]).unwrap(), "[0.0,2.5]");
        let o = JsonObject::of(&Body {
            a_m: -0.0,
            b: vec![],
            c: None,
        })
        .unwrap();
        let keys: Vec<&str> = o.0.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["a_m", "b", "c"]);
        assert_eq!(o.0[0].1.as_f64().map(f64::is_sign_negative), Some(false));
    }

    #[test]
    fn the_schema_requires_the_version_and_the_body() {
        let s = schema_of::<Body>("test");
        assert_eq!(s["title"], "test");
        let required: Vec<&str> = s["required"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        for k in ["schema_version", "a_m", "b"] {
            assert!(required.contains(&k), "{s}");
        }
    }
}
