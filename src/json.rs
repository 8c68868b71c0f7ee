//! The one JSON string writer of the JSON the library and the command line print (analysis,
//! check reports, `info`, job files): no serde in the dependency tree for a few strings.

/// `s` as a JSON string: quoted, with `"` and `\` escaped, `\n`, `\r`, `\t` as such and
/// every other control character (and DEL) as `\u00XX`. Also a valid YAML double-quoted
/// scalar.
pub fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                out.push_str(&format!("\\u{:04x}", c as u32));
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn quotes_backslashes_and_control_characters_are_escaped() {
        assert_eq!(super::string("a\"b\\c"), r#""a\"b\\c""#);
        assert_eq!(
            super::string("x\ny\t\u{1}\u{7f}é"),
            "\"x\\ny\\t\\u0001\\u007fé\""
        );
    }
}
