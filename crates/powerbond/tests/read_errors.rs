//! Reading a model file: a file that cannot be read is an I/O error, bytes that are not
//! UTF-8 an encoding error, and only text that is not valid TOML a syntax error; each
//! names its place.

use powerbond::model::{load, read_model_file, text_of, ErrorKind};
use std::path::PathBuf;

/// A fresh directory of this test process under the system's temporary directory.
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "powerbond-read-errors-{}-{tag}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).expect("temporary directory");
    d
}

#[test]
fn a_missing_file_is_an_io_error_at_the_file() {
    let path = temp_dir("missing").join("no_such_model.toml");
    let e = read_model_file(&path).expect_err("the file does not exist");
    assert_eq!(e.kind, ErrorKind::Io, "{e}");
    assert_eq!(e.loc.file, path.display().to_string());
    assert_eq!((e.loc.line, e.loc.col), (0, 0));
    assert!(e.message.contains("cannot read the file"), "{e}");
    // load goes through the same reader.
    assert_eq!(load(&path).expect_err("missing").kind, ErrorKind::Io);
}

#[test]
fn a_directory_is_an_io_error() {
    let dir = temp_dir("dir");
    let e = read_model_file(&dir).expect_err("a directory is not a model file");
    assert_eq!(e.kind, ErrorKind::Io, "{e}");
}

#[test]
fn bytes_that_are_not_utf8_are_an_encoding_error_at_the_first_bad_byte() {
    // Line 2, after 9 good characters: the bad byte is column 10.
    let bytes = b"[model]\nname = \"a\xff\"\n";
    let e = text_of("bin.toml", bytes).expect_err("0xff is not UTF-8");
    assert_eq!(e.kind, ErrorKind::Encoding, "{e}");
    assert_eq!(
        (e.loc.file.as_str(), e.loc.line, e.loc.col),
        ("bin.toml", 2, 10)
    );

    let path = temp_dir("binary").join("binary.toml");
    std::fs::write(&path, bytes).expect("write the file");
    let e = read_model_file(&path).expect_err("not UTF-8");
    assert_eq!(e.kind, ErrorKind::Encoding, "{e}");
    assert_eq!((e.loc.line, e.loc.col), (2, 10));
}

#[test]
fn text_that_is_not_toml_is_still_a_syntax_error() {
    let path = temp_dir("syntax").join("broken.toml");
    std::fs::write(&path, "[model\nname = 1\n").expect("write the file");
    let e = read_model_file(&path).expect_err("not TOML");
    assert_eq!(e.kind, ErrorKind::Syntax, "{e}");
    assert_eq!(e.loc.line, 1, "{e}");
}
