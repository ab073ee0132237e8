//! Runs every `$ des ...` example of `docs/des.md` in a copy of `tests/data/` and compares the
//! output (standard output and standard error) with the text shown, so the documentation
//! cannot drift from the binary. `$ echo $?` checks the exit code of the example before it.

use std::path::Path;
use std::process::Command;

#[test]
fn every_documented_example_prints_what_the_docs_show() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let doc = std::fs::read_to_string(root.join("../../docs/des.md")).unwrap();
    let dir = std::env::temp_dir().join(format!("des-docs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(root.join("tests/data")).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, dir.join(p.file_name().unwrap())).unwrap();
    }
    // (command line, expected output) in document order.
    let mut examples: Vec<(String, String)> = Vec::new();
    let mut in_block = false;
    for line in doc.lines() {
        if line.starts_with("```") {
            in_block = !in_block;
            continue;
        }
        if !in_block {
            continue;
        }
        if let Some(cmd) = line.strip_prefix("$ ") {
            examples.push((cmd.to_string(), String::new()));
        } else if let Some((_, out)) = examples.last_mut() {
            out.push_str(line);
            out.push('\n');
        }
    }
    assert!(examples.len() >= 25, "found {} examples", examples.len());
    let mut last_code = None;
    for (cmd, expected) in &examples {
        if cmd == "echo $?" {
            assert_eq!(
                Some(expected.trim().parse::<i32>().unwrap()),
                last_code,
                "exit code"
            );
            continue;
        }
        let args: Vec<&str> = cmd.split_whitespace().collect();
        assert_eq!(args[0], "des", "{cmd}");
        let o = Command::new(env!("CARGO_BIN_EXE_des"))
            .args(&args[1..])
            .current_dir(&dir)
            .output()
            .unwrap();
        last_code = o.status.code();
        let got = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(&got, expected, "output of `{cmd}` differs from docs/des.md");
    }
    assert!(!dir.join("x.gen").exists(), "a failed example wrote x.gen");
    assert!(!dir.join("never.fsm").exists(), "a failed example wrote never.fsm");
    let _ = std::fs::remove_dir_all(&dir);
}
