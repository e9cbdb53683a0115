//! TOML parse errors as one line: `line L, key `K`: message` (or `line L, column C: message`
//! where the line has no key); the `toml` crate's own text spreads over several lines with a
//! source excerpt.

/// One-line description of `e`, an error from parsing `text`.
pub fn describe(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let start = before.rfind('\n').map_or(0, |i| i + 1);
            let col = before.len() - start + 1;
            let text_line = text[start..].lines().next().unwrap_or("");
            match text_line.split_once('=') {
                Some((key, _)) if !key.trim().is_empty() && !key.contains('[') => {
                    format!("line {line}, key `{}`: {msg}", key.trim())
                }
                _ => format!("line {line}, column {col}: {msg}"),
            }
        }
        None => msg,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_line_and_column() {
        let text = "[a]\nx = 1\ny = \"s\" oops\n";
        let e = toml::from_str::<toml::Value>(text).unwrap_err();
        let d = super::describe(text, &e);
        assert!(d.starts_with("line 3, key `y`: "), "{d}");
        assert!(!d.contains('\n'));
    }
}
