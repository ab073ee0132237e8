//! Loading and saving automata and modules by file extension: `.gen` (libFAUDES), `.json` (the
//! project's format), `.fsm` (DESUMA), `.wmod` (Supremica/Waters modules), `.cif` (Eclipse
//! ESCET), `.dot` (Graphviz, output only); see `docs/des.md`.
//!
//! A `.wmod` or `.cif` file holds a module of several components; every other file one
//! automaton, read as a module of one plant. `FILE#NAME` selects the component `NAME` wherever a
//! file is read.
//!
//! Every problem with an input file becomes an [`InputError`] that names the file and, where
//! there is one, the line. Saving renders the whole output first and then replaces the target in
//! one rename, so a failed command never leaves a partial output file behind.

use std::fmt;
use std::path::{Path, PathBuf};

use des::{Automaton, Component, DesError, Kind, Module, format};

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
    /// DESUMA / UMDES `.fsm`, read and write.
    Fsm,
    /// Supremica / Waters modules `.wmod`, read and write.
    Wmod,
    /// Eclipse ESCET CIF `.cif` (plain automata), read and write.
    Cif,
    /// Graphviz DOT, write only.
    Dot,
}

impl Format {
    /// Whether a file of this format holds a module of several components.
    pub fn is_module(self) -> bool {
        matches!(self, Format::Wmod | Format::Cif)
    }
}

/// The format of `path` by its extension.
pub fn format_of(path: &Path) -> Result<Format, InputError> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("gen") => Ok(Format::Gen),
        Some("json") => Ok(Format::Json),
        Some("fsm") => Ok(Format::Fsm),
        Some("wmod") => Ok(Format::Wmod),
        Some("cif") => Ok(Format::Cif),
        Some("dot") => Ok(Format::Dot),
        _ => Err(InputError::new(
            path,
            "unknown file extension: use .gen (libFAUDES), .json, .fsm (DESUMA), .wmod (Supremica), .cif (CIF), or .dot (output only)",
        )),
    }
}

/// The extensions `des` writes, for `--format EXT` of the commands that write into a directory.
pub const EXTENSIONS: [&str; 6] = ["gen", "json", "fsm", "wmod", "cif", "dot"];

/// Checks a `--format EXT` for files written into a directory.
pub fn check_format_name(ext: &str) -> anyhow::Result<()> {
    if EXTENSIONS.contains(&ext) {
        Ok(())
    } else {
        anyhow::bail!(
            "--format must be one of {}, not '{ext}'",
            EXTENSIONS.join(", ")
        )
    }
}

/// Splits `FILE#NAME` into the file and the selected component. The file must have a known
/// extension, so a `#` elsewhere in a path is left alone.
pub fn split_selection(arg: &Path) -> (PathBuf, Option<String>) {
    if let Some((file, name)) = arg.to_str().and_then(|s| s.rsplit_once('#')) {
        let file = PathBuf::from(file);
        if !name.contains('/') && format_of(&file).is_ok() {
            return (file, Some(name.to_string()));
        }
    }
    (arg.to_path_buf(), None)
}

/// The file's stem, the name of what a format without names (`.fsm`, CIF modules) holds.
fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || "automaton".to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}

/// Reads and parses a file as a module (one plant for the one-automaton formats); `FILE#NAME`
/// gives the module of that one component.
pub fn load_module(arg: &Path) -> Result<Module, InputError> {
    let (path, selected) = split_selection(arg);
    let format = format_of(&path)?;
    if format == Format::Dot {
        return Err(InputError::new(
            &path,
            "DOT is an output-only format: read .gen, .json, .fsm, .wmod or .cif files",
        ));
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| InputError::new(&path, format!("cannot read: {e}")))?;
    let parsed = match format {
        Format::Gen => format::faudes::parse_full(&text).map(|parsed| {
            for w in parsed.warnings {
                eprintln!("des: {}:{}: warning: {}", path.display(), w.line, w.message);
            }
            Module::single(parsed.automaton)
        }),
        Format::Json => format::json::parse(&text).map(Module::single),
        Format::Fsm => format::fsm::parse(&text, &stem(&path)).map(Module::single),
        Format::Wmod => format::wmod::parse(&text),
        Format::Cif => format::cif::parse(&text, &stem(&path)),
        Format::Dot => unreachable!("rejected above"),
    };
    let module = parsed.map_err(|e| InputError::from_des(&path, e))?;
    let Some(name) = selected else {
        return Ok(module);
    };
    match module.get(&name) {
        Some(c) => Ok(Module::new(module.name(), vec![c.clone()]).expect("one component")),
        None => Err(InputError::new(
            &path,
            format!(
                "no component named '{name}' (the components are: {})",
                component_names(&module)
            ),
        )),
    }
}

