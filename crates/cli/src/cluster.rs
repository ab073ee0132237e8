//! The flags of a distributed run, shared by `des check` and `verify` (`docs/distributed.md`):
//! `--processes N --process I --hostfile FILE` start this process as process `I` of a timely
//! cluster (one `host:port` per line of the hostfile), and `--local-processes N` starts `N`
//! processes of the same binary on loopback ports by itself (for one machine and the tests).
//! `--threads T` is then the number of workers in each process.
//!
//! Without these flags nothing changes. With them every exploration runs on the cluster
//! ([`checker::distributed`]), the result is the same as the shared-memory run's, and only
//! process 0 prints it.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use checker::distributed::{self, Cluster};

/// The distributed-run flags.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ClusterArgs {
    /// Run as one of N processes of a distributed exploration (with --process and --hostfile).
    #[arg(long, value_name = "N")]
    pub processes: Option<usize>,
    /// This process's index among --processes (0 prints the result).
    #[arg(long, value_name = "I")]
    pub process: Option<usize>,
    /// The processes' addresses: one host:port per line, in process order (timely's format).
    #[arg(long, value_name = "FILE")]
    pub hostfile: Option<PathBuf>,
    /// Start N processes of this command on loopback ports and explore across them.
    #[arg(long, value_name = "N", conflicts_with_all = ["processes", "process", "hostfile"])]
    pub local_processes: Option<usize>,
    /// Seconds to wait for every process to connect before giving up (exit code 2).
    #[arg(long, value_name = "SECS", default_value_t = 30)]
    pub connect_timeout: u64,
}

/// A started distributed session (or none): whether this process prints, and the processes it
/// started.
pub struct Session {
    /// Whether this process prints the results (process 0, or no cluster at all).
    pub primary: bool,
    children: Vec<Child>,
    hostfile: Option<PathBuf>,
}

impl ClusterArgs {
    /// Installs the cluster these flags describe (and starts the local processes), with
    /// `threads` workers per process (0: 1). An error is a usage error (bad input).
    pub fn start(&self, threads: usize) -> Result<Session, String> {
        let threads = threads.max(1);
        if let Some(n) = self.local_processes {
            if n == 0 {
                return Err("--local-processes needs at least 1 process".into());
            }
            return start_local(n, threads, self.timeout());
        }
        match (self.processes, self.process, &self.hostfile) {
            (None, None, None) => Ok(Session {
                primary: true,
                children: Vec::new(),
                hostfile: None,
            }),
            (Some(n), Some(i), Some(file)) => {
                if n == 0 {
                    return Err("--processes needs at least 1 process".into());
                }
                let mut cluster = Cluster::from_hostfile(file, n, i, threads)?;
                cluster.timeout = self.timeout();
                distributed::install(Some(cluster));
                Ok(Session {
                    primary: i == 0,
                    children: Vec::new(),
                    hostfile: None,
                })
            }
            _ => Err("--processes, --process and --hostfile go together".into()),
        }
    }
}

impl ClusterArgs {
    fn timeout(&self) -> std::time::Duration {
        std::time::Duration::from_secs(self.connect_timeout.max(1))
    }
}

/// Free loopback ports for `n` processes.
fn loopback(n: usize) -> Result<Vec<String>, String> {
    let listeners = (0..n)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0"))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("cannot find a free loopback port: {e}"))?;
    listeners
        .iter()
        .map(|l| l.local_addr().map(|a| a.to_string()))
        .collect::<Result<_, _>>()
        .map_err(|e| format!("cannot find a free loopback port: {e}"))
}

/// This process as process 0 of `n` on loopback, the other `n - 1` started as children with
/// the same arguments (their standard output discarded).
fn start_local(n: usize, threads: usize, timeout: std::time::Duration) -> Result<Session, String> {
    let addresses = loopback(n)?;
    let mut cluster = Cluster::new(addresses.clone(), 0, threads)?;
    cluster.timeout = timeout;
    if n == 1 {
        distributed::install(Some(cluster));
        return Ok(Session {
            primary: true,
            children: Vec::new(),
            hostfile: None,
        });
    }
    let hostfile = std::env::temp_dir().join(format!(
        "aviary-hosts-{}-{}",
        std::process::id(),
        addresses[0].replace([':', '.'], "-")
    ));
    std::fs::write(&hostfile, addresses.join("\n") + "\n")
        .map_err(|e| format!("{}: cannot write the hostfile: {e}", hostfile.display()))?;
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this binary: {e}"))?;
    let mut args: Vec<String> = Vec::new();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        if a == "--local-processes" {
            it.next();
        } else if !a.starts_with("--local-processes=") {
            args.push(a);
        }
    }
    let mut children = Vec::new();
    for i in 1..n {
        let child = Command::new(&exe)
            .args(&args)
            .args(["--processes", &n.to_string(), "--process", &i.to_string()])
            .arg("--hostfile")
            .arg(&hostfile)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start process {i}: {e}"))?;
        children.push(child);
    }
    distributed::install(Some(cluster));
    Ok(Session {
        primary: true,
        children,
        hostfile: Some(hostfile),
    })
}

impl Session {
    /// Waits for the started processes; an error when one of them failed.
    pub fn finish(mut self) -> Result<(), String> {
        let mut failed = Vec::new();
        for (i, child) in self.children.iter_mut().enumerate() {
            match child.wait() {
                Ok(s) if s.success() || s.code() == Some(1) => {}
                Ok(s) => failed.push(format!("process {} ended with {s}", i + 1)),
                Err(e) => failed.push(format!("process {}: {e}", i + 1)),
            }
        }
        self.children.clear();
        if failed.is_empty() {
            Ok(())
        } else {
            Err(failed.join("; "))
        }
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        // On an error of this process, the others lose it and stop by themselves; do not
        // leave them behind in any case.
        for child in &mut self.children {
            let _ = child.kill();
            let _ = child.wait();
        }
        if let Some(f) = &self.hostfile {
            let _ = std::fs::remove_file(f);
        }
    }
}
