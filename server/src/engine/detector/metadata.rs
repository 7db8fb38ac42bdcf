//! Reading the `metadata_props` an Ultralytics export writes (`names`, `imgsz`, `stride`,
//! `task`). Ultralytics stores each value as Python's `str()` of it, so `names` is a Python
//! dict literal (`{0: 'person', 1: "jack's"}`) and `imgsz` a list (`[640, 640]`, height
//! first). Neither is JSON, and no crate parses Python literals, so this module has a small
//! parser for exactly those forms (also the list form `['person', ...]` older exports wrote).
//! Pure functions returning the reason as a `String`: [`super::Detector::load`] names the file.

/// Class names from a `names` value: a dict `{0: 'a', 1: 'b'}` (keys 0..n−1 in any order,
/// each once; keys may also be quoted, as JSON writes them) or a list `['a', 'b']`.
pub fn parse_names(text: &str) -> Result<Vec<String>, String> {
    let mut p = Parser::new(text);
    p.skip_ws();
    let names = match p.peek() {
        Some('{') => {
            p.bump();
            let mut entries: Vec<(usize, String)> = Vec::new();
            loop {
                p.skip_ws();
                if p.eat('}') {
                    break;
                }
                let key = match p.peek() {
                    Some('\'' | '"') => {
                        let k = p.string()?;
                        k.trim()
                            .parse::<usize>()
                            .map_err(|_| format!("key {k:?} is not a class index"))?
                    }
                    _ => p.integer()?,
                };
                p.skip_ws();
                if !p.eat(':') {
                    return Err(format!("expected `:` after key {key}"));
                }
                p.skip_ws();
                let value = p.string()?;
                entries.push((key, value));
                p.skip_ws();
                if p.eat(',') {
                    continue;
                }
                p.skip_ws();
                if p.eat('}') {
                    break;
                }
                return Err("expected `,` or `}`".into());
            }
            entries.sort_by_key(|(k, _)| *k);
            for (i, (k, _)) in entries.iter().enumerate() {
                if *k != i {
                    return Err(format!(
                        "class indices must be 0..{} each once; found {}",
                        entries.len(),
                        entries
                            .iter()
                            .map(|(k, _)| k.to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ));
                }
            }
            entries.into_iter().map(|(_, v)| v).collect::<Vec<_>>()
        }
        Some('[') => {
            p.bump();
            let mut names = Vec::new();
            loop {
                p.skip_ws();
                if p.eat(']') {
                    break;
                }
                names.push(p.string()?);
                p.skip_ws();
                if p.eat(',') {
                    continue;
                }
                p.skip_ws();
                if p.eat(']') {
                    break;
                }
                return Err("expected `,` or `]`".into());
            }
            names
        }
        _ => return Err("expected a dict `{0: 'name', ...}` or a list `['name', ...]`".into()),
    };
    p.skip_ws();
    if !p.at_end() {
        return Err("unexpected text after the closing bracket".into());
    }
    if names.is_empty() {
        return Err("no class names".into());
    }
    Ok(names)
}

/// `imgsz` as (height, width): `[H, W]`, `(H, W)`, `[S]` or a bare `S` (square).
pub fn parse_imgsz(text: &str) -> Result<(u32, u32), String> {
    let inner = text
        .trim()
        .trim_start_matches(['[', '('])
        .trim_end_matches([']', ')']);
    let values: Vec<u32> = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<u32>().map_err(|_| format!("{s:?} is not a size")))
        .collect::<Result<_, _>>()?;
    match values[..] {
        [s] if s > 0 => Ok((s, s)),
        [h, w] if h > 0 && w > 0 => Ok((h, w)),
        _ => Err(format!(
            "expected [height, width] of positive sizes, found {text:?}"
        )),
    }
}

/// `stride`: an integer (Ultralytics writes the largest stride); a list gives its largest.
pub fn parse_stride(text: &str) -> Option<u32> {
    text.trim()
        .trim_start_matches(['[', '('])
        .trim_end_matches([']', ')'])
        .split(',')
        .filter_map(|s| s.trim().parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 1.0 && s.fract() == 0.0)
        .map(|s| s as u32)
        .max()
}

