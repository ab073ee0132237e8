//! The libFAUDES token stream (`TokenReader` / `Token::Read` of libFAUDES 2.34), as the `.gen`
//! reader sees it: markup (`<Name a="v">`, `</Name>`, `<Name/>`), strings (bare, `"quoted"`,
//! `'quoted'`, `<![CDATA[...]]>`), numbers, options (`+C+`) and binary strings (`=...=`).
//!
//! The classification follows libFAUDES's, because the reader's decisions depend on it: a bare
//! word is a number when libFAUDES 2.34 says so (decimal, `0x` hexadecimal, `true` / `false`,
//! `inf`; a decimal fraction is the integer of its integral part, a negative number a float), a
//! quoted word never is.
//! An empty element `<Name/>` is a begin token followed by its end token. XML comments, `<!...>`
//! declarations and `<?...?>` instructions are skipped.

use std::borrow::Cow;

use crate::error::{DesError, Result};

/// What a bare word means as a number (libFAUDES `Token::InterpretNumber`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Number {
    /// Not a number: a name.
    None,
    /// A decimal integer, or `inf`, or a decimal fraction (its integral part): libFAUDES's
    /// `Integer`.
    Int(u64),
    /// A `0x` hexadecimal integer: `Integer16` (event flags as a bit mask).
    Hex(u64),
    /// `true` / `false`: `Boolean` (an integer 1 / 0).
    Bool(u64),
    /// A negative number: `Float`.
    Float,
}

