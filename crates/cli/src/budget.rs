//! The `--memory` flag of the binaries that explore (`des check`, `verify`): the memory budget
//! of the run, held against the process's resident memory (`checker::memory`); and the
//! `--max-states N --memory SIZE` pair of the `des` commands whose constructions can outgrow
//! their inputs ([`BudgetArgs`]), with the error a stopped construction ends in ([`Stopped`],
//! exit code 3; `docs/des.md`, "Contract").

use std::fmt;

use des::DesError;
use des::lockstep::Budget;

/// Parses a size: a number of bytes, or a number with the binary suffix `K`, `M`, `G` or `T`
/// (`KiB` ... `TiB`; `12G` is 12 GiB, `1.5G` works too).
pub fn parse_size(text: &str) -> Result<u64, String> {
    let t = text.trim();
    let (number, unit) = match t.find(|c: char| c.is_ascii_alphabetic()) {
        Some(i) => (&t[..i], &t[i..]),
        None => (t, ""),
    };
    let shift = match unit.to_ascii_uppercase().as_str() {
        "" | "B" => 0,
        "K" | "KB" | "KIB" => 10,
        "M" | "MB" | "MIB" => 20,
        "G" | "GB" | "GIB" => 30,
        "T" | "TB" | "TIB" => 40,
        _ => {
            return Err(format!(
                "unknown unit '{unit}' in '{text}' (use K, M, G or T)"
            ));
        }
    };
    let value: f64 = number
        .trim()
        .parse()
        .map_err(|_| format!("'{text}' is not a size (for example 12G or 512M)"))?;
    if !value.is_finite() || value <= 0.0 {
        return Err(format!("'{text}' is not a positive size"));
    }
    let bytes = value * (1u64 << shift) as f64;
    if bytes >= u64::MAX as f64 {
        return Err(format!("'{text}' is too large"));
    }
    Ok(bytes as u64)
}

/// The flag, shared by the binaries.
#[derive(Debug, Clone, clap::Args)]
pub struct MemoryArgs {
    /// Memory budget of the run (bytes, or with K, M, G, T: 12G): when the process's resident
    /// memory would exceed it, the exploration stops and its verdicts are unknown [default: 4G]
    #[arg(long, value_name = "SIZE", value_parser = parse_size)]
    pub memory: Option<u64>,
}

impl MemoryArgs {
    /// Makes the budget the default of every run of this process.
    pub fn apply(&self) {
        if let Some(bytes) = self.memory {
            checker::memory::set_budget(bytes);
        }
    }
}

/// `--max-states N` and `--memory SIZE`: the bounds of a `des` command that builds a product,
/// a closed loop, a subset construction or a search over pairs of states.
#[derive(Debug, Clone, clap::Args)]
pub struct BudgetArgs {
    /// Stop beyond this many states in any automaton, product or search over pairs of states
    /// the command builds: a command writing -o OUT then writes nothing and exits with 3, a
    /// boolean command answers unknown [default: no bound]
    #[arg(long, value_name = "N")]
    pub max_states: Option<usize>,
    /// The memory budget.
    #[command(flatten)]
    pub memory: MemoryArgs,
}

impl BudgetArgs {
    /// Makes the memory budget the process's ([`MemoryArgs::apply`]) and returns the bounds of
    /// the command's constructions: the state bound, and the memory budget read every 65,536
    /// states met (`checker::memory::des_limit`; `unit` names them in the reason).
    pub fn budget(&self, unit: &'static str) -> Budget {
        self.memory.apply();
        Budget {
            max_states: self.max_states,
            limit: checker::memory::des_limit(checker::memory::budget(), unit),
        }
    }
}

/// A limit (`--max-states`, `--memory`) stopped the construction of a command's result: the
/// verdict is unknown, no output was written, and `des` exits with 3. Displayed as
/// `WHAT: unknown: REASON`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Stopped {
    /// What was being built, naming the input files ("the composition of a.gen, b.gen").
    pub what: String,
    /// Why it stopped: the state bound or the memory budget, as the limit says.
    pub reason: String,
}

impl fmt::Display for Stopped {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: unknown: {}", self.what, self.reason)
    }
}

impl std::error::Error for Stopped {}

impl Stopped {
    /// `error` as the error of a command building `what`: a [`Stopped`] when a limit stopped it
    /// ([`DesError::TooLarge`], [`DesError::Stopped`]), the error itself otherwise.
    pub fn or_error(what: impl Into<String>, error: DesError) -> anyhow::Error {
        match error {
            DesError::TooLarge { .. } | DesError::Stopped(_) => Stopped {
                what: what.into(),
                reason: error.to_string(),
            }
            .into(),
            other => other.into(),
        }
    }

    /// The JSON object printed for it under `--json`:
    /// `{"verdict": "unknown", "reason": ..., "construction": ..., "output": null}`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "verdict": "unknown",
            "reason": self.reason,
            "construction": self.what,
            "output": null,
        })
    }
}

/// The input files as `des` names them in a message: `a.gen, b.gen`.
pub fn file_list(paths: &[&std::path::Path]) -> String {
    paths
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_read_in_binary_units() {
        assert_eq!(parse_size("4096"), Ok(4096));
        assert_eq!(parse_size("12G"), Ok(12 << 30));
        assert_eq!(parse_size("512m"), Ok(512 << 20));
        assert_eq!(parse_size("1.5GiB"), Ok(3 << 29));
        assert!(parse_size("12X").unwrap_err().contains("unknown unit"));
        assert!(parse_size("lots").is_err());
        assert!(parse_size("0").is_err());
        assert!(parse_size("-1G").is_err());
    }
}