fn component_names(m: &Module) -> String {
    m.components()
        .iter()
        .map(|c| c.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads and parses one automaton: a file of one automaton, a module of one component, or
/// `FILE#NAME`.
pub fn load(arg: &Path) -> Result<Automaton, InputError> {
    let m = load_module(arg)?;
    if m.components().len() != 1 {
        let (path, _) = split_selection(arg);
        return Err(InputError::new(
            &path,
            format!(
                "module '{}' has {} components ({}): select one as {}#NAME",
                m.name(),
                m.components().len(),
                component_names(&m),
                path.display()
            ),
        ));
    }
    Ok(m.into_automata().remove(0))
}

/// Every automaton of the files, in order, a module giving all its components; each must have
/// an initial state.
pub fn load_operands(args: &[PathBuf]) -> Result<Vec<Automaton>, InputError> {
    let mut out = Vec::new();
    for arg in args {
        for a in load_module(arg)?.into_automata() {
            out.push(load_operand_of(arg, a)?);
        }
    }
    Ok(out)
}

/// Loads an operand of an operation: it must have at least one initial state.
pub fn load_operand(path: &Path) -> Result<Automaton, InputError> {
    load_operand_of(path, load(path)?)
}

/// `a`, read from `path`, as an operand: it must have an initial state.
pub fn load_operand_of(path: &Path, a: Automaton) -> Result<Automaton, InputError> {
    if a.initial().is_empty() {
        let (path, _) = split_selection(path);
        let path = path.as_path();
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

/// Renders `a` in the format of `path` (a module of one plant for `.wmod` and `.cif`).
pub fn render(a: &Automaton, path: &Path) -> Result<String, InputError> {
    render_as(a, Kind::Plant, path)
}

/// Renders `a` in the format of `path`, as a component of this kind in `.wmod` and `.cif`.
pub fn render_as(a: &Automaton, kind: Kind, path: &Path) -> Result<String, InputError> {
    let format = format_of(path)?;
    let text = match format {
        Format::Gen => format::faudes::write(a),
        Format::Json => Ok(format::json::write(a)),
        Format::Fsm => format::fsm::write(a),
        Format::Dot => Ok(format::dot::write(a)),
        Format::Wmod | Format::Cif => {
            let component = Component {
                kind,
                automaton: a.clone(),
            };
            let m = Module::new(a.name(), vec![component]).expect("one component");
            return render_module(&m, path);
        }
    };
    text.map_err(|e| InputError::from_des(path, e))
}

/// Renders a module in the format of `path`; a format of one automaton takes a module of one
/// component.
pub fn render_module(m: &Module, path: &Path) -> Result<String, InputError> {
    let text = match format_of(path)? {
        Format::Wmod => format::wmod::write(m),
        Format::Cif => format::cif::write(m),
        _ => match m.components() {
            [one] => return render(&one.automaton, path),
            many => {
                return Err(InputError::new(
                    path,
                    format!(
                        "a module of {} components needs .wmod, .cif or a directory DIR/ (one file per component)",
                        many.len()
                    ),
                ));
            }
        },
    };
    text.map_err(|e| InputError::from_des(path, e))
}

/// Renders `a` and writes it to `path` atomically (a temporary file in the same directory,
/// then a rename), so `path` is either untouched or complete.
pub fn save(a: &Automaton, path: &Path) -> Result<(), InputError> {
    save_as(a, Kind::Plant, path)
}

/// Saves `a` as [`save`] does, as a component of this kind in `.wmod` and `.cif`.
pub fn save_as(a: &Automaton, kind: Kind, path: &Path) -> Result<(), InputError> {
    write_atomically(path, &render_as(a, kind, path)?)
}

/// Writes rendered files into `dir` (created if missing), each atomically. Callers render every
/// file first, so bad output leaves no partial set of files behind.
pub fn write_all_in<T: AsRef<[u8]>>(
    dir: &Path,
    rendered: &[(PathBuf, T)],
) -> Result<(), InputError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| InputError::new(dir, format!("cannot create the directory: {e}")))?;
    for (path, text) in rendered {
        write_atomically(path, text)?;
    }
    Ok(())
}

/// Writes rendered `text` to `path` atomically, as [`save`] does.
pub fn write_atomically(path: &Path, text: impl AsRef<[u8]>) -> Result<(), InputError> {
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
