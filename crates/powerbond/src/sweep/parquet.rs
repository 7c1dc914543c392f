//! Sweep tables as Apache Parquet (`powerbond sweep --table-format parquet`), for tables
//! of millions of rows in pandas, polars or DuckDB.
//!
//! One column per column of the CSV table ([`super::table::columns`]), in its order and
//! with its name: `run` as a 64-bit integer, the varied parameters and the metrics as
//! doubles (null where the CSV cell is empty: a failed or interrupted run), `status`, the
//! `_pass` columns, `all_pass` and `message` as UTF-8 strings. Parquet's writer in the
//! `parquet` crate has no per-column metadata, so the units are in the file's key-value
//! metadata: `unit:COLUMN` = the SI unit of each varied parameter ("-" when
//! dimensionless) and of each metric whose unit is known, beside `powerbond:header`
//! (the CSV table's `#` lines: the sweep id, the experiment, the `--vary` specs, the
//! seed, the shard), and on each field as Arrow field metadata `unit` (in the
//! `ARROW:schema` entry that Arrow readers take the schema from, see
//! [`super::arrow_schema`]): `pq.read_schema(f).field("M_L").metadata[b"unit"]`. One row group, no compression (the `parquet` dependency is built
//! without codecs).

use super::arrow_schema::{base64, schema_message, ArrowField, ArrowType};
use super::table::Table;
use super::SweepError;
use parquet::basic::{LogicalType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::sync::Arc;

/// What a column of the table holds.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Kind {
    /// `run`.
    Index,
    /// A varied parameter or a metric.
    Number,
    /// `status`, `_pass`, `all_pass`, `message`.
    Text,
}

/// The kind of each column of `t`.
fn kinds(t: &Table) -> Vec<Kind> {
    let n_params = t.params().len();
    t.columns
        .iter()
        .enumerate()
        .map(|(k, c)| {
            if k == 0 {
                Kind::Index
            } else if k <= n_params {
                Kind::Number
            } else if k == n_params + 1 || c.ends_with("_pass") || c == "message" {
                Kind::Text
            } else {
                Kind::Number
            }
        })
        .collect()
}

fn pq_err(e: parquet::errors::ParquetError) -> SweepError {
    SweepError::invalid(format!("writing the Parquet table: {e}"))
}

