//! The server's TCP clients, each with a bounded queue: a client that reads
//! slowly loses lines (counted), one that reads nothing for
//! [`Clients::stall`] is disconnected, and neither ever makes the server wait.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

/// One connected client.
struct Client {
    stream: TcpStream,
    peer: SocketAddr,
    queue: Vec<u8>,
    dropped_lines: u64,
    /// When it last took a byte (or connected).
    last_progress: Instant,
}

/// What the clients were given, for the last line.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Served {
    /// Clients that connected.
    pub clients: u64,
    /// Lines queued for a client.
    pub lines: u64,
    /// Lines a slow client lost.
    pub dropped_lines: u64,
    /// Clients disconnected for reading nothing.
    pub stalled: u64,
    /// Clients refused for being one too many.
    pub refused: u64,
}

/// Every client, and the listener that takes new ones.
pub struct Clients {
    listener: TcpListener,
    clients: Vec<Client>,
    /// Bytes a client may have waiting in the server (and in the kernel's send
    /// buffer, which is set to the same size).
    pub buffer_bytes: usize,
    /// How long a client may take nothing before it is disconnected.
    pub stall: Duration,
    /// Clients served at once; one more is closed as it connects.
    pub max: usize,
    /// Totals.
    pub served: Served,
}

impl Clients {
    /// Listens on `listener` (made non-blocking here).
    pub fn new(
        listener: TcpListener,
        buffer_bytes: usize,
        stall: Duration,
    ) -> anyhow::Result<Self> {
        listener.set_nonblocking(true)?;
        Ok(Clients {
            listener,
            clients: Vec::new(),
            buffer_bytes,
            stall,
            max: 16,
            served: Served::default(),
        })
    }

    /// Takes every client waiting to connect; returns their addresses, and
    /// whether each was refused for being one too many.
    pub fn accept(&mut self) -> Vec<(SocketAddr, bool)> {
        let mut new = Vec::new();
        while let Ok((stream, peer)) = self.listener.accept() {
            if self.clients.len() >= self.max {
                // Dropped: closed at once.
                self.served.refused += 1;
                new.push((peer, true));
                continue;
            }
            if stream.set_nonblocking(true).is_err() {
                continue;
            }
            let _ = stream.set_nodelay(true);
            // The kernel's own buffer bounded too, so that "waiting" means the
            // server's queue and not megabytes hidden in the socket.
            let _ = nix::sys::socket::setsockopt(
                &stream.as_fd(),
                nix::sys::socket::sockopt::SndBuf,
                &self.buffer_bytes,
            );
            self.clients.push(Client {
                stream,
                peer,
                queue: Vec::with_capacity(self.buffer_bytes),
                dropped_lines: 0,
                last_progress: Instant::now(),
            });
            self.served.clients += 1;
            new.push((peer, false));
        }
        new
    }

    /// Queues `line` for every client with room for it.
    pub fn queue(&mut self, line: &str) {
        for c in &mut self.clients {
            if c.queue.len() + line.len() <= self.buffer_bytes {
                c.queue.extend_from_slice(line.as_bytes());
                self.served.lines += 1;
            } else {
                c.dropped_lines += 1;
                self.served.dropped_lines += 1;
            }
        }
    }

    /// Sends what each client can take now, reads and discards what it sent,
    /// and drops the clients that left or stalled; returns those, with why.
    pub fn flush(&mut self) -> Vec<(SocketAddr, String)> {
        let mut gone = Vec::new();
        let stall = self.stall;
        let mut stalled = 0;
        self.clients.retain_mut(|c| match pump(c) {
            Ok(()) if c.last_progress.elapsed() > stall && !c.queue.is_empty() => {
                stalled += 1;
                gone.push((
                    c.peer,
                    format!(
                        "took nothing for {:.0} s ({} lines lost): disconnected",
                        stall.as_secs_f64(),
                        c.dropped_lines
                    ),
                ));
                false
            }
            Ok(()) => true,
            Err(e) => {
                gone.push((
                    c.peer,
                    format!("left ({e}; {} lines lost)", c.dropped_lines),
                ));
                false
            }
        });
        self.served.stalled += stalled;
        gone
    }

    /// Clients connected now.
    pub fn connected(&self) -> usize {
        self.clients.len()
    }
}

/// One client's round: write what it takes, read what it says.
fn pump(c: &mut Client) -> std::io::Result<()> {
    while !c.queue.is_empty() {
        match c.stream.write(&c.queue) {
            Ok(0) => return Err(ErrorKind::WriteZero.into()),
            Ok(n) => {
                c.queue.drain(..n);
                c.last_progress = Instant::now();
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => break,
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    if c.queue.is_empty() {
        c.last_progress = Instant::now();
    }
    // Nothing a client sends is a command here; it is read so that its
    // buffers never fill, and an end of stream is its leaving. At most
    // READ_PER_ROUND a round: a client that sends without end must not keep
    // the server from the others.
    let mut sink = [0u8; 512];
    let mut read = 0;
    while read < READ_PER_ROUND {
        match c.stream.read(&mut sink) {
            Ok(0) => return Err(ErrorKind::UnexpectedEof.into()),
            Ok(n) => read += n,
            Err(e) if e.kind() == ErrorKind::WouldBlock => return Ok(()),
            Err(e) if e.kind() == ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(())
}

/// Bytes read from one client in one round.
const READ_PER_ROUND: usize = 64 * 1024;
