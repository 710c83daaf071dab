//! The Parquet files of a study: one flat table, one row per variant, the input values,
//! the status, the outputs (lists as Parquet LIST columns) and the provenance.

use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{Type, TypePtr};

use crate::analyses::{Kind, Out, OutputColumn};
use crate::variant::{Cell, Parameter};
use crate::Row;

/// The key of the study hash in each file's key-value metadata.
pub const HASH_KEY: &str = "epicycle.study_hash";
/// The key of the rows' first variant.
pub const FIRST_KEY: &str = "epicycle.first_variant";

/// A column of the file, as the writer fills it.
enum Column {
    Int(Vec<Option<i64>>),
    Float(Vec<Option<f64>>),
    Flag(Vec<Option<bool>>),
    Text(Vec<Option<String>>),
    FloatList(Vec<Option<Vec<f64>>>),
}

fn leaf(name: &str, physical: Physical, required: bool, logical: Option<LogicalType>) -> TypePtr {
    Arc::new(
        Type::primitive_type_builder(name, physical)
            .with_repetition(if required {
                Repetition::REQUIRED
            } else {
                Repetition::OPTIONAL
            })
            .with_logical_type(logical)
            .build()
            .expect("a primitive column of a supported type"),
    )
}

/// `optional group name (LIST) { repeated group list { required double element; } }`.
fn float_list(name: &str) -> TypePtr {
    let element = leaf("element", Physical::DOUBLE, true, None);
    let list = Type::group_type_builder("list")
        .with_repetition(Repetition::REPEATED)
        .with_fields(vec![element])
        .build()
        .expect("the LIST's repeated group");
    Arc::new(
        Type::group_type_builder(name)
            .with_repetition(Repetition::OPTIONAL)
            .with_logical_type(Some(LogicalType::List))
            .with_fields(vec![Arc::new(list)])
            .build()
            .expect("a LIST column"),
    )
}

fn string() -> Option<LogicalType> {
    Some(LogicalType::String)
}

