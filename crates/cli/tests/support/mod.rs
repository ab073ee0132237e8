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

/// Lines of `doc_block` (times redacted, `...` skipped) must appear in `report`, in order.
#[allow(dead_code)] // not every test binary that includes this module uses it
pub fn assert_in_order(doc: &str, doc_block: &[&str], report: &str, what: &str) {
    let report: Vec<&str> = report.lines().collect();
    let mut at = 0;
    for line in doc_block {
        if line.trim() == "..." {
            continue;
        }
        let want = redact_seconds(line);
        match report[at..].iter().position(|l| *l == want) {
            Some(i) => at += i + 1,
            None => panic!("{doc}: this line is not in {what} (in this order):\n{want}"),
        }
    }
}