/// `task`, unquoted (some writers keep Python's quotes).
pub fn parse_task(text: &str) -> String {
    text.trim().trim_matches(['\'', '"']).to_owned()
}

struct Parser<'a> {
    chars: std::iter::Peekable<std::str::Chars<'a>>,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            chars: text.chars().peekable(),
        }
    }

    fn peek(&mut self) -> Option<char> {
        self.chars.peek().copied()
    }

    fn bump(&mut self) -> Option<char> {
        self.chars.next()
    }

    fn eat(&mut self, c: char) -> bool {
        if self.peek() == Some(c) {
            self.bump();
            true
        } else {
            false
        }
    }

    fn at_end(&mut self) -> bool {
        self.peek().is_none()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.bump();
        }
    }

    fn integer(&mut self) -> Result<usize, String> {
        let mut digits = String::new();
        while let Some(c) = self.peek().filter(char::is_ascii_digit) {
            digits.push(c);
            self.bump();
        }
        digits
            .parse()
            .map_err(|_| "expected a class index (an integer)".to_string())
    }

    /// A Python string literal in single or double quotes, with the common escapes.
    fn string(&mut self) -> Result<String, String> {
        let quote = match self.bump() {
            Some(q @ ('\'' | '"')) => q,
            _ => return Err("expected a quoted class name".into()),
        };
        let mut out = String::new();
        loop {
            match self.bump() {
                None => return Err("unterminated string".into()),
                Some(c) if c == quote => return Ok(out),
                Some('\\') => match self.bump() {
                    None => return Err("unterminated string".into()),
                    Some('n') => out.push('\n'),
                    Some('t') => out.push('\t'),
                    Some(c @ ('\\' | '\'' | '"')) => out.push(c),
                    Some(c) => {
                        out.push('\\');
                        out.push(c);
                    }
                },
                Some(c) => out.push(c),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_from_an_ultralytics_dict() {
        assert_eq!(
            parse_names("{0: 'person', 1: 'bicycle', 2: 'car'}").expect("parses"),
            ["person", "bicycle", "car"]
        );
        assert_eq!(
            parse_names("{1: \"jack's\", 0: 'traffic light',}").expect("parses"),
            ["traffic light", "jack's"]
        );
        assert_eq!(
            parse_names(r#"{"0": "vehicle", "1": "pedestrian"}"#).expect("parses"),
            ["vehicle", "pedestrian"]
        );
        assert_eq!(parse_names(" ['a', \"b\"] ").expect("parses"), ["a", "b"]);
        assert_eq!(parse_names(r"{0: 'a\'b'}").expect("parses"), ["a'b"]);
    }

    #[test]
    fn bad_names_say_why() {
        assert!(
            parse_names("{0: 'a', 2: 'b'}")
                .expect_err("refused")
                .contains("0..2")
        );
        assert!(
            parse_names("{0: 'a', 0: 'b'}")
                .expect_err("refused")
                .contains("0..2")
        );
        assert!(
            parse_names("{}")
                .expect_err("refused")
                .contains("no class names")
        );
        assert!(parse_names("person").is_err());
        assert!(parse_names("{0: 'a'").is_err());
        assert!(parse_names("{0: 'a} ").is_err());
        assert!(parse_names("{0: 'a'} x").is_err());
    }

    #[test]
    fn imgsz_and_stride() {
        assert_eq!(parse_imgsz("[640, 640]").expect("parses"), (640, 640));
        assert_eq!(parse_imgsz("[192, 320]").expect("parses"), (192, 320));
        assert_eq!(parse_imgsz("(256, 320)").expect("parses"), (256, 320));
        assert_eq!(parse_imgsz("640").expect("parses"), (640, 640));
        assert!(parse_imgsz("[0, 640]").is_err());
        assert!(parse_imgsz("[1, 2, 3]").is_err());
        assert!(parse_imgsz("big").is_err());
        assert_eq!(parse_stride("32"), Some(32));
        assert_eq!(parse_stride("[8, 16, 32]"), Some(32));
        assert_eq!(parse_stride("32.0"), Some(32));
        assert_eq!(parse_stride("x"), None);
        assert_eq!(parse_task("'detect'"), "detect");
    }
}
