//! The socket transports: Unix domain datagrams and UDP on loopback, blocking or
//! polled, the sequence number in the first 8 bytes of a payload-sized datagram.

use std::io::ErrorKind;
use std::net::UdpSocket;
use std::os::unix::net::UnixDatagram;
use std::path::Path;

use super::{Payload, Transport, ANSWER_TIMEOUT};

/// A bound socket of either kind.
pub enum Socket {
    /// Unix domain datagram, connected to the peer.
    Uds(UnixDatagram),
    /// UDP, connected to the peer.
    Udp(UdpSocket),
}

fn io(what: &str, e: std::io::Error) -> String {
    format!("{what}: {e}")
}

/// The Unix socket path of one side in `dir`.
pub fn uds_path(dir: &Path, ping: bool) -> std::path::PathBuf {
    dir.join(if ping { "ping.sock" } else { "pong.sock" })
}

/// Binds this side's socket: a path in `dir` for UDS, an ephemeral loopback port
/// for UDP. Returns the socket and what the peer needs to reach it.
pub fn bind(t: Transport, dir: &Path, ping: bool) -> Result<(Socket, String), String> {
    match t {
        Transport::Uds | Transport::UdsPoll => {
            let path = uds_path(dir, ping);
            let _ = std::fs::remove_file(&path);
            let s = UnixDatagram::bind(&path).map_err(|e| io("binding a Unix socket", e))?;
            Ok((Socket::Uds(s), path.display().to_string()))
        }
        _ => {
            let s = UdpSocket::bind("127.0.0.1:0").map_err(|e| io("binding UDP", e))?;
            let addr = s.local_addr().map_err(|e| io("UDP address", e))?;
            Ok((Socket::Udp(s), addr.to_string()))
        }
    }
}

impl Socket {
    /// Connects to the peer's address (a path or host:port).
    pub fn connect(&self, peer: &str) -> Result<(), String> {
        match self {
            Socket::Uds(s) => s
                .connect(peer)
                .map_err(|e| io("connecting the Unix socket", e)),
            Socket::Udp(s) => s.connect(peer).map_err(|e| io("connecting UDP", e)),
        }
    }

    /// Sets polling (non-blocking) or blocking with the answer timeout.
    pub fn set_polling(&self, polling: bool) -> Result<(), String> {
        let r = match self {
            Socket::Uds(s) => s
                .set_nonblocking(polling)
                .and_then(|_| s.set_read_timeout(Some(ANSWER_TIMEOUT))),
            Socket::Udp(s) => s
                .set_nonblocking(polling)
                .and_then(|_| s.set_read_timeout(Some(ANSWER_TIMEOUT))),
        };
        r.map_err(|e| io("setting the socket mode", e))
    }

    fn send(&self, buf: &[u8]) {
        let _ = match self {
            Socket::Uds(s) => s.send(buf),
            Socket::Udp(s) => s.send(buf),
        };
    }

    fn recv(&self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self {
            Socket::Uds(s) => s.recv(buf),
            Socket::Udp(s) => s.recv(buf),
        }
    }
}

/// Runs one side over `socket`: `ping` true measures, false echoes.
pub fn run_side(
    socket: &Socket,
    t: Transport,
    p: Payload,
    ping: bool,
    (warmup, samples): (u64, u64),
) -> Result<Option<hdrhistogram::Histogram<u64>>, String> {
    let polling = matches!(t, Transport::UdsPoll | Transport::UdpPoll);
    socket.set_polling(polling)?;
    let mut out = vec![0u8; p.bytes()];
    let mut inp = vec![0u8; p.bytes()];
    let send = |seq: u64| {
        out[..8].copy_from_slice(&seq.to_le_bytes());
        socket.send(&out);
    };
    let receive = || {
        let until = rt_shell::monotonic_ns() + ANSWER_TIMEOUT.as_nanos() as u64;
        loop {
            match socket.recv(&mut inp) {
                Ok(n) if n >= 8 => {
                    let mut b = [0u8; 8];
                    b.copy_from_slice(&inp[..8]);
                    return Some(u64::from_le_bytes(b));
                }
                Ok(_) => continue,
                Err(e) if e.kind() == ErrorKind::WouldBlock && rt_shell::monotonic_ns() < until => {
                    std::hint::spin_loop();
                }
                Err(_) => return None,
            }
        }
    };
    if ping {
        super::ping_loop(warmup, samples, send, receive).map(Some)
    } else {
        super::pong_loop(send, receive);
        Ok(None)
    }
}
