//! A small strict JSON parser for the tests of the commands that print JSON (no JSON crate
//! in the tree).

#![allow(dead_code)]

use std::collections::BTreeMap;

/// A JSON value, from a small strict parser (no JSON crate in the tree).
#[derive(Debug, Clone, PartialEq)]
pub enum Json {
    Null,
    Bool(bool),
    Num(f64),
    Str(String),
    Arr(Vec<Json>),
    Obj(BTreeMap<String, Json>),
}

impl Json {
    pub fn get(&self, key: &str) -> &Json {
        match self {
            Json::Obj(m) => m.get(key).unwrap_or_else(|| panic!("no key {key}")),
            _ => panic!("not an object looking for {key}"),
        }
    }
    pub fn num(&self, key: &str) -> f64 {
        match self.get(key) {
            Json::Num(x) => *x,
            v => panic!("{key} is {v:?}"),
        }
    }
    pub fn str(&self, key: &str) -> &str {
        match self.get(key) {
            Json::Str(s) => s,
            v => panic!("{key} is {v:?}"),
        }
    }
    pub fn arr(&self, key: &str) -> &[Json] {
        match self.get(key) {
            Json::Arr(a) => a,
            v => panic!("{key} is {v:?}"),
        }
    }
}

pub fn parse_json(text: &str) -> Json {
    let b = text.as_bytes();
    let mut i = 0;
    let v = value(b, &mut i);
    ws(b, &mut i);
    assert_eq!(i, b.len(), "trailing text at {i}");
    v
}

fn ws(b: &[u8], i: &mut usize) {
    while *i < b.len() && b[*i].is_ascii_whitespace() {
        *i += 1;
    }
}

fn value(b: &[u8], i: &mut usize) -> Json {
    ws(b, i);
    let lit = |i: &mut usize, word: &str, v: Json| {
        assert!(b[*i..].starts_with(word.as_bytes()), "bad literal at {i}");
        *i += word.len();
        v
    };
    match b[*i] {
        b'{' => {
            *i += 1;
            let mut m = BTreeMap::new();
            ws(b, i);
            if b[*i] == b'}' {
                *i += 1;
                return Json::Obj(m);
            }
            loop {
                ws(b, i);
                let Json::Str(k) = value(b, i) else { panic!("key at {i}") };
                ws(b, i);
                assert_eq!(b[*i], b':', "colon at {i}");
                *i += 1;
                let v = value(b, i);
                assert!(m.insert(k.clone(), v).is_none(), "duplicate key {k}");
                ws(b, i);
                *i += 1;
                match b[*i - 1] {
                    b',' => continue,
                    b'}' => return Json::Obj(m),
                    c => panic!("unexpected {} at {i}", c as char),
                }
            }
        }
        b'[' => {
            *i += 1;
            let mut a = Vec::new();
            ws(b, i);
            if b[*i] == b']' {
                *i += 1;
                return Json::Arr(a);
            }
            loop {
                a.push(value(b, i));
                ws(b, i);
                *i += 1;
                match b[*i - 1] {
                    b',' => continue,
                    b']' => return Json::Arr(a),
                    c => panic!("unexpected {} at {i}", c as char),
                }
            }
        }
        b'"' => {
            *i += 1;
            let mut s = String::new();
            loop {
                let c = b[*i];
                *i += 1;
                match c {
                    b'"' => return Json::Str(s),
                    b'\\' => {
                        let e = b[*i];
                        *i += 1;
                        match e {
                            b'"' | b'\\' | b'/' => s.push(e as char),
                            b'n' => s.push('\n'),
                            b't' => s.push('\t'),
                            b'r' => s.push('\r'),
                            b'u' => {
                                let hex = std::str::from_utf8(&b[*i..*i + 4]).expect("hex");
                                s.push(char::from_u32(u32::from_str_radix(hex, 16).expect("hex")).expect("char"));
                                *i += 4;
                            }
                            _ => panic!("bad escape at {i}"),
                        }
                    }
                    c if c < 0x20 => panic!("raw control character at {i}"),
                    _ => {
                        // Copy one UTF-8 character.
                        let start = *i - 1;
                        while *i < b.len() && (b[*i] & 0xC0) == 0x80 {
                            *i += 1;
                        }
                        s.push_str(std::str::from_utf8(&b[start..*i]).expect("utf-8"));
                    }
                }
            }
        }
        b't' => lit(i, "true", Json::Bool(true)),
        b'f' => lit(i, "false", Json::Bool(false)),
        b'n' => lit(i, "null", Json::Null),
        _ => {
            let start = *i;
            while *i < b.len() && matches!(b[*i], b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9') {
                *i += 1;
            }
            let t = std::str::from_utf8(&b[start..*i]).expect("ascii");
            Json::Num(t.parse().unwrap_or_else(|_| panic!("bad number {t:?} at {start}")))
        }
    }
}
