//! Runs every `$ des ...` example of `docs/des.md` and `README.md` in a copy of `tests/data/` and
//! compares the output (standard output and standard error) with the text shown, so the
//! documentation cannot drift from the binary. `$ echo $?` checks the exit code of the example
//! before it. The timing line of `des check` (`explored in ...`) is compared with its numbers
//! redacted. The README's command table is run too: each example must succeed and print every
//! fragment shown after its arrow. A paragraph of `docs/des.md` ending in "`des convert IN -o
//! OUT` writes:" is checked too: the code block after it must be the file that command writes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh copy of `tests/data/` to run a document's examples in.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("des-docs-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(root().join("tests/data")).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    dir
}

fn read_doc(rel: &str) -> String {
    std::fs::read_to_string(root().join("../..").join(rel)).unwrap()
}

/// Runs `des` with the words of `cmd` in `dir`: exit code and standard output then error.
fn run(cmd: &str, dir: &Path) -> (Option<i32>, String) {
    let args: Vec<&str> = cmd.split_whitespace().collect();
    assert_eq!(args[0], "des", "{cmd}");
    let o = Command::new(env!("CARGO_BIN_EXE_des"))
        .args(&args[1..])
        .current_dir(dir)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code(), text)
}

/// The output with the numbers of `des check`'s timing line replaced (they vary per run).
fn redact_timing(text: &str) -> String {
    text.lines()
        .map(|l| match l.strip_prefix("explored in ") {
            Some(rest) => {
                let words: Vec<String> = rest
                    .split(' ')
                    .map(|w| {
                        let digits = w.trim_start_matches('(');
                        if digits.starts_with(|c: char| c.is_ascii_digit()) {
                            format!("{}#", &w[..w.len() - digits.len()])
                        } else {
                            w.to_string()
                        }
                    })
                    .collect();
                format!("explored in {}\n", words.join(" "))
            }
            None => format!("{l}\n"),
        })
        .collect()
}

/// The `$ des` examples of a document: (command line, expected output), in order.
fn examples(doc: &str) -> Vec<(String, String)> {
    let mut examples: Vec<(String, String)> = Vec::new();
    let mut in_block = false;
    // Whether the lines are the output of the last example (a block's end ends it).
    let mut output = false;
    for line in doc.lines() {
        if line.starts_with("```") {
            in_block = !in_block;
            output = false;
            continue;
        }
        if !in_block {
            continue;
        }
        if let Some(cmd) = line.strip_prefix("$ ") {
            examples.push((cmd.to_string(), String::new()));
            output = true;
        } else if let Some((_, out)) = examples.last_mut().filter(|_| output) {
            out.push_str(line);
            out.push('\n');
        }
    }
    examples
}

/// Runs every example of `rel` in `dir` and compares the outputs; returns how many ran.
fn check_examples(rel: &str, dir: &Path) -> usize {
    let all = examples(&read_doc(rel));
    let mut last_code = None;
    for (cmd, expected) in &all {
        if cmd == "echo $?" {
            assert_eq!(
                Some(expected.trim().parse::<i32>().unwrap()),
                last_code,
                "exit code"
            );
            continue;
        }
        let (code, got) = run(cmd, dir);
        last_code = code;
        assert_eq!(
            redact_timing(&got),
            redact_timing(expected),
            "output of `{cmd}` differs from {rel}"
        );
    }
    all.len()
}

#[test]
fn every_documented_example_prints_what_the_docs_show() {
    let dir = scratch("des");
    let n = check_examples("docs/des.md", &dir);
    assert!(n >= 25, "found {n} examples");
    check_written_files(&read_doc("docs/des.md"), &dir);
    assert!(!dir.join("x.gen").exists(), "a failed example wrote x.gen");
    assert!(
        !dir.join("never.fsm").exists(),
        "a failed example wrote never.fsm"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The README's command table (`| command | what it does | example |`): each example with its
/// arrow fragments (`des info m1.gen` → `states: 2` … `deterministic: yes`), in table order.
fn command_table(readme: &str) -> Vec<(String, Vec<String>)> {
    readme
        .lines()
        .filter(|l| l.starts_with("| `des "))
        .filter_map(|l| {
            let example = l.trim_end_matches('|').rsplit('|').next()?.trim();
            let mut parts = example.split('→');
            let cmd = parts.next()?.trim().trim_matches('`').to_string();
            let shown = parts
                .next()
                .map(|s| {
                    s.split('`')
                        .skip(1)
                        .step_by(2)
                        .map(str::to_string)
                        .collect()
                })
                .unwrap_or_default();
            cmd.starts_with("des ").then_some((cmd, shown))
        })
        .collect()
}

#[test]
fn every_readme_example_prints_what_the_readme_shows() {
    let readme = read_doc("README.md");
    let dir = scratch("readme");
    let table = command_table(&readme);
    assert!(table.len() >= 12, "found {} table examples", table.len());
    for (cmd, shown) in &table {
        let (code, got) = run(cmd, &dir);
        for fragment in shown {
            assert!(
                got.contains(fragment.as_str()),
                "README: `{cmd}` does not print `{fragment}`:\n{got}"
            );
        }
        // A command runs (exit 0) whatever its answer: `false` is an answer.
        assert_eq!(code, Some(0), "README: `{cmd}`:\n{got}");
    }
    // The blocks run after the table, in the same directory (they use its outputs).
    let n = check_examples("README.md", &dir);
    assert!(n >= 5, "found {n} README examples");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs every "`des convert IN -o OUT` writes:" of the document in `dir` and compares OUT with
/// the code block that follows.
fn check_written_files(doc: &str, dir: &Path) {
    let mut lines = doc.lines();
    let mut checked = 0;
    while let Some(line) = lines.next() {
        let Some(cmd) = line
            .split('`')
            .nth(1)
            .filter(|_| line.trim_end().ends_with("` writes:"))
        else {
            continue;
        };
        let args: Vec<&str> = cmd.split_whitespace().collect();
        assert_eq!(args[..2], ["des", "convert"], "{line}");
        let out = dir.join(args.last().unwrap());
        let _ = std::fs::remove_file(&out);
        let o = Command::new(env!("CARGO_BIN_EXE_des"))
            .args(&args[1..])
            .current_dir(dir)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{cmd}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let block: String = lines
            .by_ref()
            .skip_while(|l| !l.starts_with("```"))
            .skip(1)
            .take_while(|l| !l.starts_with("```"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(std::fs::read_to_string(&out).unwrap(), block, "{cmd}");
        checked += 1;
    }
    assert!(checked >= 3, "found {checked} written files");
}
