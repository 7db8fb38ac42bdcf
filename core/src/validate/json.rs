//! Reading one JSON document into a contract type, turning the first failure into a
//! [`Finding`] that names the JSON path (via `serde_path_to_error`) and the line and column.

use std::path::Path;

use serde::de::DeserializeOwned;

use super::Finding;

/// Reads and parses `path`; a missing or unreadable file, bad JSON and values the type does not
/// accept (unknown fields included) all become one finding.
pub(crate) fn read_file<T: DeserializeOwned>(path: &Path) -> Result<T, Finding> {
    let bytes = std::fs::read(path).map_err(|err| Finding {
        field: String::new(),
        reason: format!("cannot read: {}", io_reason(&err)),
    })?;
    parse(&bytes)
}

fn io_reason(err: &std::io::Error) -> String {
    match err.kind() {
        std::io::ErrorKind::NotFound => "no such file".to_owned(),
        _ => err.to_string(),
    }
}

pub(crate) fn parse<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, Finding> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value = match serde_path_to_error::deserialize::<_, T>(&mut de) {
        Ok(value) => value,
        Err(err) => {
            let path = err.path().to_string();
            let field = if path == "." { String::new() } else { path };
            return Err(Finding {
                field,
                reason: describe(err.inner()),
            });
        }
    };
    // Trailing garbage after the document.
    de.end().map_err(|err| Finding {
        field: String::new(),
        reason: describe(&err),
    })?;
    Ok(value)
}

/// serde_json's message, with its position moved into a parenthesis and syntax errors said to
/// be syntax errors: "not valid JSON: EOF while parsing a list (line 40, column 3)".
fn describe(err: &serde_json::Error) -> String {
    let full = err.to_string();
    let (line, column) = (err.line(), err.column());
    let suffix = format!(" at line {line} column {column}");
    let message = full.strip_suffix(&suffix).unwrap_or(&full);
    let message = match err.classify() {
        serde_json::error::Category::Syntax | serde_json::error::Category::Eof => {
            format!("not valid JSON: {message}")
        }
        serde_json::error::Category::Data | serde_json::error::Category::Io => message.to_owned(),
    };
    if line == 0 {
        message
    } else {
        format!("{message} (line {line}, column {column})")
    }
}
