//! A [`Record`] as JSON, and the JSON Schema of its messages, both from the
//! same visit of its fields: what is written and what the channel's schema
//! says cannot drift.
//!
//! - [`Json`] serialises a record through serde (a JSON object, fields in
//!   visit order), without allocating: `serde_json::to_writer(&mut buf,
//!   &Json(&record))` into a reused buffer.
//! - [`schema`] derives the JSON Schema (draft 2020-12) from one instance:
//!   every field required, no others allowed, vectors of the instance's
//!   length, numbers that may be `null` (JSON has no NaN or infinity, and a
//!   faulty sample is logged as it is rather than hidden).
//!
//! ```
//! use forcectl_core::record::{Record, Visitor};
//! use forcectl_log::json::{schema, Json};
//!
//! struct Pose { t: f64, position: [f64; 2] }
//! impl Record<f64> for Pose {
//!     fn visit(&self, v: &mut dyn Visitor<f64>) {
//!         v.real("t", "time, s", self.t);
//!         v.reals("position", "tool position, m", &self.position);
//!     }
//! }
//! let p = Pose { t: 0.5, position: [0.5, f64::NAN] };
//! assert_eq!(serde_json::to_string(&Json(&p)).unwrap(), r#"{"t":0.5,"position":[0.5,null]}"#);
//! let s = schema("forcectl.Pose", "A pose", &p);
//! assert_eq!(s["required"], serde_json::json!(["t", "position"]));
//! assert_eq!(s["properties"]["position"]["maxItems"], 2);
//! ```

use forcectl_core::record::{Record, Visitor};
use serde::ser::{Serialize, SerializeMap, Serializer};
use serde_json::{json, Map, Value};

/// The JSON Schema dialect of every schema written.
pub const DIALECT: &str = "https://json-schema.org/draft/2020-12/schema";

/// A record as a serde value: a JSON object of its fields.
pub struct Json<'a, R: ?Sized>(pub &'a R);

impl<R: Record<f64> + ?Sized> Serialize for Json<'_, R> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(None)?;
        let mut v = Entries {
            map: &mut map,
            error: None,
        };
        self.0.visit(&mut v);
        if let Some(e) = v.error {
            return Err(e);
        }
        map.end()
    }
}

/// Writes each field as a map entry; keeps the first error.
struct Entries<'a, M: SerializeMap> {
    map: &'a mut M,
    error: Option<M::Error>,
}

impl<M: SerializeMap> Entries<'_, M> {
    fn entry<V: Serialize + ?Sized>(&mut self, name: &str, value: &V) {
        if self.error.is_none() {
            if let Err(e) = self.map.serialize_entry(name, value) {
                self.error = Some(e);
            }
        }
    }
}

impl<M: SerializeMap> Visitor<f64> for Entries<'_, M> {
    fn real(&mut self, name: &str, _: &str, value: f64) {
        self.entry(name, &value)
    }
    fn reals(&mut self, name: &str, _: &str, values: &[f64]) {
        self.entry(name, values)
    }
    fn flag(&mut self, name: &str, _: &str, value: bool) {
        self.entry(name, &value)
    }
    fn count(&mut self, name: &str, _: &str, value: u64) {
        self.entry(name, &value)
    }
    fn label(&mut self, name: &str, _: &str, value: &str, _: &[&str]) {
        self.entry(name, value)
    }
    fn labels(&mut self, name: &str, _: &str, values: &[&str]) {
        self.entry(name, values)
    }
    fn text(&mut self, name: &str, _: &str, value: Option<&str>) {
        self.entry(name, &value)
    }
}

/// The JSON Schema of the messages of which `sample` is one: named `name`
/// (the MCAP schema name, e.g. `forcectl.JointState`), described by `title`.
pub fn schema(name: &str, title: &str, sample: &dyn Record<f64>) -> Value {
    let mut s = Schema::default();
    sample.visit(&mut s);
    json!({
        "$schema": DIALECT,
        "$id": name,
        "title": title,
        "type": "object",
        "properties": Value::Object(s.properties),
        "required": s.required,
        "additionalProperties": false,
    })
}

