//! Khepera Simulator 2.0 `.world` import (the format: Olivier Michel's Khepera Simulator 2.0
//! user manual, 1996, and its source, `SRC/world.c` of the KSim 2.0 package).
//!
//! A KSim world is a 1000 x 1000 mm arena with its origin at the top-left and y pointing
//! down the screen. It carries two descriptions of the same scene: an obstacle bitmap
//! (500 x 500 pixels of 2 mm, what KSim's robot actually senses and bumps into) and the
//! object list it was drawn from (bricks, lamps, corks). The two can disagree (a brick
//! added after the last "scan" has no pixels), so obstacles are taken from the bitmap, and
//! the object list is kept only for lights, counts and drawing.
//!
//! Everything is converted to the yaks-rs convention (mm, y up, origin bottom-left,
//! angles counter-clockwise): a KSim point (x, y) becomes (x, 1000 - y), and a KSim brick
//! angle a becomes -a, because KSim bricks turn clockwise on screen.

use super::diagnostic::{Collected, clip_text};
use super::limits::{self, Item};
use super::{
    BoxObstacle, DEFAULT_LIGHT_INTENSITY, Diagnostic, Diagnostics, KsimObject, KsimObjectKind, Light, Origin, Point,
    World,
};

/// Side of the (square) KSim arena, mm.
pub const ARENA_MM: f64 = 1000.0;
/// Side of the (square) obstacle bitmap, pixels.
pub const BITMAP_PX: usize = 500;
/// Side of one bitmap pixel, mm.
pub const MM_PER_PX: f64 = 2.0;

/// Bitmap words per pixel row: 16 words of 32 bits cover 512 pixels, of which the last 12
/// lie outside the arena.
const WORD_COLUMNS: usize = 16;
const BITMAP_WORDS: usize = WORD_COLUMNS * BITMAP_PX;
/// `HAS_OBJECTS`, `KIT_SELECTED`, then a name and an angle for each of the three kit types.
const HEADER_TOKENS: usize = 8;
const KIT_NAMES: [&str; 3] = ["brick", "lamp", "cork"];
/// `TYPE, X, Y, ANGLE, MORE`.
const OBJECT_FIELDS: usize = 5;

const HELP_HEADER: &str = "a KSim world starts with `HAS_OBJECTS,KIT_SELECTED` and then the \
     lines `brick`, angle, `lamp`, angle, `cork`, angle";
const HELP_BITMAP: &str = "the header is followed by 16 x 500 hexadecimal words, each ending with a comma";
const HELP_NO_OBJECTS: &str = "the header's first field (HAS_OBJECTS) is 0, so nothing may \
     follow the bitmap; set it to 1 if this is an object list";
const HELP_OBJECT: &str = "each object is a line `TYPE,X,Y,ANGLE,MORE`; the last one has MORE = 0";
const HELP_MORE: &str = "the last object's fifth field (MORE) must be 0; a world without \
     objects has HAS_OBJECTS = 0";
const HELP_TRAILING: &str = "the object list ends at the first object whose fifth field \
     (MORE) is 0; set it to 1 to continue the list";

/// Parse a KSim 2.0 world file's text.
///
/// Obstacles are the bitmap's set pixels merged into axis-aligned boxes; lamps that are on
/// become lights of intensity 1; the whole object list is kept in [`Origin::Ksim`]. Every
/// problem found is reported, located at the offending token.
pub fn parse(file: &str, text: &str) -> Result<World, Diagnostics> {
    let mut p = Parser { tokens: tokenize(text), errors: Collected::default(), object_places: Vec::new() };
    let has_objects = p.header();
    let pixels = p.bitmap();
    let objects = if has_objects { p.objects() } else { Vec::new() };
    if let (false, Some(&t)) = (has_objects, p.tokens.get(HEADER_TOKENS + BITMAP_WORDS)) {
        let message = format!("unexpected `{}` after the bitmap", clip_text(t.text));
        p.report(t.offset, t.text.len(), message, HELP_NO_OBJECTS);
    }
    if !p.errors.is_empty() {
        return Err(p.errors.into_diagnostics(file, text));
    }

    let mut world = World::empty(ARENA_MM, ARENA_MM);
    world.boxes = merge_boxes(&pixels);
    world.lights = objects
        .iter()
        .filter(|o| o.kind == KsimObjectKind::Lamp)
        .map(|o| Light { position: o.center, intensity: DEFAULT_LIGHT_INTENSITY })
        .collect();
    world.origin = Origin::Ksim { objects };

    // The bitmap's boxes lie in the arena by construction; the object list may not.
    let lamps: Vec<usize> = match &world.origin {
        Origin::Ksim { objects } => {
            objects.iter().enumerate().filter(|(_, o)| o.kind == KsimObjectKind::Lamp).map(|(i, _)| i).collect()
        }
        Origin::Yaks => Vec::new(),
    };
    let mut items = Collected::default();
    for v in limits::check(&world) {
        let object = match v.item {
            Item::KsimObject(i) => Some(i),
            Item::Light(i) => lamps.get(i).copied(),
            _ => None,
        };
        // An object's fields are TYPE, X, Y, ANGLE, MORE; the limits number them the same way.
        let at = object.and_then(|i| p.object_places.get(i)).map(|fields| match v.field {
            Some(f) => fields[f.min(OBJECT_FIELDS - 1)],
            None => (fields[1].0, fields[2].0 + fields[2].1 - fields[1].0),
        });
        let (offset, len) = at.unwrap_or((0, 0));
        items.push(Diagnostic::new(offset, len, v.message).with_help(v.help));
    }
    if !items.is_empty() {
        return Err(items.into_diagnostics(file, text));
    }
    Ok(world)
}

