//! Escaping untrusted text (names and strings from model, experiment and table files)
//! for where it goes: the terminal, CSV fields, SVG/XML text, Graphviz DOT strings and
//! comments, LaTeX text. One place, so every front-end and format escapes alike.
//!
//! Control characters (C0 `\u{0}`..`\u{1f}`, DEL, C1 `\u{80}`..`\u{9f}`) are written as
//! visible escapes (`\x1b`, `\n`, `\u{85}`), so an ESC sequence in a model name cannot
//! drive the terminal and a newline cannot break out of a comment or a field.

use std::borrow::Cow;

/// Whether `c` is written as an escape by [`terminal`].
fn is_control(c: char) -> bool {
    c.is_control()
}

/// Push the visible escape of a control character.
fn push_escape(out: &mut String, c: char) {
    use std::fmt::Write as _;
    match c {
        '\n' => out.push_str("\\n"),
        '\r' => out.push_str("\\r"),
        '\t' => out.push_str("\\t"),
        c if (c as u32) < 0x80 => {
            let _ = write!(out, "\\x{:02x}", c as u32);
        }
        c => {
            let _ = write!(out, "\\u{{{:x}}}", c as u32);
        }
    }
}

/// `s` with every control character written as a visible escape: for any untrusted
/// text printed to a terminal (names in `check`, error messages, warnings).
pub fn terminal(s: &str) -> Cow<'_, str> {
    if !s.chars().any(is_control) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_control(c) {
            push_escape(&mut out, c);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// [`terminal`] keeping line breaks and tabs: for a block of text printed whole (a
/// table, a report, an error message of several lines) whose layout uses them.
pub fn terminal_text(s: &str) -> Cow<'_, str> {
    let esc = |c: char| is_control(c) && c != '\n' && c != '\t';
    if !s.chars().any(esc) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if esc(c) {
            push_escape(&mut out, c);
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// A CSV field (RFC 4180): quoted when it holds a comma, a quote, a line break, a `#`
/// (a comment mark for readers such as `pandas.read_csv(comment="#")`), a space at
/// either end, or is empty-looking; quotes doubled. Other control characters are
/// written as visible escapes.
pub fn csv_field(s: &str) -> Cow<'_, str> {
    let s = if s.chars().any(|c| is_control(c) && c != '\n' && c != '\r') {
        let mut out = String::with_capacity(s.len() + 8);
        for c in s.chars() {
            if is_control(c) && c != '\n' && c != '\r' {
                push_escape(&mut out, c);
            } else {
                out.push(c);
            }
        }
        Cow::Owned(out)
    } else {
        Cow::Borrowed(s)
    };
    let needs = s.contains([',', '"', '\n', '\r', '#']) || s.starts_with(' ') || s.ends_with(' ');
    if needs {
        Cow::Owned(format!("\"{}\"", s.replace('"', "\"\"")))
    } else {
        s
    }
}

/// Text for XML/SVG content or an attribute value: `& < > " '` as entities, control
/// characters (not allowed in XML 1.0, except tab and line breaks) as visible escapes.
pub fn xml_text(s: &str) -> Cow<'_, str> {
    if !s
        .chars()
        .any(|c| matches!(c, '&' | '<' | '>' | '"' | '\'') || is_control(c))
    {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 16);
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if is_control(c) => push_escape(&mut out, c),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// The body of a double-quoted DOT string (without the quotes): `"` and `\` escaped,
/// control characters as visible escapes (a newline becomes the two characters `\n`,
/// which DOT shows as a line break in a label).
pub fn dot_string(s: &str) -> Cow<'_, str> {
    if !s.chars().any(|c| c == '"' || c == '\\' || is_control(c)) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if is_control(c) => push_escape(&mut out, c),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// Text for a `/* ... */` or `//` comment of DOT (or C): control characters escaped
/// (no line break ends a `//` comment) and `*/` broken up (`* /`).
pub fn comment(s: &str) -> String {
    terminal(s).replace("*/", "* /")
}

/// Text in LaTeX: the special characters `\ { } # $ % & _ ^ ~` as commands, control
/// characters as visible escapes (spelt with `\textbackslash{}`).
pub fn latex_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\textbackslash{}"),
            '{' | '}' | '#' | '$' | '%' | '&' | '_' => {
                out.push('\\');
                out.push(c)
            }
            '^' => out.push_str("\\textasciicircum{}"),
            '~' => out.push_str("\\textasciitilde{}"),
            c if is_control(c) => {
                let mut e = String::new();
                push_escape(&mut e, c);
                out.push_str(
                    &e.replace('\\', "\\textbackslash{}")
                        .replace('{', "\\{")
                        .replace('}', "\\}"),
                );
            }
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const NASTY: &str = "a\u{1b}[31mred\u{1b}[0m\nb\"<&>--\\,\u{85}#";

    #[test]
    fn no_control_character_survives_any_escape() {
        for out in [
            terminal(NASTY).into_owned(),
            xml_text(NASTY).into_owned(),
            dot_string(NASTY).into_owned(),
            comment(NASTY),
            latex_text(NASTY),
        ] {
            assert!(!out.chars().any(char::is_control), "{out:?}");
        }
        assert_eq!(
            terminal(NASTY),
            "a\\x1b[31mred\\x1b[0m\\nb\"<&>--\\,\\u{85}#"
        );
        assert_eq!(terminal("plain p_A"), "plain p_A");
    }

    #[test]
    fn xml_and_dot_escape_their_specials() {
        assert_eq!(xml_text("a<b&c>\"'"), "a&lt;b&amp;c&gt;&quot;&apos;");
        assert_eq!(dot_string("say \"hi\"\\"), "say \\\"hi\\\"\\\\");
        assert_eq!(comment("x */ y\nz"), "x * / y\\nz");
    }

    #[test]
    fn csv_fields_quote_and_read_back() {
        for s in [
            "plain",
            "a,b",
            "say \"hi\"",
            "two\nlines",
            "# not a comment",
            " pad",
        ] {
            let f = csv_field(s);
            let back = crate::sim::csv::split_fields(&f);
            assert_eq!(back, [s], "{f}");
        }
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("esc\u{1b}"), "esc\\x1b");
    }

    #[test]
    fn latex_specials_become_commands() {
        assert_eq!(latex_text("a_b$c"), "a\\_b\\$c");
        assert_eq!(latex_text("\\x"), "\\textbackslash{}x");
    }
}
