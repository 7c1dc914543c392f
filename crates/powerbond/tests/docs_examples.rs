//! The examples of docs/model-format.md must stay true: every ```toml block is a model
//! that loads and compiles, every ```toml-error block fails (with a model or compile
//! error, the kind the command-line tool reports with exit code 2) with the text of its
//! `# expect: ...` line.

use powerbond::compile::{compile, CompileOptions};
use std::path::PathBuf;

const DOC: &str = "docs/model-format.md";

/// A fenced block: its info string, first line number (of the content) and text.
struct Block {
    info: String,
    line: usize,
    text: String,
}

fn doc_text() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(DOC);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Every fenced code block of a Markdown text (``` fences at the start of a line).
fn blocks(md: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut cur: Option<Block> = None;
    for (i, line) in md.lines().enumerate() {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix("```") {
            match cur.take() {
                None => {
                    cur = Some(Block {
                        info: rest.trim().to_string(),
                        line: i + 2,
                        text: String::new(),
                    })
                }
                Some(b) => out.push(b),
            }
        } else if let Some(b) = cur.as_mut() {
            b.text.push_str(line);
            b.text.push('\n');
        }
    }
    assert!(cur.is_none(), "{DOC}: unclosed code block");
    out
}

/// Load and compile a model text; the error message on failure.
fn load_and_compile(text: &str) -> Result<(), String> {
    let model = powerbond::model::load_str(DOC, text).map_err(|e| e.to_string())?;
    compile(&model, &CompileOptions::default()).map_err(|e| e.to_string())?;
    Ok(())
}

#[test]
fn every_toml_block_loads_and_compiles() {
    let md = doc_text();
    let all = blocks(&md);
    let good: Vec<&Block> = all.iter().filter(|b| b.info == "toml").collect();
    assert!(
        good.len() >= 8,
        "expected the doc to have several toml examples, found {}",
        good.len()
    );
    let mut failures = Vec::new();
    for b in &good {
        if let Err(e) = load_and_compile(&b.text) {
            failures.push(format!("block at {DOC}:{}: {e}", b.line));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_toml_error_block_fails_as_expected() {
    let md = doc_text();
    let all = blocks(&md);
    let bad: Vec<&Block> = all.iter().filter(|b| b.info == "toml-error").collect();
    assert!(
        bad.len() >= 5,
        "expected several toml-error examples, found {}",
        bad.len()
    );
    let mut failures = Vec::new();
    for b in &bad {
        let expect = b
            .text
            .lines()
            .find_map(|l| l.trim().strip_prefix("# expect:"))
            .map(str::trim)
            .unwrap_or_else(|| panic!("block at {DOC}:{} has no '# expect:' line", b.line));
        assert!(
            !expect.is_empty(),
            "block at {DOC}:{}: empty expect",
            b.line
        );
        match load_and_compile(&b.text) {
            Ok(()) => failures.push(format!(
                "block at {DOC}:{} loaded and compiled, expected an error containing '{expect}'",
                b.line
            )),
            Err(e) if !e.contains(expect) => failures.push(format!(
                "block at {DOC}:{}: error '{e}' does not contain '{expect}'",
                b.line
            )),
            Err(_) => {}
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn blocks_are_found() {
    let md = "text\n```toml\na = 1\n```\n\n```toml-error\n# expect: x\n```\n";
    let b = blocks(md);
    assert_eq!(b.len(), 2);
    assert_eq!(b[0].info, "toml");
    assert_eq!(b[0].line, 3);
    assert_eq!(b[0].text, "a = 1\n");
    assert_eq!(b[1].info, "toml-error");
}
