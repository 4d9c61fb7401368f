//! JSON output of `analyze --json` and `transfer --json`, through `serde_json`: an object's
//! fields print in the order written (its `preserve_order` feature), indented two spaces,
//! NaN and infinities as `null` (JSON has not them), and a whole number as an integer
//! (`40`, not `40.0`) whether it was measured as one or not.

use serde_json::{Number, Value};

/// A report as printed: `value` indented, one field a line, and a final newline.
pub fn report(value: &Value) -> String {
    let mut value = value.clone();
    whole_numbers_as_integers(&mut value);
    // A `Value` always serializes (its map keys are strings).
    let mut out = serde_json::to_string_pretty(&value).expect("a JSON value serializes");
    out.push('\n');
    out
}

/// Every float in `v` that is a whole number (and exactly an `i64`) made an integer.
fn whole_numbers_as_integers(v: &mut Value) {
    match v {
        Value::Number(n) => {
            if let Some(x) = n.as_f64().filter(|x| n.is_f64() && x.fract() == 0.0 && x.abs() < 2f64.powi(53)) {
                *n = Number::from(x as i64);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(whole_numbers_as_integers),
        Value::Object(fields) => fields.values_mut().for_each(whole_numbers_as_integers),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn reports_keep_their_order_and_write_no_nan() {
        let r = report(&json!({"b": "x\"\n", "a": 1, "n": f64::NAN, "l": [1.0, 2.5, -3e20], "e": []}));
        assert_eq!(
            r,
            "{\n  \"b\": \"x\\\"\\n\",\n  \"a\": 1,\n  \"n\": null,\n  \"l\": [\n    1,\n    2.5,\n    -3e+20\n  ],\n  \"e\": []\n}\n"
        );
    }
}
