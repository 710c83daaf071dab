//! Results as text tables, JSON and CSV, with units in every key and header, each naming
//! the model and input that produced it.

pub mod diagnosis;
pub mod dynamics;
pub mod frequencies;
pub mod load_sharing;
pub mod modes;
pub mod pairs;
pub mod response;
pub mod signals;

use epicycle_core::model::Model;

pub use modes::{modes_csv, modes_json, modes_table, rotating_csv, rotating_json, rotating_table};

/// Output formats of the commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// A readable table.
    Table,
    /// JSON.
    Json,
    /// CSV.
    Csv,
}

/// What produced a result: named in every output.
#[derive(Debug, Clone)]
pub struct Provenance {
    /// The gearbox's name.
    pub gearbox: String,
    /// Where it came from.
    pub source: String,
    /// The model that ran.
    pub model: String,
    /// The model's description.
    pub model_description: String,
}

impl Provenance {
    /// The comment line every CSV starts with: version, what it is, gearbox, source, model.
    pub fn csv_header(&self, kind: &str) -> String {
        format!(
            "# epicycle {} {kind}; gearbox: {}; source: {}; model: {}\n",
            env!("CARGO_PKG_VERSION"),
            self.gearbox,
            self.source,
            self.model
        )
    }

    /// The lines every table starts with: version and what it is, gearbox and source, model
    /// and its description.
    pub fn table_title(&self, kind: &str) -> String {
        format!(
            "epicycle {} - {kind}\ngearbox: {} ({})\nmodel:   {} - {}\n",
            env!("CARGO_PKG_VERSION"),
            self.gearbox,
            self.source,
            self.model,
            self.model_description
        )
    }

    /// A JSON document: the provenance keys (`epicycle_version`, `gearbox`, `source`,
    /// `model`, `model_description`) and then the object `fields`.
    pub fn document(&self, fields: serde_json::Value) -> serde_json::Value {
        let mut m = serde_json::Map::new();
        m.insert("epicycle_version".into(), env!("CARGO_PKG_VERSION").into());
        m.insert("gearbox".into(), self.gearbox.clone().into());
        m.insert("source".into(), self.source.clone().into());
        m.insert("model".into(), self.model.clone().into());
        m.insert(
            "model_description".into(),
            self.model_description.clone().into(),
        );
        if let serde_json::Value::Object(f) = fields {
            m.extend(f);
        }
        serde_json::Value::Object(m)
    }

    /// Provenance of a model built from a loaded gearbox.
    pub fn new(gearbox: &str, source: &str, model: &Model) -> Self {
        Provenance {
            gearbox: gearbox.into(),
            source: source.into(),
            model: model.kind.name().into(),
            model_description: model.kind.description().into(),
        }
    }
}

/// Quotes a CSV field when needed.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
