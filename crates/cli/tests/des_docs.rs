//! Runs every `$ des ...` example of `docs/des.md` in a copy of `tests/data/` and compares the
//! output (standard output and standard error) with the text shown, so the documentation
//! cannot drift from the binary. `$ echo $?` checks the exit code of the example before it.
//! A paragraph ending in "`des convert IN -o OUT` writes:" is checked too: the code block after
//! it must be the file that command writes.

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
    check_written_files(&doc, &dir);
    assert!(!dir.join("x.gen").exists(), "a failed example wrote x.gen");
    assert!(
        !dir.join("never.fsm").exists(),
        "a failed example wrote never.fsm"
    );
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
