//! Character sets: GB2312 as enumerable data, and the user's `--charset` choice.
//!
//! GB2312 is 6763 hanzi (rows 0xB0–0xF7) and 682 symbols (rows 0xA1–0xA9). The table in
//! `data/gb2312.txt` was decoded with a strict GB2312 codec (`scripts/gen-gb2312.py`), in code
//! order. Two symbol cells are mapped to different code points by different fonts: 0xA1A4 (U+30FB
//! KATAKANA MIDDLE DOT or U+00B7 MIDDLE DOT) and 0xA1AA (U+2015 HORIZONTAL BAR or U+2014 EM DASH);
//! [`Entry::resolve`] takes whichever one a font has.

use crate::error::{Error, Result};
use std::path::Path;

const TABLE: &str = include_str!("../data/gb2312.txt");

/// Code points that stand for the same GB2312 cell in different fonts: (canonical, alternate).
pub const ALTERNATES: [(char, char); 2] = [('\u{30FB}', '\u{00B7}'), ('\u{2015}', '\u{2014}')];

/// What a character is, for the pipeline: a hanzi has a stroke template, a symbol does not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Class {
    Hanzi,
    Symbol,
    Other,
}

/// One character of a charset, with the code points a font may use for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Entry {
    /// The code point as the GB2312 table decodes it.
    pub ch: char,
    pub class: Class,
}

impl Entry {
    /// The code points a font may map this character to, preferred first.
    pub fn candidates(&self) -> impl Iterator<Item = char> {
        let alt = ALTERNATES
            .iter()
            .find(|(c, a)| *c == self.ch || *a == self.ch)
            .map(|(c, a)| if *c == self.ch { *a } else { *c });
        std::iter::once(self.ch).chain(alt)
    }

    /// The first candidate code point for which `has` is true.
    pub fn resolve(&self, has: impl Fn(char) -> bool) -> Option<char> {
        self.candidates().find(|&c| has(c))
    }
}

fn table() -> (&'static str, &'static str) {
    let mut lines = TABLE.lines();
    (lines.next().unwrap_or(""), lines.next().unwrap_or(""))
}

/// The 682 GB2312 symbols in code order.
pub fn gb2312_symbols() -> impl Iterator<Item = char> {
    table().0.chars()
}

/// The 6763 GB2312 hanzi in code order.
pub fn gb2312_hanzi() -> impl Iterator<Item = char> {
    table().1.chars()
}

/// Whether `ch` is one of the GB2312 hanzi (the characters that have stroke templates).
pub fn is_gb2312_hanzi(ch: char) -> bool {
    // The hanzi are all in the CJK Unified Ideographs block; the table is sorted by GB code, not
    // by code point, so look up in a lazily built sorted copy.
    static SORTED: std::sync::OnceLock<Vec<char>> = std::sync::OnceLock::new();
    SORTED
        .get_or_init(|| {
            let mut v: Vec<char> = gb2312_hanzi().collect();
            v.sort_unstable();
            v
        })
        .binary_search(&ch)
        .is_ok()
}

fn classify(ch: char) -> Class {
    if is_gb2312_hanzi(ch) {
        Class::Hanzi
    } else if gb2312_symbols().any(|s| s == ch)
        || ALTERNATES.iter().any(|(c, a)| *c == ch || *a == ch)
    {
        Class::Symbol
    } else {
        Class::Other
    }
}

/// An ordered set of characters to process, without duplicates.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Charset {
    pub entries: Vec<Entry>,
}

impl Charset {
    /// Symbols first, then hanzi, both in GB2312 code order (7445 entries).
    pub fn gb2312() -> Self {
        Self::from_chars(gb2312_symbols().chain(gb2312_hanzi()))
    }
    pub fn gb2312_hanzi() -> Self {
        Self::from_chars(gb2312_hanzi())
    }
    pub fn gb2312_symbols() -> Self {
        Self::from_chars(gb2312_symbols())
    }

    /// The given characters in order, duplicates and control characters dropped.
    pub fn from_chars(chars: impl IntoIterator<Item = char>) -> Self {
        let mut seen = std::collections::HashSet::new();
        let entries = chars
            .into_iter()
            .filter(|c| !c.is_control() && seen.insert(*c))
            .map(|ch| Entry {
                ch,
                class: classify(ch),
            })
            .collect();
        Charset { entries }
    }

    /// Parses a `--charset` value: `gb2312`, `gb2312-hanzi`, `gb2312-symbols`, `chars:STRING`
    /// or `file:PATH` (a UTF-8 text file; every non-space character counts).
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = |reason: &str| Error::Charset {
            spec: spec.to_string(),
            reason: reason.to_string(),
        };
        let set = match spec {
            "gb2312" => Self::gb2312(),
            "gb2312-hanzi" => Self::gb2312_hanzi(),
            "gb2312-symbols" => Self::gb2312_symbols(),
            _ => {
                if let Some(s) = spec.strip_prefix("chars:") {
                    Self::from_chars(s.chars().filter(|c| !c.is_whitespace()))
                } else if let Some(p) = spec.strip_prefix("file:") {
                    let text = std::fs::read_to_string(Path::new(p))
                        .map_err(|e| bad(&format!("cannot read {p}: {e}")))?;
                    Self::from_chars(text.chars().filter(|c| !c.is_whitespace()))
                } else {
                    return Err(bad("unknown charset"));
                }
            }
        };
        if set.entries.is_empty() {
            return Err(bad("it holds no characters"));
        }
        Ok(set)
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gb2312_has_the_standard_counts() {
        assert_eq!(gb2312_hanzi().count(), 6763);
        assert_eq!(gb2312_symbols().count(), 682);
        assert_eq!(Charset::gb2312().len(), 7445);
        assert_eq!(gb2312_hanzi().next(), Some('啊'));
        assert_eq!(gb2312_hanzi().last(), Some('齄'));
        assert!(gb2312_hanzi().all(|c| ('\u{4E00}'..='\u{9FFF}').contains(&c)));
    }

    #[test]
    fn alternates_resolve_to_what_the_font_has() {
        let e = Charset::from_chars(['\u{30FB}']).entries[0];
        assert_eq!(e.class, Class::Symbol);
        assert_eq!(e.resolve(|c| c == '\u{00B7}'), Some('\u{00B7}'));
        assert_eq!(
            e.resolve(|c| c == '\u{30FB}' || c == '\u{00B7}'),
            Some('\u{30FB}')
        );
        assert_eq!(e.resolve(|_| false), None);
        let dash = Charset::from_chars(['\u{2014}']).entries[0];
        assert_eq!(dash.resolve(|c| c == '\u{2015}'), Some('\u{2015}'));
    }

    #[test]
    fn parse_charsets() {
        assert_eq!(Charset::parse("gb2312-hanzi").unwrap().len(), 6763);
        let s = Charset::parse("chars:永 国永a").unwrap();
        let chars: Vec<char> = s.entries.iter().map(|e| e.ch).collect();
        assert_eq!(chars, ['永', '国', 'a']);
        assert_eq!(s.entries[2].class, Class::Other);
        assert!(Charset::parse("big5").is_err());
        assert!(Charset::parse("chars:").is_err());
        assert!(Charset::parse("file:/nonexistent/zimorph").is_err());
    }
}