/// One token, borrowing from the text where it can.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum Tok<'a> {
    /// `<Name attr="value" ...>` (an empty element also yields an [`Tok::End`] right after).
    Begin {
        name: &'a str,
        attrs: Vec<(&'a str, Cow<'a, str>)>,
    },
    /// `</Name>`.
    End(&'a str),
    /// A string: bare (`number` says whether libFAUDES reads it as a number), or quoted.
    Word { text: Cow<'a, str>, number: Number },
    /// An option `+value+`.
    Option(Cow<'a, str>),
    /// A binary string `=...=` (libFAUDES's base64 data; never meaningful in a generator).
    Binary,
}

impl Tok<'_> {
    /// libFAUDES's `IsString()`: words, options and binary strings.
    pub(super) fn is_string(&self) -> bool {
        matches!(self, Tok::Word { .. } | Tok::Option(_) | Tok::Binary)
    }

    /// libFAUDES's `IsInteger()`: decimal, hexadecimal and boolean words.
    pub(super) fn integer(&self) -> Option<u64> {
        match self {
            Tok::Word {
                number: Number::Int(i) | Number::Hex(i) | Number::Bool(i),
                ..
            } => Some(*i),
            _ => None,
        }
    }

    /// libFAUDES's `StringValue()`: the text of a word, the value of an option.
    pub(super) fn string_value(&self) -> &str {
        match self {
            Tok::Word { text, .. } | Tok::Option(text) => text,
            Tok::Begin { name, .. } | Tok::End(name) => name,
            Tok::Binary => "",
        }
    }

    /// Whether libFAUDES's `AttributeVoid::Skip` stops at this token: a name or decimal integer
    /// (the next element), an end tag, or `<Consecutive>`.
    pub(super) fn ends_attributes(&self) -> bool {
        match self {
            Tok::Word { number, .. } => matches!(number, Number::None | Number::Int(_)),
            Tok::End(_) => true,
            Tok::Begin { name, .. } => *name == "Consecutive",
            Tok::Option(_) | Tok::Binary => false,
        }
    }

    /// The token as it reads in an error message.
    pub(super) fn describe(&self) -> String {
        match self {
            Tok::Begin { name, .. } => format!("<{name}>"),
            Tok::End(name) => format!("</{name}>"),
            Tok::Word { text, .. } => format!("'{text}'"),
            Tok::Option(v) => format!("'+{v}+'"),
            Tok::Binary => "a binary string".to_string(),
        }
    }
}

/// A format error at `line`.
pub(super) fn format_err(line: usize, message: impl Into<String>) -> DesError {
    DesError::Format {
        line: Some(line),
        message: message.into(),
    }
}

/// Splits the text into tokens on demand (files of millions of transitions are read without
/// materializing their tokens), with 1-based line numbers.
pub(super) struct Lexer<'a> {
    text: &'a str,
    i: usize,
    line: usize,
    /// The end token of an empty element just returned as a begin token.
    pending_end: Option<(&'a str, usize)>,
}

fn is_blank_or_control(c: u8) -> bool {
    c == b' ' || c == b'\t' || c.is_ascii_control()
}

impl<'a> Lexer<'a> {
    /// A lexer at the start of `text`.
    pub(super) fn new(text: &'a str) -> Self {
        Self {
            text,
            i: 0,
            line: 1,
            pending_end: None,
        }
    }

    /// The unread text (for size estimates).
    pub(super) fn rest(&self) -> &'a str {
        &self.text[self.i..]
    }

    /// The last line of the file, for errors at its end.
    pub(super) fn eof_line(&self) -> usize {
        if self.text.ends_with('\n') && self.line > 1 {
            self.line - 1
        } else {
            self.line
        }
    }

    /// Skips character data up to the next `<` (libFAUDES's `ReadCharacterData` while it looks
    /// for the end of a section): a `<` or `>` inside a `%` comment is an error there.
    /// Returns the first word skipped outside comments, if any, with its line.
    pub(super) fn skip_character_data(&mut self) -> Result<Option<(&'a str, usize)>> {
        if self.pending_end.is_some() {
            return Ok(None);
        }
        let bytes = self.text.as_bytes();
        let start = self.i;
        let start_line = self.line;
        let mut comment = false;
        while let Some(&c) = bytes.get(self.i) {
            if comment && (c == b'<' || c == b'>') {
                return Err(format_err(self.line, "'<' or '>' in a '%' comment"));
            }
            if c == b'<' {
                break;
            }
            if c == b'%' {
                comment = true;
            }
            if c == b'\n' {
                self.line += 1;
                comment = false;
            }
            self.i += 1;
        }
        let skipped = &self.text[start..self.i];
        Ok(skipped.lines().enumerate().find_map(|(k, l)| {
            let before_comment = l.split('%').next().unwrap_or("");
            before_comment
                .split_whitespace()
                .next()
                .map(|w| (w, start_line + k))
        }))
    }

    /// Skips white space, control characters and `%` comments (to the end of the line).
    fn skip_space(&mut self) {
        let bytes = self.text.as_bytes();
        while let Some(&c) = bytes.get(self.i) {
            if c == b'\n' {
                self.line += 1;
                self.i += 1;
            } else if c.is_ascii_whitespace() || c.is_ascii_control() {
                self.i += 1;
            } else if c == b'%' {
                while let Some(&c) = bytes.get(self.i) {
                    self.i += 1;
                    if c == b'\n' {
                        self.line += 1;
                        break;
                    }
                    if c == b'\r' {
                        break;
                    }
                }
            } else {
                break;
            }
        }
    }

    /// The next token and its line, `None` at the end of the text.
    pub(super) fn lex(&mut self) -> Result<Option<(Tok<'a>, usize)>> {
        if let Some((name, line)) = self.pending_end.take() {
            return Ok(Some((Tok::End(name), line)));
        }
        loop {
            self.skip_space();
            let Some(&c) = self.text.as_bytes().get(self.i) else {
                return Ok(None);
            };
            let line = self.line;
            let tok = match c {
                b'"' | b'\'' => {
                    self.i += 1;
                    let text = self.delimited(c, line)?;
                    Tok::Word {
                        text,
                        number: Number::None,
                    }
                }
                b'+' => {
                    self.i += 1;
                    Tok::Option(self.delimited(b'+', line)?)
                }
                b'=' => {
                    self.binary(line)?;
                    Tok::Binary
                }
                b'<' => match self.markup(line)? {
                    Some(tok) => tok,
                    None => continue,
                },
                _ => self.bare_word(line)?,
            };
            return Ok(Some((tok, line)));
        }
    }

    /// A bare word up to white space, a control character, `<` or `>`.
    fn bare_word(&mut self, line: usize) -> Result<Tok<'a>> {
        let bytes = self.text.as_bytes();
        let start = self.i;
        while let Some(&c) = bytes.get(self.i) {
            if is_blank_or_control(c) || c == b'<' || c == b'>' {
                break;
            }
            self.i += 1;
        }
        if self.i == start {
            return Err(format_err(line, "unexpected '>'"));
        }
        let word = &self.text[start..self.i];
        if word.contains('&') {
            // Entity references are decoded in bare words too.
            return Ok(Tok::Word {
                text: Cow::Owned(decode(word)),
                number: Number::None,
            });
        }
        Ok(Tok::Word {
            text: Cow::Borrowed(word),
            number: interpret_number(word, line)?,
        })
    }

    /// The rest of a string delimited by `stop` (the opening delimiter is read): entity
    /// references (`&amp;` ...) are decoded and runs of control characters read as one blank, as
    /// libFAUDES does; a `<` or `>` ends the string too (and is swallowed, as in libFAUDES).
    fn delimited(&mut self, stop: u8, line: usize) -> Result<Cow<'a, str>> {
        let bytes = self.text.as_bytes();
        let start = self.i;
        let mut plain = true;
        while let Some(&c) = bytes.get(self.i) {
            if c == stop || c == b'<' || c == b'>' {
                let raw = &self.text[start..self.i];
                self.i += 1;
                return Ok(if plain {
                    Cow::Borrowed(raw)
                } else {
                    Cow::Owned(decode(raw))
                });
            }
            if c == b'\n' {
                self.line += 1;
            }
            if c == b'&' || c.is_ascii_control() {
                plain = false;
            }
            self.i += 1;
        }
        Err(format_err(
            line,
            format!("unterminated string: missing closing {}", stop as char),
        ))
    }

    /// A binary string `=...=` with its `=` padding.
    fn binary(&mut self, line: usize) -> Result<()> {
        let bytes = self.text.as_bytes();
        self.i += 1;
        while let Some(&c) = bytes.get(self.i) {
            if c == b'=' {
                while bytes.get(self.i) == Some(&b'=') {
                    self.i += 1;
                }
                return Ok(());
            }
            if c == b'<' || c == b'>' {
                break;
            }
            if c == b'\n' {
                self.line += 1;
            }
            self.i += 1;
        }
        Err(format_err(line, "unterminated binary string '=...='"))
    }

    /// Markup after a `<`: a tag, or `None` for a comment, declaration or instruction, which
    /// are skipped.
    fn markup(&mut self, line: usize) -> Result<Option<Tok<'a>>> {
        let bytes = self.text.as_bytes();
        self.i += 1;
        let unclosed = || format_err(line, "markup '<...' is not closed by '>'");
        let first = *bytes.get(self.i).ok_or_else(unclosed)?;
        if first.is_ascii_alphabetic() || first == b'_' || first == b':' {
            return self.begin_tag(line).map(Some);
        }
        self.i += 1;
        if first == b'/' {
            let name = self.tag_name();
            if name.is_empty() || bytes.get(self.i) != Some(&b'>') {
                return Err(format_err(line, "malformed end tag: expected '</Name>'"));
            }
            self.i += 1;
            return Ok(Some(Tok::End(name)));
        }
        let end = if self.text[self.i..].starts_with("--") {
            "-->"
        } else if self.text[self.i..].starts_with("[CDATA[") {
            let body = self.i + 7;
            let len = self.text[body..].find("]]>").ok_or_else(unclosed)?;
            self.count_lines(body + len + 3);
            return Ok(Some(Tok::Word {
                text: Cow::Borrowed(&self.text[body..body + len]),
                number: Number::None,
            }));
        } else if first == b'?' {
            "?>"
        } else {
            ">"
        };
        let len = self.text[self.i..].find(end).ok_or_else(unclosed)?;
        self.count_lines(self.i + len + end.len());
        Ok(None)
    }

    /// Advances to byte `to`, counting the lines passed.
    fn count_lines(&mut self, to: usize) {
        self.line += self.text.as_bytes()[self.i..to]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.i = to;
    }

    /// A tag or attribute name: up to `>`, `/`, `=`, a blank or a control character.
    fn tag_name(&mut self) -> &'a str {
        let bytes = self.text.as_bytes();
        let start = self.i;
        while let Some(&c) = bytes.get(self.i) {
            if c == b'>' || c == b'/' || c == b'=' || is_blank_or_control(c) {
                break;
            }
            self.i += 1;
        }
        &self.text[start..self.i]
    }

    /// Skips blanks and control characters inside a tag.
    fn skip_tag_space(&mut self) {
        let bytes = self.text.as_bytes();
        while let Some(&c) = bytes.get(self.i) {
            if !is_blank_or_control(c) {
                break;
            }
            if c == b'\n' {
                self.line += 1;
            }
            self.i += 1;
        }
    }

    /// `Name attr="value" ... >` or `.../>` after the `<`.
    fn begin_tag(&mut self, line: usize) -> Result<Tok<'a>> {
        let name = self.tag_name();
        let mut attrs = Vec::new();
        loop {
            self.skip_tag_space();
            let key = self.tag_name();
            if key.is_empty() {
                break;
            }
            self.skip_tag_space();
            if self.text.as_bytes().get(self.i) != Some(&b'=') {
                return Err(format_err(
                    line,
                    format!("malformed attribute '{key}' in <{name}>: expected {key}=\"...\""),
                ));
            }
            self.i += 1;
            self.skip_tag_space();
            let value = match self.text.as_bytes().get(self.i) {
                Some(&q @ (b'"' | b'\'')) => {
                    self.i += 1;
                    self.delimited(q, line)?
                }
                _ => Cow::Borrowed(self.tag_name()),
            };
            attrs.push((key, value));
        }
        let bytes = self.text.as_bytes();
        let empty = bytes.get(self.i) == Some(&b'/');
        // libFAUDES skips whatever else is in the tag up to its '>'.
        let Some(len) = self.text[self.i..].find('>') else {
            return Err(format_err(
                line,
                format!("tag <{name}> is not closed by '>'"),
            ));
        };
        self.count_lines(self.i + len + 1);
        if empty {
            self.pending_end = Some((name, line));
        }
        Ok(Tok::Begin { name, attrs })
    }
}

