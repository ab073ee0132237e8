//! `des convert IN -o OUT`: the same automaton or module in another format; `-o DIR/` writes
//! each component of a module to its own file.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use des::Module;

use super::Ctx;
use crate::files::{self, InputError};

/// Arguments of `des convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The automaton or module (any format; FILE#NAME selects one component).
    pub input: PathBuf,
    /// The output file (.gen, .json, .fsm, .wmod, .cif or .dot), or a directory `DIR/` for one
    /// file per component.
    #[arg(short, long)]
    pub output: PathBuf,
    /// The format of the files written into a directory: gen, json, fsm, wmod, cif or dot.
    #[arg(long, default_value = "gen", value_name = "EXT")]
    pub format: String,
}

/// Whether `out` names a directory: it ends with `/` or is one.
fn is_directory(out: &Path) -> bool {
    out.as_os_str().to_string_lossy().ends_with('/') || out.is_dir()
}

/// Reads IN and writes it in the format of OUT's extension; an automaton without an initial
/// state is converted as it is. A module goes whole into `.wmod` and `.cif`, and component by
/// component into a directory.
pub fn run(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    if is_directory(&args.output) {
        return to_directory(args, ctx);
    }
    let format = files::check_output(&args.output)?;
    if !format.is_module() {
        let a = files::load(&args.input)?;
        return ctx.save_and_report(&a, &args.output, &[]);
    }
    let m = files::load_module(&args.input)?;
    let text = files::render_module(&ctx.written_module(&m), &args.output)?;
    files::write_atomically(&args.output, &text)?;
    let value = json!({
        "output": args.output.display().to_string(),
        "name": m.name(),
        "components": m.components().len(),
    });
    ctx.emit(
        &format!(
            "wrote {}: module '{}', {} component{}\n",
            args.output.display(),
            m.name(),
            m.components().len(),
            if m.components().len() == 1 { "" } else { "s" }
        ),
        &value,
    )
}

/// A component's name as a file name: no path separators, not empty, not `.` or `..`.
fn file_name(m: &Module, name: &str, input: &Path) -> Result<String, InputError> {
    if name.is_empty() || name == "." || name == ".." || name.contains(['/', '\\', '\0']) {
        return Err(InputError::new(
            input,
            format!(
                "component '{name}' of module '{}' cannot be a file name",
                m.name()
            ),
        ));
    }
    Ok(name.to_string())
}

/// Writes every component to `DIR/NAME.EXT`, after rendering all of them.
fn to_directory(args: &Args, ctx: &Ctx) -> anyhow::Result<()> {
    files::check_format_name(&args.format)?;
    let m = files::load_module(&args.input)?;
    let mut rendered = Vec::new();
    for c in m.components() {
        let name = file_name(&m, c.name(), &args.input)?;
        let path = args.output.join(format!("{name}.{}", args.format));
        rendered.push((
            path.clone(),
            files::render_as(&ctx.written(&c.automaton), c.kind, &path)?,
        ));
    }
    files::write_all_in(&args.output, &rendered)?;
    let mut text = String::new();
    let mut written = Vec::new();
    for ((path, _), c) in rendered.iter().zip(m.components()) {
        let a = &c.automaton;
        text.push_str(&format!(
            "wrote {}: {} {}, {} states, {} events, {} transitions\n",
            path.display(),
            c.kind,
            c.name(),
            a.num_states(),
            a.alphabet().len(),
            a.num_transitions()
        ));
        written.push(json!({"output": path.display().to_string(), "name": c.name(), "kind": c.kind.as_str()}));
    }
    ctx.emit(
        &text,
        &json!({"name": m.name(), "components": Value::from(written)}),
    )
}
