//! A tiny SVG writer: elements, escaped attributes and text, compact numbers.
//!
//! Hand-written rather than a crate: the pictures need a dozen element kinds, and owning the
//! output means equal inputs give equal bytes (the tests and committed figures rely on it).

use std::fmt::Write as _;

/// A number as SVG wants it: at most two decimals (a hundredth of a pixel is invisible), no
/// trailing zeros, no `-0`, and `0` for anything not finite so a bad value cannot break the
/// document.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "0".into();
    }
    let mut s = format!("{v:.2}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".into() } else { s }
}

/// Escape text for XML content and attribute values (both quote kinds, so either is safe).
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            // Control characters other than tab and newlines are not allowed in XML 1.0.
            c if c.is_control() && !matches!(c, '\t' | '\n' | '\r') => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// An SVG document being written, one element per line.
#[derive(Debug)]
pub struct Svg {
    buf: String,
    open: Vec<&'static str>,
}

impl Svg {
    /// Start a document of `width_px` x `height_px` (the viewBox is the same, in pixels).
    ///
    /// `standalone` adds the XML declaration and the SVG namespace, which a `.svg` file needs;
    /// an SVG inlined in HTML must not carry them (the namespace is a URL, and the replay page
    /// promises to contain none).
    pub fn new(width_px: f64, height_px: f64, standalone: bool) -> Self {
        let (w, h) = (num(width_px), num(height_px));
        let mut buf = String::new();
        if standalone {
            buf.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
            let _ = writeln!(
                buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">"
            );
        } else {
            let _ =
                writeln!(buf, "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\">");
        }
        Self { buf, open: vec!["svg"] }
    }

    fn start_tag(&mut self, tag: &str, attrs: &[(&str, String)]) {
        for _ in 0..self.open.len() {
            self.buf.push(' ');
        }
        self.buf.push('<');
        self.buf.push_str(tag);
        for (k, v) in attrs {
            let _ = write!(self.buf, " {k}=\"{}\"", escape(v));
        }
    }

    /// An element without children: `<tag a="v" .../>`.
    pub fn leaf(&mut self, tag: &str, attrs: &[(&str, String)]) {
        self.start_tag(tag, attrs);
        self.buf.push_str("/>\n");
    }

    /// An element with text content (escaped): `<tag ...>text</tag>`.
    pub fn text(&mut self, tag: &str, attrs: &[(&str, String)], text: &str) {
        self.start_tag(tag, attrs);
        let _ = writeln!(self.buf, ">{}</{tag}>", escape(text));
    }

    /// Open an element whose children follow; close it with [`Svg::close`].
    pub fn open(&mut self, tag: &'static str, attrs: &[(&str, String)]) {
        self.start_tag(tag, attrs);
        self.buf.push_str(">\n");
        self.open.push(tag);
    }

    /// Close the innermost open element.
    pub fn close(&mut self) {
        if self.open.len() > 1
            && let Some(tag) = self.open.pop()
        {
            for _ in 0..self.open.len() {
                self.buf.push(' ');
            }
            let _ = writeln!(self.buf, "</{tag}>");
        }
    }

    /// A `<title>` child, which viewers show as a tooltip: used to name things in the picture.
    pub fn title(&mut self, text: &str) {
        self.text("title", &[], text);
    }

    /// Close every open element and return the document.
    pub fn finish(mut self) -> String {
        while self.open.len() > 1 {
            self.close();
        }
        self.buf.push_str("</svg>\n");
        self.buf
    }
}

/// Attribute list helper: `attrs!["x" => 1.0, "class" => "wall"]` builds `[(&str, String)]`,
/// numbers through [`num`], everything else through `Display`.
macro_rules! attrs {
    ($($k:expr => $v:expr),* $(,)?) => {
        [$(($k, $crate::render::svg::AttrValue::attr(&$v))),*]
    };
}
pub(crate) use attrs;

/// How a value becomes an attribute string: numbers compactly, text as it is.
pub trait AttrValue {
    /// The attribute text (unescaped; the writer escapes).
    fn attr(&self) -> String;
}

impl AttrValue for f64 {
    fn attr(&self) -> String {
        num(*self)
    }
}

impl AttrValue for usize {
    fn attr(&self) -> String {
        self.to_string()
    }
}

impl AttrValue for &str {
    fn attr(&self) -> String {
        (*self).to_string()
    }
}

impl AttrValue for String {
    fn attr(&self) -> String {
        self.clone()
    }
}

/// Points as a `points` attribute (`x,y x,y ...`) for `<polygon>` and `<polyline>`.
pub fn points(ps: &[(f64, f64)]) -> String {
    ps.iter().map(|&(x, y)| format!("{},{}", num(x), num(y))).collect::<Vec<_>>().join(" ")
}

/// A path through `ps` (`M x y L x y ...`), dropping points that repeat the previous one
/// (a stopped robot adds nothing to its path).
pub fn path_data(ps: impl IntoIterator<Item = (f64, f64)>) -> String {
    let mut d = String::new();
    let mut last: Option<(String, String)> = None;
    for (x, y) in ps {
        let p = (num(x), num(y));
        if last.as_ref() == Some(&p) {
            continue;
        }
        let _ = write!(d, "{}{} {}", if last.is_none() { "M" } else { " L" }, p.0, p.1);
        last = Some(p);
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_compact_and_safe() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(1.234), "1.23");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(f64::NAN), "0");
        assert_eq!(num(120.0), "120");
    }

    #[test]
    fn text_and_attributes_are_escaped() {
        assert_eq!(escape("a<b & \"c\" 'd'"), "a&lt;b &amp; &quot;c&quot; &#39;d&#39;");
        assert_eq!(escape("x\u{1}y"), "x\u{FFFD}y");
        let mut s = Svg::new(10.0, 20.0, true);
        s.text("text", &attrs!["x" => 1.0, "class" => "a\"b"], "<&>");
        let doc = s.finish();
        assert!(doc.contains("<text x=\"1\" class=\"a&quot;b\">&lt;&amp;&gt;</text>"), "{doc}");
    }

    #[test]
    fn paths_skip_repeated_points() {
        assert_eq!(path_data([(0.0, 0.0), (0.0, 0.0), (1.0, 2.0)]), "M0 0 L1 2");
        assert_eq!(path_data(std::iter::empty()), "");
    }
}
