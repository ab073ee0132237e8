//! Helpers shared by the integration tests of the binaries.

/// `verify`'s table with its seconds column redacted (times vary from run to run): the padding
/// before the time goes too, since its width depends on the widest time.
pub fn redact_seconds(text: &str) -> String {
    text.lines()
        .map(|l| {
            let t = l.trim_end();
            match t.rfind("  ") {
                Some(i) if t[i..].trim().parse::<f64>().is_ok() => {
                    format!("{}  [s]", t[..i].trim_end())
                }
                _ => t.to_string(),
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}
