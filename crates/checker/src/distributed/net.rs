//! The cluster's connections: the sockets between processes, opened here with a deadline
//! instead of timely's own `create_sockets` (which retries forever and prints its retries on
//! standard output), then handed to timely's networking; and the handling of a lost process.
//!
//! The handshake is timely's: process `i` connects to every process `j < i` and sends its index
//! as a big-endian `u64`, and accepts a connection from every process `j > i` on its own
//! address.
//!
//! A process that dies closes its sockets; timely's receive thread then panics with "timely
//! communication error" (an end of stream without timely's shutdown message), and the workers
//! reading its queues panic too. A panic hook turns a panic of a worker, or of a network thread
//! while a run is in progress, into one line on standard error and exit code 3: never a hang,
//! never a verdict.

use std::cell::Cell;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream, ToSocketAddrs};
use std::sync::Once;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use super::Cluster;

/// The distributed runs in progress in this process.
static RUNNING: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread is a worker of a distributed run.
    static WORKER: Cell<bool> = const { Cell::new(false) };
}

/// Marks the calling thread as a worker of a distributed run (its panics end the process).
pub(crate) fn mark_worker() {
    WORKER.with(|w| w.set(true));
}

/// Whether a panic on the calling thread belongs to a distributed run: a worker, or one of
/// timely's network threads while a run is in progress.
fn in_run() -> bool {
    let name = std::thread::current()
        .name()
        .unwrap_or_default()
        .to_string();
    WORKER.with(Cell::get) || (RUNNING.load(Ordering::SeqCst) > 0 && name.starts_with("timely:"))
}

/// The exit code of a process that lost another process of its cluster.
pub const LOST_PROCESS_EXIT: i32 = 3;

/// Installs (once) the panic hook that ends the process with one line and exit code
/// [`LOST_PROCESS_EXIT`] when a panic happens during a distributed run; other panics go to the
/// previous hook.
pub(crate) fn install_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !in_run() {
                previous(info);
                return;
            }
            let what = info
                .payload()
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| info.payload().downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "a worker panicked".into());
            let lost = what.contains("timely communication error") || what.contains("poisoned");
            let line = if lost {
                format!(
                    "distributed run aborted: lost contact with another process ({})",
                    what.lines().next().unwrap_or_default()
                )
            } else {
                format!(
                    "distributed run aborted: {}",
                    what.lines().next().unwrap_or_default()
                )
            };
            eprintln!("{}: {line}", program());
            std::process::exit(LOST_PROCESS_EXIT);
        }));
    });
}

/// The name of the running binary, for error lines.
fn program() -> String {
    std::env::args()
        .next()
        .and_then(|a| {
            std::path::Path::new(&a)
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "checker".into())
}

/// Marks a distributed run in progress while alive.
pub(crate) struct Running;

impl Running {
    pub(crate) fn start() -> Self {
        install_hook();
        RUNNING.fetch_add(1, Ordering::SeqCst);
        Running
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        RUNNING.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Opens the sockets of process `cluster.process` to every other process: `None` at its own
/// position. Fails (never hangs) when a process cannot be reached within `cluster.timeout`.
pub(crate) fn connect(cluster: &Cluster) -> Result<Vec<Option<TcpStream>>, String> {
    let me = cluster.process;
    let n = cluster.addresses.len();
    let deadline = Instant::now() + cluster.timeout;
    let own = &cluster.addresses[me];
    let listener = if me + 1 < n {
        let l = TcpListener::bind(own)
            .map_err(|e| format!("cannot listen on {own} (process {me}): {e}"))?;
        l.set_nonblocking(true)
            .map_err(|e| format!("cannot listen on {own}: {e}"))?;
        Some(l)
    } else {
        None
    };
    let mut sockets: Vec<Option<TcpStream>> = (0..n).map(|_| None).collect();
    for (j, address) in cluster.addresses.iter().enumerate().take(me) {
        let addr = address
            .to_socket_addrs()
            .map_err(|e| format!("bad address '{address}' of process {j}: {e}"))?
            .next()
            .ok_or_else(|| format!("bad address '{address}' of process {j}: no address"))?;
        let stream = loop {
            match TcpStream::connect_timeout(&addr, Duration::from_millis(500)) {
                Ok(s) => break s,
                Err(e) => {
                    if Instant::now() >= deadline {
                        return Err(format!(
                            "cannot reach process {j} at {address} within {} s: {e}",
                            cluster.timeout.as_secs()
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(20));
                }
            }
        };
        let mut stream = stream;
        stream
            .set_nodelay(true)
            .and_then(|()| stream.write_all(&(me as u64).to_be_bytes()))
            .map_err(|e| format!("cannot reach process {j} at {address}: {e}"))?;
        sockets[j] = Some(stream);
    }
    if let Some(listener) = listener {
        let mut missing = n - me - 1;
        while missing > 0 {
            match listener.accept() {
                Ok((mut stream, _)) => {
                    let mut id = [0u8; 8];
                    stream
                        .set_nonblocking(false)
                        .and_then(|()| stream.set_read_timeout(Some(cluster.timeout)))
                        .and_then(|()| stream.read_exact(&mut id))
                        .and_then(|()| stream.set_read_timeout(None))
                        .and_then(|()| stream.set_nodelay(true))
                        .map_err(|e| format!("bad connection on {own}: {e}"))?;
                    let id = u64::from_be_bytes(id) as usize;
                    if id <= me || id >= n || sockets[id].is_some() {
                        return Err(format!(
                            "unexpected connection on {own} from a process claiming index {id}"
                        ));
                    }
                    sockets[id] = Some(stream);
                    missing -= 1;
                }
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    if Instant::now() >= deadline {
                        let absent: Vec<String> = (me + 1..n)
                            .filter(|&j| sockets[j].is_none())
                            .map(|j| j.to_string())
                            .collect();
                        return Err(format!(
                            "process(es) {} did not connect to {own} within {} s",
                            absent.join(", "),
                            cluster.timeout.as_secs()
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
                Err(e) => return Err(format!("cannot accept on {own}: {e}")),
            }
        }
    }
    Ok(sockets)
}