/// One field of the file, with its byte offset for error messages.
#[derive(Debug, Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    offset: usize,
}

impl Token<'_> {
    fn end(&self) -> usize {
        self.offset + self.text.len()
    }
}

/// KSim reads with `fscanf`, so newlines are just separators: split on commas and
/// newlines, trim, and drop empty fields (every word, including the last, ends with a comma).
fn tokenize(text: &str) -> Vec<Token<'_>> {
    let mut tokens = Vec::new();
    let mut start = 0;
    for (i, c) in text.char_indices().chain(std::iter::once((text.len(), ','))) {
        if c != ',' && c != '\n' {
            continue;
        }
        let raw = &text[start..i];
        let trimmed = raw.trim_start();
        let offset = start + (raw.len() - trimmed.len());
        let trimmed = trimmed.trim_end();
        if !trimmed.is_empty() {
            tokens.push(Token { text: trimmed, offset });
        }
        start = i + c.len_utf8();
    }
    tokens
}

struct Parser<'a> {
    tokens: Vec<Token<'a>>,
    errors: Collected,
    /// (offset, length) of the five fields of each object read, in list order.
    object_places: Vec<[(usize, usize); OBJECT_FIELDS]>,
}

impl Parser<'_> {
    /// Where "the file ends here" errors point: just after the last field.
    fn end_offset(&self) -> usize {
        self.tokens.last().map_or(0, Token::end)
    }

    fn report(&mut self, offset: usize, len: usize, message: String, help: &str) {
        self.errors.push(Diagnostic::new(offset, len, message).with_help(help));
    }

    fn error(&mut self, t: Token<'_>, message: String) {
        self.errors.push(Diagnostic::new(t.offset, t.text.len(), message));
    }

    fn integer(&mut self, t: Token<'_>, what: &str) -> Option<i64> {
        let v = t.text.parse::<i64>().ok();
        if v.is_none() {
            self.error(t, format!("expected {what} (an integer), found `{}`", clip_text(t.text)));
        }
        v
    }

    /// KSim scans angles with `%lf`, so fractions are accepted even though it writes integers.
    fn number(&mut self, t: Token<'_>, what: &str) -> Option<f64> {
        let v = t.text.parse::<f64>().ok().filter(|v| v.is_finite());
        if v.is_none() {
            self.error(t, format!("expected {what} (a number), found `{}`", clip_text(t.text)));
        }
        v
    }

    /// Check the header and return `HAS_OBJECTS`. The kit (the GUI's current angle per
    /// object type) is ignored, but its names are checked so that a missing or extra field
    /// is caught here rather than as a shifted bitmap.
    fn header(&mut self) -> bool {
        let n = self.tokens.len().min(HEADER_TOKENS);
        let header: Vec<Token<'_>> = self.tokens[..n].to_vec();
        if n < HEADER_TOKENS {
            let message = format!("the file ends in the header: expected {HEADER_TOKENS} fields, found {n}");
            self.report(self.end_offset(), 0, message, HELP_HEADER);
        }
        let mut has_objects = true;
        if let Some(&t) = header.first() {
            match self.integer(t, "HAS_OBJECTS") {
                Some(0) => has_objects = false,
                Some(1) | None => {}
                Some(_) => self.error(t, format!("expected HAS_OBJECTS 0 or 1, found `{}`", clip_text(t.text))),
            }
        }
        if let Some(&t) = header.get(1) {
            self.integer(t, "KIT_SELECTED");
        }
        for (k, name) in KIT_NAMES.iter().enumerate() {
            if let Some(&t) = header.get(2 + 2 * k)
                && t.text != *name
            {
                self.error(t, format!("expected the kit name `{name}`, found `{}`", clip_text(t.text)));
            }
            if let Some(&t) = header.get(3 + 2 * k) {
                self.number(t, &format!("the kit angle of `{name}`"));
            }
        }
        has_objects
    }

    /// Decode the 8000 bitmap words into `pixels[y * BITMAP_PX + x]` (y down, as in KSim).
    ///
    /// Words are stored column-major: word `k` holds pixels x = 32·(k / 500) + bit,
    /// y = k % 500. Some files were written with a 64-bit `long` and sign-extend words with
    /// bit 31 set to 16 hex digits, so only the low 32 bits count; bits for x >= 500 lie
    /// outside the arena and are ignored. A bad word counts as empty after it is reported.
    fn bitmap(&mut self) -> Vec<bool> {
        let mut pixels = vec![false; BITMAP_PX * BITMAP_PX];
        let available = self.tokens.len().saturating_sub(HEADER_TOKENS).min(BITMAP_WORDS);
        for k in 0..available {
            let t = self.tokens[HEADER_TOKENS + k];
            let Some(word) = self.hex_word(t) else {
                continue;
            };
            let (column, y) = (k / BITMAP_PX, k % BITMAP_PX);
            for bit in 0..32 {
                let x = 32 * column + bit;
                if x < BITMAP_PX && word & (1 << bit) != 0 {
                    pixels[y * BITMAP_PX + x] = true;
                }
            }
        }
        if available < BITMAP_WORDS && self.tokens.len() >= HEADER_TOKENS {
            let message = format!("the bitmap is truncated: expected {BITMAP_WORDS} bitmap words, found {available}");
            self.report(self.end_offset(), 0, message, HELP_BITMAP);
        }
        pixels
    }

    fn hex_word(&mut self, t: Token<'_>) -> Option<u32> {
        if !t.text.bytes().all(|b| b.is_ascii_hexdigit()) {
            self.error(t, format!("expected a bitmap word (hexadecimal digits), found `{}`", clip_text(t.text)));
            return None;
        }
        match u64::from_str_radix(t.text, 16) {
            // Masking is the point: see `bitmap`.
            Ok(v) => Some((v & 0xffff_ffff) as u32),
            Err(_) => {
                self.error(t, format!("bitmap word `{}` is longer than 64 bits", clip_text(t.text)));
                None
            }
        }
    }

    /// Read `TYPE, X, Y, ANGLE, MORE` records up to the first with `MORE = 0`, in file
    /// order, converted to y-up. Records with a bad field are reported and left out.
    fn objects(&mut self) -> Vec<KsimObject> {
        let mut objects = Vec::new();
        let mut i = HEADER_TOKENS + BITMAP_WORDS;
        if i > self.tokens.len() {
            return objects; // The bitmap is already reported as truncated.
        }
        let mut number = 1;
        loop {
            let rest = &self.tokens[i..];
            if rest.is_empty() {
                let message = if number == 1 {
                    "expected the object list after the bitmap, found the end of the file".to_string()
                } else {
                    format!("the object list has no end: object {} has MORE = 1, but the file ends", number - 1)
                };
                self.report(self.end_offset(), 0, message, HELP_MORE);
                break;
            }
            if rest.len() < OBJECT_FIELDS {
                let (first, last) = (rest[0], rest[rest.len() - 1]);
                let message = format!(
                    "object {number} is incomplete: expected {OBJECT_FIELDS} fields \
                     (TYPE,X,Y,ANGLE,MORE), found {}",
                    rest.len()
                );
                self.report(first.offset, last.end() - first.offset, message, HELP_OBJECT);
                i = self.tokens.len(); // Consumed: not "after the last object" as well.
                break;
            }
            let f: [Token<'_>; OBJECT_FIELDS] = [rest[0], rest[1], rest[2], rest[3], rest[4]];
            let kind = self.kind(f[0]);
            let x = self.integer(f[1], "the object's X in mm");
            let y = self.integer(f[2], "the object's Y in mm");
            let angle = self.number(f[3], "the object's angle in degrees");
            let more = self.integer(f[4], "MORE");
            if let (Some(kind), Some(x), Some(y), Some(angle)) = (kind, x, y, angle) {
                self.object_places.push(f.map(|t| (t.offset, t.text.len())));
                objects.push(KsimObject {
                    kind,
                    center: Point::new(x as f64, ARENA_MM - y as f64),
                    // `0.0 - a` rather than `-a`, so that angle 0 stays +0.
                    angle_deg: 0.0 - angle,
                });
            }
            i += OBJECT_FIELDS;
            number += 1;
            match more {
                Some(0) => break,
                Some(1) => {}
                Some(_) => self.error(f[4], format!("expected MORE 0 or 1, found `{}`", clip_text(f[4].text))),
                None => {}
            }
            // After a bad MORE, read on while there is something to read, to report more.
            if more != Some(1) && i == self.tokens.len() {
                break;
            }
        }
        if let Some(&t) = self.tokens.get(i) {
            let message = format!("unexpected `{}` after the last object", clip_text(t.text));
            self.report(t.offset, t.text.len(), message, HELP_TRAILING);
        }
        objects
    }

    fn kind(&mut self, t: Token<'_>) -> Option<KsimObjectKind> {
        let kind = match self.integer(t, "an object type")? {
            0 => KsimObjectKind::Brick,
            1 => KsimObjectKind::Lamp,
            2 => KsimObjectKind::Cork,
            3 => KsimObjectKind::LampOff,
            _ => {
                let message = format!(
                    "unknown object type `{}`: expected 0 (brick), 1 (lamp), 2 (cork) \
                     or 3 (lamp off)",
                    t.text
                );
                self.error(t, message);
                return None;
            }
        };
        Some(kind)
    }
}