/// The sweep table `t` (as [`Table::parse`] reads the CSV text) as the bytes of a
/// Parquet file. A number cell that does not read as a number is an error naming the
/// run and the column.
pub fn to_parquet(t: &Table) -> Result<Vec<u8>, SweepError> {
    let kinds = kinds(t);
    let cells: Vec<Vec<String>> = t
        .rows
        .iter()
        .map(|(_, l)| super::table::split_csv(l))
        .collect();
    let mut fields = Vec::with_capacity(t.columns.len());
    for (c, k) in t.columns.iter().zip(&kinds) {
        let b = match k {
            Kind::Index => Type::primitive_type_builder(c, Physical::INT64)
                .with_repetition(Repetition::REQUIRED),
            Kind::Number => Type::primitive_type_builder(c, Physical::DOUBLE)
                .with_repetition(Repetition::OPTIONAL),
            Kind::Text => Type::primitive_type_builder(c, Physical::BYTE_ARRAY)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(Some(LogicalType::String)),
        };
        fields.push(Arc::new(b.build().map_err(pq_err)?));
    }
    let schema = Arc::new(
        Type::group_type_builder("sweep")
            .with_fields(fields)
            .build()
            .map_err(pq_err)?,
    );
    let params = t.params();
    let mut kv = vec![KeyValue::new(
        "powerbond:header".to_string(),
        t.header.concat(),
    )];
    let mut units: Vec<Option<String>> = vec![None; t.columns.len()];
    for p in &params {
        let u = t.unit(p);
        if let Some(k) = t.columns.iter().position(|c| c == p) {
            units[k] = Some(u.clone());
        }
        kv.push(KeyValue::new(format!("unit:{p}"), u));
    }
    for m in t.metrics() {
        let u = t.metric_unit(&m);
        if !u.is_empty() {
            if let Some(k) = t.columns.iter().position(|c| *c == m) {
                units[k] = Some(u.clone());
            }
            kv.push(KeyValue::new(format!("unit:{m}"), u));
        }
    }
    // the same units on the fields themselves, for Arrow readers (pandas, polars)
    let arrow_fields: Vec<ArrowField<'_>> = t
        .columns
        .iter()
        .zip(&kinds)
        .zip(&units)
        .map(|((c, k), u)| ArrowField {
            name: c,
            ty: match k {
                Kind::Index => ArrowType::Int64,
                Kind::Number => ArrowType::Float64,
                Kind::Text => ArrowType::Utf8,
            },
            nullable: *k != Kind::Index,
            unit: u.as_deref(),
        })
        .collect();
    let pairs: Vec<(&str, &str)> = kv
        .iter()
        .map(|e| (e.key.as_str(), e.value.as_deref().unwrap_or("")))
        .collect();
    let arrow = base64(&schema_message(&arrow_fields, &pairs));
    kv.push(KeyValue::new("ARROW:schema".to_string(), arrow));
    let props = Arc::new(
        WriterProperties::builder()
            .set_key_value_metadata(Some(kv))
            .build(),
    );
    let mut w = SerializedFileWriter::new(Vec::new(), schema, props).map_err(pq_err)?;
    let mut rg = w.next_row_group().map_err(pq_err)?;
    let mut k = 0;
    while let Some(mut col) = rg.next_column().map_err(pq_err)? {
        let cell = |r: usize| cells[r].get(k).map(String::as_str).unwrap_or("");
        match kinds[k] {
            Kind::Index => {
                let v: Vec<i64> = t.rows.iter().map(|(i, _)| *i as i64).collect();
                col.typed::<Int64Type>()
                    .write_batch(&v, None, None)
                    .map_err(pq_err)?;
            }
            Kind::Number => {
                let mut v = Vec::with_capacity(cells.len());
                let mut def = Vec::with_capacity(cells.len());
                for r in 0..cells.len() {
                    let s = cell(r);
                    if s.is_empty() {
                        def.push(0);
                    } else {
                        let x: f64 = s.parse().map_err(|_| {
                            SweepError::invalid(format!(
                                "run {}, column {}: '{s}' is not a number",
                                t.rows[r].0, t.columns[k]
                            ))
                        })?;
                        v.push(x);
                        def.push(1);
                    }
                }
                col.typed::<DoubleType>()
                    .write_batch(&v, Some(&def), None)
                    .map_err(pq_err)?;
            }
            Kind::Text => {
                let v: Vec<ByteArray> = (0..cells.len()).map(|r| cell(r).into()).collect();
                let def = vec![1i16; v.len()];
                col.typed::<ByteArrayType>()
                    .write_batch(&v, Some(&def), None)
                    .map_err(pq_err)?;
            }
        }
        col.close().map_err(pq_err)?;
        k += 1;
    }
    rg.close().map_err(pq_err)?;
    w.into_inner().map_err(pq_err)
}

