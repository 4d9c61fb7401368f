//! JSON output, written by hand (the tree has no JSON crate): objects keep their fields in
//! the order added and render indented, as `analyze --json` and `transfer --json` print them.

use std::fmt::Write as _;

/// A JSON string literal: quotes, backslashes and control characters escaped.
pub fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for ch in s.chars() {
        match ch {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if u32::from(c) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A JSON number; JSON has no infinities or NaN, so those are `null`.
pub fn json_number(x: f64) -> String {
    if x.is_finite() { format!("{x}") } else { "null".to_string() }
}

/// One JSON object, fields in the order added.
#[derive(Default)]
pub struct Object(Vec<(String, String)>);

impl Object {
    /// Add `key` with `value`, already JSON text.
    pub fn raw(mut self, key: &str, value: String) -> Self {
        self.0.push((key.to_string(), value));
        self
    }
    /// Add `key` with the number `x`.
    pub fn num(self, key: &str, x: f64) -> Self {
        self.raw(key, json_number(x))
    }
    /// Add `key` with an integer (or any value whose text is JSON, e.g. `true`).
    pub fn int(self, key: &str, n: impl std::fmt::Display) -> Self {
        self.raw(key, n.to_string())
    }
    /// Add `key` with the string `s`.
    pub fn str(self, key: &str, s: &str) -> Self {
        self.raw(key, json_string(s))
    }
    /// The object's text, its fields one a line, indented `indent` levels of two spaces.
    pub fn render(&self, indent: usize) -> String {
        if self.0.is_empty() {
            return "{}".into();
        }
        let pad = "  ".repeat(indent + 1);
        let fields: Vec<String> = self.0.iter().map(|(k, v)| format!("{pad}{}: {v}", json_string(k))).collect();
        format!("{{\n{}\n{}}}", fields.join(",\n"), "  ".repeat(indent))
    }
}

/// A JSON array of items already JSON text, one a line, indented `indent` levels.
pub fn json_array(items: Vec<String>, indent: usize) -> String {
    if items.is_empty() {
        return "[]".into();
    }
    let pad = "  ".repeat(indent + 1);
    let items: Vec<String> = items.iter().map(|i| format!("{pad}{i}")).collect();
    format!("[\n{}\n{}]", items.join(",\n"), "  ".repeat(indent))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_strings_and_numbers_are_escaped() {
        assert_eq!(json_string("a\"b\\c\nd\u{1}é"), "\"a\\\"b\\\\c\\nd\\u0001é\"");
        assert_eq!(json_number(0.25), "0.25");
        assert_eq!(json_number(3.0), "3");
        assert_eq!(json_number(f64::NAN), "null");
        let o = Object::default().int("a", 1).str("b", "x").render(0);
        assert_eq!(o, "{\n  \"a\": 1,\n  \"b\": \"x\"\n}");
    }
}