#[derive(Default)]
struct Schema {
    properties: Map<String, Value>,
    required: Vec<String>,
}

impl Schema {
    fn add(&mut self, name: &str, doc: &str, mut property: Value) {
        property["description"] = Value::from(doc);
        self.properties.insert(name.to_string(), property);
        self.required.push(name.to_string());
    }
}

fn number() -> Value {
    json!({ "type": ["number", "null"] })
}

impl Visitor<f64> for Schema {
    fn real(&mut self, name: &str, doc: &str, _: f64) {
        self.add(name, doc, number())
    }
    fn reals(&mut self, name: &str, doc: &str, values: &[f64]) {
        let n = values.len();
        let p = json!({ "type": "array", "items": number(), "minItems": n, "maxItems": n });
        self.add(name, doc, p)
    }
    fn flag(&mut self, name: &str, doc: &str, _: bool) {
        self.add(name, doc, json!({ "type": "boolean" }))
    }
    fn count(&mut self, name: &str, doc: &str, _: u64) {
        self.add(name, doc, json!({ "type": "integer", "minimum": 0 }))
    }
    fn label(&mut self, name: &str, doc: &str, _: &str, choices: &[&str]) {
        let p = if choices.is_empty() {
            json!({ "type": "string" })
        } else {
            json!({ "type": "string", "enum": choices })
        };
        self.add(name, doc, p)
    }
    fn labels(&mut self, name: &str, doc: &str, values: &[&str]) {
        let n = values.len();
        let p =
            json!({ "type": "array", "items": { "type": "string" }, "minItems": n, "maxItems": n });
        self.add(name, doc, p)
    }
    fn text(&mut self, name: &str, doc: &str, _: Option<&str>) {
        self.add(name, doc, json!({ "type": ["string", "null"] }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct All {
        x: f64,
        v: [f64; 3],
        ok: bool,
        n: u64,
        status: &'static str,
        names: [&'static str; 2],
        why: Option<&'static str>,
    }

    impl Record<f64> for All {
        fn visit(&self, v: &mut dyn Visitor<f64>) {
            v.real("x", "a real, m", self.x);
            v.reals("v", "a vector, N", &self.v);
            v.flag("ok", "a flag", self.ok);
            v.count("n", "a count", self.n);
            v.label(
                "status",
                "one of two",
                self.status,
                &["optimal", "infeasible"],
            );
            v.labels("names", "joint names", &self.names);
            v.text("why", "free text", self.why);
        }
    }

    #[test]
    fn json_and_schema_of_every_kind_of_field() {
        let a = All {
            x: f64::INFINITY,
            v: [1.0, -0.0, 1e-300],
            ok: true,
            n: u64::MAX,
            status: "optimal",
            names: ["j1", "j2"],
            why: None,
        };
        let text = serde_json::to_string(&Json(&a)).unwrap();
        assert_eq!(
            text,
            r#"{"x":null,"v":[1.0,-0.0,1e-300],"ok":true,"n":18446744073709551615,"status":"optimal","names":["j1","j2"],"why":null}"#
        );
        let s = schema("forcectl.All", "all kinds", &a);
        assert_eq!(s["$id"], "forcectl.All");
        assert_eq!(s["additionalProperties"], false);
        assert_eq!(s["properties"]["x"]["description"], "a real, m");
        assert_eq!(
            s["properties"]["status"]["enum"],
            json!(["optimal", "infeasible"])
        );
        assert_eq!(s["properties"]["names"]["minItems"], 2);
        assert_eq!(s["properties"]["why"]["type"], json!(["string", "null"]));
        assert_eq!(s["required"].as_array().unwrap().len(), 7);
    }
}