/// Decodes entity references and turns runs of control characters into one blank.
fn decode(raw: &str) -> String {
    let mut out = String::with_capacity(raw.len());
    let mut blank = false;
    let mut rest = raw;
    while let Some(c) = rest.chars().next() {
        if c.is_control() {
            if !blank {
                out.push(' ');
            }
            blank = true;
            rest = &rest[c.len_utf8()..];
            continue;
        }
        blank = false;
        if c == '&'
            && let Some(end) = rest.find(';')
        {
            let entity = &rest[..=end];
            match entity {
                "&amp;" => out.push('&'),
                "&quot;" => out.push('"'),
                "&apos;" => out.push('\''),
                "&lt;" => out.push('<'),
                "&gt;" => out.push('>'),
                other => out.push_str(other),
            }
            rest = &rest[end + 1..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// libFAUDES's `InterpretNumber` on a bare word.
fn interpret_number(word: &str, line: usize) -> Result<Number> {
    match word {
        "inf" => return Ok(Number::Int(u64::MAX)),
        "-inf" => return Ok(Number::Float),
        "true" | "True" => return Ok(Number::Bool(1)),
        "false" | "False" => return Ok(Number::Bool(0)),
        _ => {}
    }
    let bytes = word.as_bytes();
    let (minus, body) = match bytes.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, bytes),
    };
    let (hex, digits) = match body {
        [b'0', b'x', rest @ ..] if !minus => (true, rest),
        _ => (false, body),
    };
    let radix = if hex { 16 } else { 10 };
    let mut dot = None;
    let mut any = false;
    for (k, &c) in digits.iter().enumerate() {
        if c == b'.' && !hex && dot.is_none() {
            dot = Some(k);
            continue;
        }
        if !(c as char).is_digit(radix) {
            return Ok(Number::None);
        }
        any = true;
    }
    if !any {
        return Ok(Number::None);
    }
    // libFAUDES 2.34 reads a decimal fraction as the integer of its integral part (`1.5` is
    // the state index 1), a negative number as a float.
    if minus {
        return Ok(Number::Float);
    }
    let integral = &digits[..dot.unwrap_or(digits.len())];
    let too_large = || format_err(line, format!("number '{word}' is too large"));
    let mut value: u64 = 0;
    for &c in integral {
        let digit = (c as char).to_digit(radix).expect("checked above");
        value = value
            .checked_mul(u64::from(radix))
            .and_then(|v| v.checked_add(u64::from(digit)))
            .ok_or_else(too_large)?;
    }
    Ok(if hex {
        Number::Hex(value)
    } else {
        Number::Int(value)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tokens(text: &str) -> Vec<Tok<'_>> {
        let mut lexer = Lexer::new(text);
        let mut out = Vec::new();
        while let Some((t, _)) = lexer.lex().unwrap() {
            out.push(t);
        }
        out
    }

    fn word(text: &str, number: Number) -> Tok<'_> {
        Tok::Word {
            text: Cow::Borrowed(text),
            number,
        }
    }

    #[test]
    fn numbers_as_libfaudes_interprets_them() {
        let cases = [
            ("12", Number::Int(12)),
            ("0x1f", Number::Hex(31)),
            ("true", Number::Bool(1)),
            ("False", Number::Bool(0)),
            ("1.5", Number::Int(1)),
            ("-3", Number::Float),
            ("2.", Number::Int(2)),
            ("x12", Number::None),
            ("1x", Number::None),
            ("-", Number::None),
            (".", Number::None),
        ];
        for (text, number) in cases {
            assert_eq!(interpret_number(text, 1).unwrap(), number, "{text}");
        }
    }

    #[test]
    fn tokens_of_every_kind() {
        let got = tokens(
            "<G a=\"1\" b='x y' c=z>\"q &amp; r\" 'single' +Co+ =QUJD= <!-- c -->\n\
             <E/> <?pi?> <![CDATA[raw]]> % comment < >\n </G>",
        );
        assert_eq!(
            got,
            [
                Tok::Begin {
                    name: "G",
                    attrs: vec![
                        ("a", Cow::Borrowed("1")),
                        ("b", Cow::Borrowed("x y")),
                        ("c", Cow::Borrowed("z")),
                    ],
                },
                word("q & r", Number::None),
                word("single", Number::None),
                Tok::Option(Cow::Borrowed("Co")),
                Tok::Binary,
                Tok::Begin {
                    name: "E",
                    attrs: vec![]
                },
                Tok::End("E"),
                word("raw", Number::None),
                Tok::End("G"),
            ]
        );
    }

    #[test]
    fn quoted_strings_span_lines_as_one_blank() {
        let mut lexer = Lexer::new("\"a\n\n b\" c");
        let (t, line) = lexer.lex().unwrap().unwrap();
        assert_eq!((t, line), (word("a  b", Number::None), 1));
        let (_, line) = lexer.lex().unwrap().unwrap();
        assert_eq!(line, 3);
    }
}
