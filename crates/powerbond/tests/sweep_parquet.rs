//! Sweep tables as Parquet (docs/sweeps.md, "Parquet"): a sweep of the mass-spring-damper
//! example (examples/sweeps/msd-damping.toml, four damping values, one of them a
//! negative damping the build refuses) written as Parquet and read back with the parquet
//! crate's reader, and with pandas and pyarrow when `target/pyenv` has them: every cell is
//! the CSV table's (numbers bit for bit, empty cells as nulls), the units are in the
//! file's metadata and (for pyarrow) on each field.

use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use powerbond::experiment;
use powerbond::sweep::table::Table;
use powerbond::sweep::{Sweep, SweepRunOptions, SweepSpec};
use std::path::Path;

fn root() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn parquet_table_reads_back_as_the_csv_table() {
    let path = root().join("examples/sweeps/msd-damping.toml");
    let mut list = experiment::from_path(&path).expect("the experiment reads");
    let (ex, source) = list.pop().expect("one experiment");
    let text = std::fs::read_to_string(&path).expect("the file");
    let sw = Sweep::new(SweepSpec {
        vary: vec!["b=4,8,-16,16".into()],
        ..SweepSpec::new(&ex, source.as_ref(), &text)
    })
    .expect("the sweep plans");
    let out = sw
        .run(&SweepRunOptions::default(), &mut |_| {})
        .expect("the sweep runs");
    assert_eq!(out.failed, 1, "{}", out.table);
    let t = Table::parse(&out.table, "sweep.csv".as_ref()).expect("the table parses");
    let bytes = powerbond::sweep::parquet::to_parquet(&t).expect("the Parquet table");
    let dir = tempfile::tempdir().expect("a folder");
    let file = dir.path().join("sweep.parquet");
    std::fs::write(&file, &bytes).expect("written");

    let r = SerializedFileReader::new(std::fs::File::open(&file).expect("opens")).expect("reads");
    let md = r.metadata().file_metadata();
    assert_eq!(md.num_rows(), 4);
    let kv = md.key_value_metadata().expect("metadata");
    let get = |k: &str| kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
    assert_eq!(get("unit:b").as_deref(), Some("kg/s"), "{kv:?}");
    assert_eq!(
        get("unit:overshoot_percent(x)").as_deref(),
        Some("%"),
        "{kv:?}"
    );
    assert!(get("powerbond:header").is_some_and(|h| h.contains(&sw.id)));
    let rows: Vec<_> = r
        .get_row_iter(None)
        .expect("rows")
        .map(|r| r.expect("a row"))
        .collect();
    assert_eq!(rows.len(), t.rows.len());
    let metrics = t.metrics();
    for (i, row) in rows.iter().enumerate() {
        let cols: Vec<(&String, &Field)> = row.get_column_iter().collect();
        assert_eq!(cols.len(), t.columns.len());
        for ((name, field), c) in cols.iter().zip(&t.columns) {
            assert_eq!(*name, c);
            let text = &t.column_text(c)[i];
            match field {
                Field::Long(n) => assert_eq!(n.to_string(), *text, "{c} {i}"),
                Field::Double(x) => {
                    assert_eq!(x.to_bits(), t.column(c)[i].to_bits(), "{c} {i}")
                }
                Field::Null => assert!(text.is_empty(), "{c} {i}: '{text}'"),
                Field::Str(s) => assert_eq!(s, text, "{c} {i}"),
                f => panic!("{c} {i}: {f:?}"),
            }
        }
        // the failed run (b < 0) has null metrics; the others a number
        let k = t
            .columns
            .iter()
            .position(|c| *c == metrics[0])
            .expect("a metric");
        assert_eq!(matches!(cols[k].1, Field::Null), i == 2, "row {i}");
    }

    // pandas and pyarrow, when the project's Python environment has them
    let py = root().join("target/pyenv/bin/python");
    let has = py.exists()
        && std::process::Command::new(&py)
            .args(["-c", "import pandas, pyarrow"])
            .status()
            .is_ok_and(|s| s.success());
    if !has {
        eprintln!(
            "sweep_parquet: pandas check skipped: {} with pandas and pyarrow not found",
            py.display()
        );
        return;
    }
    let csv = dir.path().join("sweep.csv");
    std::fs::write(&csv, &out.table).expect("written");
    let script = r##"
import sys, math, pandas as pd, pyarrow.parquet as pq
p = pd.read_parquet(sys.argv[1]); c = pd.read_csv(sys.argv[2], comment="#", keep_default_na=False)
assert list(p.columns) == list(c.columns), (list(p.columns), list(c.columns))
for col in p.columns:
    for a, b in zip(p[col], c[col]):
        if isinstance(a, float):
            b = float(b) if b != "" else float("nan")
            assert (math.isnan(a) and math.isnan(b)) or a == b, (col, a, b)
        elif a is None:
            assert b == "", (col, b)
        else:
            assert str(a) == str(b), (col, a, b)
s = pq.read_schema(sys.argv[1])
assert s.metadata[b"unit:b"] == b"kg/s"
# the units on the fields themselves (Arrow field metadata, from ARROW:schema)
assert s.field("b").metadata == {b"unit": b"kg/s"}, s.field("b").metadata
assert s.field("overshoot_percent(x)").metadata == {b"unit": b"%"}
assert not s.field("status").metadata
assert str(s.field("run").type) == "int64" and str(s.field("b").type) == "double"
print("pandas ok")
"##;
    let o = std::process::Command::new(&py)
        .args(["-c", script])
        .arg(&file)
        .arg(&csv)
        .output()
        .expect("python runs");
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}
