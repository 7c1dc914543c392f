//! The `powerbond` command-line tool.
fn main() {
    println!("powerbond");
}
