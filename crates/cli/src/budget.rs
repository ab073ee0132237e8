//! The `--memory` flag of the binaries that explore (`des check`, `verify`): the memory budget
//! of the run, held against the process's resident memory (`checker::memory`).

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