/// The schema and the filled columns of `rows`.
fn table(
    parameters: &[Parameter],
    outputs: &[OutputColumn],
    rows: &[Row],
    hash: &str,
    seed: u64,
) -> (Vec<TypePtr>, Vec<Column>) {
    let mut fields = Vec::new();
    let mut cols = Vec::new();
    let int = |f: &dyn Fn(&Row) -> Option<i64>| Column::Int(rows.iter().map(f).collect());
    let text = |f: &dyn Fn(&Row) -> Option<String>| Column::Text(rows.iter().map(f).collect());
    fields.push(leaf("variant", Physical::INT64, true, None));
    cols.push(int(&|r| Some(r.variant as i64)));
    fields.push(leaf("grid_point", Physical::INT64, true, None));
    cols.push(int(&|r| Some(r.grid_point as i64)));
    fields.push(leaf("draw", Physical::INT64, true, None));
    cols.push(int(&|r| Some(r.draw as i64)));
    for (k, p) in parameters.iter().enumerate() {
        let values = rows.iter().map(|r| p.column_value(&r.cells[k]));
        let (field, col) = match rows
            .first()
            .map(|r| &r.cells[k])
            .unwrap_or(&p.representative())
        {
            Cell::Number(_) => (
                leaf(&p.field, Physical::DOUBLE, true, None),
                Column::Float(
                    values
                        .map(|c| match c {
                            Cell::Number(x) => Some(x),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
            Cell::Integer(_) => (
                leaf(&p.field, Physical::INT64, true, None),
                Column::Int(
                    values
                        .map(|c| match c {
                            Cell::Integer(n) => Some(n),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
            Cell::Text(_) => (
                leaf(&p.field, Physical::BYTE_ARRAY, true, string()),
                Column::Text(
                    values
                        .map(|c| match c {
                            Cell::Text(s) => Some(s),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
            Cell::Flag(_) => (
                leaf(&p.field, Physical::BOOLEAN, true, None),
                Column::Flag(
                    values
                        .map(|c| match c {
                            Cell::Flag(b) => Some(b),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
        };
        fields.push(field);
        cols.push(col);
    }
    fields.push(leaf("status", Physical::BYTE_ARRAY, true, string()));
    cols.push(text(&|r| {
        Some(if r.outputs.is_ok() { "ok" } else { "failed" }.to_string())
    }));
    fields.push(leaf("error", Physical::BYTE_ARRAY, false, string()));
    cols.push(text(&|r| r.outputs.as_ref().err().cloned()));
    fields.push(leaf("warnings", Physical::BYTE_ARRAY, false, string()));
    cols.push(text(&|r| {
        (!r.warnings.is_empty()).then(|| r.warnings.join("; "))
    }));
    for (j, c) in outputs.iter().enumerate() {
        let get = |r: &Row| r.outputs.as_ref().ok().map(|o| o[j].clone());
        let (field, col) = match c.kind {
            Kind::Float => (
                leaf(c.name, Physical::DOUBLE, false, None),
                Column::Float(
                    rows.iter()
                        .map(|r| match get(r) {
                            Some(Out::Float(x)) => Some(x),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
            Kind::Integer => (
                leaf(c.name, Physical::INT64, false, None),
                Column::Int(
                    rows.iter()
                        .map(|r| match get(r) {
                            Some(Out::Integer(n)) => Some(n),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
            Kind::Flag => (
                leaf(c.name, Physical::BOOLEAN, false, None),
                Column::Flag(
                    rows.iter()
                        .map(|r| match get(r) {
                            Some(Out::Flag(b)) => Some(b),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
            Kind::Text => (
                leaf(c.name, Physical::BYTE_ARRAY, false, string()),
                Column::Text(
                    rows.iter()
                        .map(|r| match get(r) {
                            Some(Out::Text(t)) => Some(t),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
            Kind::FloatList => (
                float_list(c.name),
                Column::FloatList(
                    rows.iter()
                        .map(|r| match get(r) {
                            Some(Out::FloatList(v)) => Some(v),
                            _ => None,
                        })
                        .collect(),
                ),
            ),
        };
        fields.push(field);
        cols.push(col);
    }
    fields.push(leaf(
        "epicycle_version",
        Physical::BYTE_ARRAY,
        true,
        string(),
    ));
    cols.push(text(&|_| Some(env!("CARGO_PKG_VERSION").to_string())));
    fields.push(leaf("study_hash", Physical::BYTE_ARRAY, true, string()));
    cols.push(text(&|_| Some(hash.to_string())));
    fields.push(leaf("seed", Physical::INT64, true, None));
    cols.push(int(&|_| Some(seed as i64)));
    (fields, cols)
}

/// Definition levels and values of an optional (or required) flat column.
fn levels<T: Clone>(v: &[Option<T>]) -> (Vec<T>, Vec<i16>) {
    let def = v.iter().map(|x| i16::from(x.is_some())).collect();
    (v.iter().flatten().cloned().collect(), def)
}

/// Writes `rows` to `path` (whole or not at all: [`crate::write_whole`]).
///
/// # Errors
/// The writer's or the file system's message.
pub fn write(
    path: &Path,
    parameters: &[Parameter],
    outputs: &[OutputColumn],
    rows: &[Row],
    hash: &str,
    seed: u64,
    metadata: &[(String, String)],
) -> Result<(), String> {
    let (fields, cols) = table(parameters, outputs, rows, hash, seed);
    let schema = Arc::new(
        Type::group_type_builder("epicycle_study")
            .with_fields(fields.clone())
            .build()
            .map_err(|e| e.to_string())?,
    );
    let props = Arc::new(
        WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("epicycle {}", env!("CARGO_PKG_VERSION")))
            .build(),
    );
    crate::write_whole(path, |file| {
        let mut w = SerializedFileWriter::new(file, schema, props).map_err(|e| e.to_string())?;
        let err = |e: parquet::errors::ParquetError| e.to_string();
        {
            let mut rg = w.next_row_group().map_err(err)?;
            let mut cols = cols.into_iter();
            while let Some(mut cw) = rg.next_column().map_err(err)? {
                let f = &fields[fields.len() - cols.len()];
                let required = f.get_basic_info().repetition() == Repetition::REQUIRED;
                let col = cols
                    .next()
                    .ok_or("more columns in the schema than filled")?;
                let def = |d: Vec<i16>| if required { None } else { Some(d) };
                match col {
                    Column::Int(v) => {
                        let (x, d) = levels(&v);
                        cw.typed::<Int64Type>()
                            .write_batch(&x, def(d).as_deref(), None)
                            .map_err(err)?;
                    }
                    Column::Float(v) => {
                        let (x, d) = levels(&v);
                        cw.typed::<DoubleType>()
                            .write_batch(&x, def(d).as_deref(), None)
                            .map_err(err)?;
                    }
                    Column::Flag(v) => {
                        let (x, d) = levels(&v);
                        cw.typed::<BoolType>()
                            .write_batch(&x, def(d).as_deref(), None)
                            .map_err(err)?;
                    }
                    Column::Text(v) => {
                        let (x, d) = levels(&v);
                        let x: Vec<ByteArray> = x
                            .into_iter()
                            .map(|s| ByteArray::from(s.into_bytes()))
                            .collect();
                        cw.typed::<ByteArrayType>()
                            .write_batch(&x, def(d).as_deref(), None)
                            .map_err(err)?;
                    }
                    Column::FloatList(v) => {
                        // Levels of `optional group (LIST) { repeated group list { required
                        // double element } }`: a null list 0, an empty one 1, an element 2;
                        // repetition 0 starts a row, 1 continues its list.
                        let (mut x, mut d, mut r) = (Vec::new(), Vec::new(), Vec::new());
                        for row in &v {
                            match row {
                                None => {
                                    d.push(0);
                                    r.push(0);
                                }
                                Some(list) if list.is_empty() => {
                                    d.push(1);
                                    r.push(0);
                                }
                                Some(list) => {
                                    for (i, &e) in list.iter().enumerate() {
                                        x.push(e);
                                        d.push(2);
                                        r.push(i16::from(i > 0));
                                    }
                                }
                            }
                        }
                        cw.typed::<DoubleType>()
                            .write_batch(&x, Some(&d), Some(&r))
                            .map_err(err)?;
                    }
                }
                cw.close().map_err(err)?;
            }
            rg.close().map_err(err)?;
        }
        w.append_key_value_metadata(KeyValue::new(HASH_KEY.to_string(), hash.to_string()));
        for (k, v) in metadata {
            w.append_key_value_metadata(KeyValue::new(k.clone(), v.clone()));
        }
        w.close().map_err(err)?;
        Ok(())
    })
}

/// The study hash and row count of a whole Parquet file (`None`: unreadable or not ours).
pub fn footer(path: &Path) -> Option<(String, i64)> {
    let file = File::open(path).ok()?;
    let r = SerializedFileReader::new(file).ok()?;
    let meta = r.metadata().file_metadata();
    let hash = meta
        .key_value_metadata()?
        .iter()
        .find(|kv| kv.key == HASH_KEY)?
        .value
        .clone()?;
    Some((hash, meta.num_rows()))
}