/// Read back a sweep table written by [`to_parquet`] (a shard's `sweep-shard-I-of-N.parquet`
/// for `powerbond merge`): the `#` header lines from the file's `powerbond:header`
/// metadata, the columns from its schema, each row as the CSV line the sweep wrote
/// (numbers as Rust's `Display` writes them, the shortest form that reads back to the
/// same bits, as the sweep's CSV cells are; nulls as empty cells), checked as
/// [`Table::parse`] checks a CSV table. `name` names the
/// file in messages.
pub fn read_parquet(file: std::fs::File, name: &std::path::Path) -> Result<Table, SweepError> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let place = name.display();
    let bad = |e: parquet::errors::ParquetError| {
        SweepError::invalid(format!("{place}: not a Parquet sweep table: {e}"))
    };
    let r = SerializedFileReader::new(file).map_err(bad)?;
    let md = r.metadata().file_metadata();
    let header = md
        .key_value_metadata()
        .and_then(|kv| kv.iter().find(|e| e.key == "powerbond:header"))
        .and_then(|e| e.value.clone())
        .ok_or_else(|| {
            SweepError::invalid(format!(
                "{place}: no 'powerbond:header' metadata: not a sweep table written by powerbond"
            ))
        })?;
    let columns: Vec<String> = md
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    let mut text = header;
    if !text.is_empty() && !text.ends_with('\n') {
        text.push('\n');
    }
    let line = |cells: &[String]| cells.join(",");
    let names: Vec<String> = columns.iter().map(|c| super::table::field(c)).collect();
    text.push_str(&line(&names));
    text.push('\n');
    for row in r.get_row_iter(None).map_err(bad)? {
        let row = row.map_err(bad)?;
        let mut cells = Vec::with_capacity(columns.len());
        for (_, f) in row.get_column_iter() {
            cells.push(match f {
                Field::Null => String::new(),
                Field::Long(i) => i.to_string(),
                Field::Double(x) => format!("{x}"),
                Field::Str(s) => super::table::field(s),
                other => {
                    return Err(SweepError::invalid(format!(
                        "{place}: a cell of an unexpected type ({other:?}): not a sweep table written by powerbond"
                    )))
                }
            });
        }
        text.push_str(&line(&cells));
        text.push('\n');
    }
    Table::parse(&text, name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    const TABLE: &str = "# powerbond sweep table (docs/sweeps.md)
# sweep_id: 0123456789abcdef
# runs: 3
# units: M_L=kg
# metric_units: final(x)=m
# shard: all
run,M_L,status,final(x),final(x)_pass,all_pass,message
0,500.5,ok,0.0125,PASS,PASS,
1,-0.000001,failed,,,FAIL,\"C.C is -1, it must be positive\"
2,1e300,ok,NaN,FAIL,FAIL,
";

    /// Every cell read back from the Parquet bytes is the CSV cell: numbers bit for bit,
    /// empty number cells as nulls, texts unquoted; the units are in the metadata.
    #[test]
    fn read_back_equals_the_csv() {
        let t = Table::parse(TABLE, "sweep.csv".as_ref()).unwrap();
        let bytes = to_parquet(&t).unwrap();
        let mut f = tempfile::tempfile().unwrap();
        std::io::Write::write_all(&mut f, &bytes).unwrap();
        let r = SerializedFileReader::new(f).unwrap();
        let md = r.metadata().file_metadata();
        assert_eq!(md.num_rows(), 3);
        let kv = md.key_value_metadata().unwrap();
        let get = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
        assert_eq!(get("unit:M_L").as_deref(), Some("kg"));
        assert_eq!(get("unit:final(x)").as_deref(), Some("m"));
        assert!(get("powerbond:header")
            .unwrap()
            .contains("0123456789abcdef"));
        let rows: Vec<_> = r.get_row_iter(None).unwrap().map(|r| r.unwrap()).collect();
        assert_eq!(rows.len(), 3);
        for (i, row) in rows.iter().enumerate() {
            let cols: Vec<(&String, &Field)> = row.get_column_iter().collect();
            let names: Vec<&str> = cols.iter().map(|(n, _)| n.as_str()).collect();
            assert_eq!(
                names,
                t.columns.iter().map(String::as_str).collect::<Vec<_>>()
            );
            assert_eq!(*cols[0].1, Field::Long(i as i64));
            for name in ["M_L", "final(x)"] {
                let k = t.columns.iter().position(|c| c == name).unwrap();
                let csv = t.column(name)[i];
                match cols[k].1 {
                    Field::Double(x) => assert_eq!(x.to_bits(), csv.to_bits(), "{name} {i}"),
                    Field::Null => assert!(t.column_text(name)[i].is_empty(), "{name} {i}"),
                    f => panic!("{name} {i}: {f:?}"),
                }
            }
            for name in ["status", "final(x)_pass", "all_pass", "message"] {
                let k = t.columns.iter().position(|c| c == name).unwrap();
                assert_eq!(
                    *cols[k].1,
                    Field::Str(t.column_text(name)[i].clone()),
                    "{name} {i}"
                );
            }
        }
    }
}