/// Merge set pixels (`pixels[y * BITMAP_PX + x]`, y down) into axis-aligned boxes that
/// tile them exactly: each row is cut into maximal runs, and a run with exactly the same
/// ends as one in the row above extends that run's box downwards. Boxes come out ordered
/// by their top row, then left edge.
fn merge_boxes(pixels: &[bool]) -> Vec<BoxObstacle> {
    /// A box being grown: pixel columns `x0..x1`, rows from `top` to the current row.
    #[derive(Clone, Copy)]
    struct Open {
        x0: usize,
        x1: usize,
        top: usize,
    }
    let mut closed: Vec<(Open, usize)> = Vec::new();
    let mut open: Vec<Open> = Vec::new();
    // One extra, empty row closes every box still open at the bottom.
    for y in 0..=BITMAP_PX {
        let row = pixels.get(y * BITMAP_PX..(y + 1) * BITMAP_PX).unwrap_or(&[]);
        let mut above = open.into_iter().peekable();
        let mut next = Vec::new();
        let mut x = 0;
        while x < row.len() {
            if !row[x] {
                x += 1;
                continue;
            }
            let x0 = x;
            while x < row.len() && row[x] {
                x += 1;
            }
            let x1 = x;
            // Runs in a row are sorted and disjoint, so a run above that sorts before this
            // one can match no later run of this row either.
            while let Some(a) = above.next_if(|a| (a.x0, a.x1) < (x0, x1)) {
                closed.push((a, y));
            }
            let top = match above.next_if(|a| (a.x0, a.x1) == (x0, x1)) {
                Some(a) => a.top,
                None => y,
            };
            next.push(Open { x0, x1, top });
        }
        closed.extend(above.map(|a| (a, y)));
        open = next;
    }
    closed.sort_by_key(|(b, _)| (b.top, b.x0));
    closed
        .into_iter()
        .map(|(b, bottom)| {
            // Pixel row y covers KSim y (y-down) 2y..2y+2 mm, i.e. y-up 1000-2y-2..1000-2y.
            let (x0, x1) = (b.x0 as f64 * MM_PER_PX, b.x1 as f64 * MM_PER_PX);
            let (top, bottom) = (b.top as f64 * MM_PER_PX, bottom as f64 * MM_PER_PX);
            BoxObstacle {
                center: Point::new((x0 + x1) / 2.0, ARENA_MM - (top + bottom) / 2.0),
                width_mm: x1 - x0,
                height_mm: bottom - top,
                angle_deg: 0.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_keep_offsets_and_skip_empty_fields() {
        let toks = tokenize("1,1\n brick \n,,ff,\n");
        let got: Vec<_> = toks.iter().map(|t| (t.text, t.offset)).collect();
        assert_eq!(got, [("1", 0), ("1", 2), ("brick", 5), ("ff", 14)]);
    }

    #[test]
    fn boxes_tile_an_l_shape() {
        // Rows 0-1: x 0..3; row 2: x 0..1.
        let mut px = vec![false; BITMAP_PX * BITMAP_PX];
        for (x, y) in [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1), (0, 2)] {
            px[y * BITMAP_PX + x] = true;
        }
        let boxes = merge_boxes(&px);
        assert_eq!(boxes.len(), 2);
        assert_eq!(boxes[0].center, Point::new(3.0, 998.0));
        assert_eq!((boxes[0].width_mm, boxes[0].height_mm), (6.0, 4.0));
        assert_eq!(boxes[1].center, Point::new(1.0, 995.0));
        assert_eq!((boxes[1].width_mm, boxes[1].height_mm), (2.0, 2.0));
    }
}
