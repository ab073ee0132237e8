//! Loading and saving automata by file extension: `.gen` (libFAUDES), `.json` (the project's
//! format), `.dot` (Graphviz, output only); see `docs/des.md`.
//!
//! Every problem with an input file becomes an [`InputError`] that names the file and, where
//! there is one, the line. Saving renders the whole output first and then replaces the target in
//! one rename, so a failed command never leaves a partial output file behind.

use std::fmt;
use std::path::{Path, PathBuf};

use des::{Automaton, DesError, format};

/// A problem with one input or output file, displayed as `FILE:LINE: message` (or
/// `FILE: message` when no line applies).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// The file, as given on the command line.
    pub file: PathBuf,
    /// The 1-based line of the problem, when there is one.
    pub line: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl InputError {
    /// An error about `file` without a line.
    pub fn new(file: &Path, message: impl Into<String>) -> Self {
        Self {
            file: file.to_path_buf(),
            line: None,
            message: message.into(),
        }
    }

    /// An error of the automata layer about `file`; format errors keep their line.
    pub fn from_des(file: &Path, error: DesError) -> Self {
        match error {
            DesError::Format { line, message } => Self {
                file: file.to_path_buf(),
                line,
                message,
            },
            other => Self::new(file, other.to_string()),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for InputError {}

/// The file formats, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// libFAUDES `.gen`, read and write.
    Gen,
    /// The project's JSON, read and write.
    Json,
    /// Graphviz DOT, write only.
    Dot,
}

/// The format of `path` by its extension.
pub fn format_of(path: &Path) -> Result<Format, InputError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("gen") => Ok(Format::Gen),
        Some("json") => Ok(Format::Json),
        Some("dot") => Ok(Format::Dot),
        _ => Err(InputError::new(
            path,
            "unknown file extension: use .gen (libFAUDES), .json, or .dot (output only)",
        )),
    }
}

/// Reads and parses an automaton file.
pub fn load(path: &Path) -> Result<Automaton, InputError> {
    let format = format_of(path)?;
    if format == Format::Dot {
        return Err(InputError::new(
            path,
            "DOT is an output-only format: read .gen or .json files",
        ));
    }
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(path, format!("cannot read: {e}")))?;
    let parsed = match format {
        Format::Gen => format::faudes::parse_full(&text).map(|parsed| {
            for w in parsed.warnings {
                eprintln!("des: {}:{}: warning: {}", path.display(), w.line, w.message);
            }
            parsed.automaton
        }),
        Format::Json => format::json::parse(&text),
        Format::Dot => unreachable!("rejected above"),
    };
    parsed.map_err(|e| InputError::from_des(path, e))
}

/// Loads an operand of an operation: it must have at least one initial state.
pub fn load_operand(path: &Path) -> Result<Automaton, InputError> {
    let a = load(path)?;
    if a.initial().is_empty() {
        return Err(InputError::new(
            path,
            format!(
                "automaton '{}' has no initial state (<InitStates> / \"initial\" is empty)",
                a.name()
            ),
        ));
    }
    Ok(a)
}

/// Loads an operand that must be deterministic (one initial state, one successor per event).
pub fn load_deterministic(path: &Path) -> Result<Automaton, InputError> {
    let a = load_operand(path)?;
    a.require_deterministic()
        .map_err(|e| InputError::from_des(path, e))?;
    Ok(a)
}

/// Checks that `path` names a writable format, before any work is done.
pub fn check_output(path: &Path) -> Result<Format, InputError> {
    format_of(path)
}

/// Renders `a` in the format of `path`.
pub fn render(a: &Automaton, path: &Path) -> Result<String, InputError> {
    match format_of(path)? {
        Format::Gen => format::faudes::write(a).map_err(|e| InputError::from_des(path, e)),
        Format::Json => Ok(format::json::write(a)),
        Format::Dot => Ok(format::dot::write(a)),
    }
}

/// Renders `a` and writes it to `path` atomically (a temporary file in the same directory,
/// then a rename), so `path` is either untouched or complete.
pub fn save(a: &Automaton, path: &Path) -> Result<(), InputError> {
    let text = render(a, path)?;
    let file_name = path
        .file_name()
        .ok_or_else(|| InputError::new(path, "not a file name"))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp = path.with_file_name(tmp_name);
    std::fs::write(&tmp, text).map_err(|e| InputError::new(path, format!("cannot write: {e}")))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        InputError::new(path, format!("cannot write: {e}"))
    })
}
