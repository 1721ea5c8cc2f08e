//! `ipc-pingpong`: round trips between two processes for the ship-state sample,
//! 1 KiB and 64 KiB, over iceoryx2 (polling, event with ppoll, WaitSet), Unix
//! domain datagram sockets and UDP on loopback, one harness for all.
#![allow(clippy::disallowed_methods)] // benchmarks time things

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use bench::harness::{report, Series};
use bench::pingpong::{iox, sockets, unsupported, Payload, Transport};
use bench::rt::RtArgs;
use clap::Parser;

#[derive(Parser)]
#[command(about = "round trips between two processes over iceoryx2, Unix sockets and UDP")]
struct Args {
    /// Transports (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    transport: Vec<Transport>,
    /// Payloads (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    payload: Vec<Payload>,
    /// Recorded round trips per transport and payload.
    #[arg(long, default_value_t = 100_000)]
    samples: u64,
    /// Round trips before recording.
    #[arg(long, default_value_t = 1_000)]
    warmup: u64,
    /// A short smoke run (500 round trips each): checks that it works, not the numbers.
    #[arg(long)]
    quick: bool,
    /// Output folder.
    #[arg(long, default_value = "out/bench/ipc-pingpong")]
    out: PathBuf,
    /// Also write the table, headed by this command, the commit and the machine,
    /// into this Markdown file (a page of `docs/results/`).
    #[arg(long, value_name = "FILE")]
    write_docs: Option<PathBuf>,
    #[command(flatten)]
    rt: RtArgs,
    /// Internal: run as the echoing side.
    #[arg(long, hide = true)]
    pong: bool,
    /// Internal: the iceoryx2 prefix, socket folder and peer address of a pong side.
    #[arg(long, hide = true, num_args = 3, value_names = ["PREFIX", "DIR", "PEER"])]
    with: Vec<String>,
}

fn main() -> anyhow::Result<()> {
    let a = Args::parse();
    let machine = helm_report::machine::Machine::at_start();
    if a.pong {
        return pong(&a);
    }
    let page = bench::harness::page("ipc-pingpong", a.write_docs.as_deref(), &machine);
    anyhow::ensure!(a.samples > 0, "--samples: expected at least 1");
    let transports = if a.transport.is_empty() {
        Transport::ALL.to_vec()
    } else {
        a.transport.clone()
    };
    let payloads = if a.payload.is_empty() {
        Payload::ALL.to_vec()
    } else {
        a.payload.clone()
    };
    let counts = if a.quick {
        (50, 500)
    } else {
        (a.warmup, a.samples)
    };
    let _rt = a.rt.apply(0);
    let mut series = Vec::new();
    for &t in &transports {
        for &p in &payloads {
            let name = format!("{}-{}", t.name(), p.name());
            eprintln!("ipc-pingpong: {name}: {} round trips", counts.1);
            let (histogram, note) = match unsupported(t, p) {
                Some(why) => (None, Some(why.to_string())),
                None => match ping(&a, t, p, counts) {
                    Ok(h) => (Some(h), None),
                    Err(e) => (None, Some(e)),
                },
            };
            series.push(Series {
                name,
                histogram,
                note,
            });
        }
    }
    let conditions = serde_json::json!({
        "measure": "round trip (ns recorded, us reported): send k, receive k back",
        "samples": counts.1,
        "warmup": counts.0,
        "quick": a.quick,
        "realtime": a.rt,
        "pinning": if a.rt.pin { "ping CPU 0, pong CPU 1" } else { "none" },
    });
    let title = "ipc-pingpong: round trip";
    let table = report(&a.out, title, &conditions, &series, machine)?;
    if let Some(p) = page {
        p.write(title, &bench::harness::page_body(&conditions, &table))?;
    }
    plot_by_payload(&a.out, &payloads, &series)
}

/// One figure per payload with every transport's round trips.
#[cfg(feature = "plots")]
fn plot_by_payload(out: &Path, payloads: &[Payload], series: &[Series]) -> anyhow::Result<()> {
    for p in payloads {
        let suffix = format!("-{}", p.name());
        let drawn: Vec<(String, &hdrhistogram::Histogram<u64>)> = series
            .iter()
            .filter(|s| s.name.ends_with(&suffix))
            .filter_map(|s| {
                Some((
                    s.name.trim_end_matches(&suffix).to_string(),
                    s.histogram.as_ref()?,
                ))
            })
            .collect();
        if drawn.is_empty() {
            continue;
        }
        let path = out.join(format!("percentiles-{}.png", p.name()));
        bench::harness::draw(
            &path,
            format!(
                "round trip between two processes, {} payload ({} bytes)",
                p.name(),
                p.bytes()
            ),
            drawn,
        )?;
    }
    Ok(())
}

#[cfg(not(feature = "plots"))]
fn plot_by_payload(_: &Path, _: &[Payload], _: &[Series]) -> anyhow::Result<()> {
    Ok(())
}

/// One series: starts the pong side, measures, stops it.
fn ping(
    a: &Args,
    t: Transport,
    p: Payload,
    counts: (u64, u64),
) -> Result<hdrhistogram::Histogram<u64>, String> {
    let prefix = format!(
        "hmbench{}x{}",
        std::process::id(),
        rt_shell::monotonic_ns() % 1_000_000_000
    );
    let dir = std::env::temp_dir().join(&prefix);
    std::fs::create_dir_all(&dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
    let result = if t.name().starts_with("iox") {
        let services = iox::create(&prefix, p)?;
        let mut child = spawn_pong(a, t, p, &prefix, &dir, "-")?;
        let r =
            wait_ready(&mut child).and_then(|_| iox::run_side(&services.node, t, p, true, counts));
        finish(child);
        drop(services);
        let _ = rt_shell::ipc::remove_domain_segment(&prefix);
        r
    } else {
        let (socket, address) = sockets::bind(t, &dir, true)?;
        let mut child = spawn_pong(a, t, p, &prefix, &dir, &address)?;
        let r = wait_ready(&mut child)
            .and_then(|peer| socket.connect(&peer))
            .and_then(|_| sockets::run_side(&socket, t, p, true, counts));
        finish(child);
        r
    };
    let _ = std::fs::remove_dir_all(&dir);
    result?.ok_or_else(|| "the ping side measured nothing".to_string())
}

fn spawn_pong(
    a: &Args,
    t: Transport,
    p: Payload,
    prefix: &str,
    dir: &Path,
    peer: &str,
) -> Result<Child, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    Command::new(exe)
        .arg("--pong")
        .args(["--transport", t.name(), "--payload", p.name()])
        .arg("--with")
        .args([prefix, &dir.display().to_string(), peer])
        .args(a.rt.to_args())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("starting the pong side: {e}"))
}

/// Reads the pong side's `ready [ADDRESS]` line; returns the address.
fn wait_ready(child: &mut Child) -> Result<String, String> {
    let out = child.stdout.take().ok_or("no stdout from the pong side")?;
    let mut line = String::new();
    BufReader::new(out)
        .read_line(&mut line)
        .map_err(|e| format!("reading the pong side: {e}"))?;
    let rest = line
        .trim()
        .strip_prefix("ready")
        .ok_or_else(|| format!("pong side said `{}`", line.trim()))?;
    Ok(rest.trim().to_string())
}

fn finish(mut child: Child) {
    let t = std::time::Instant::now();
    while t.elapsed() < std::time::Duration::from_secs(5) {
        if let Ok(Some(_)) = child.try_wait() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// The echoing side, on CPU 1 when pinning.
fn pong(a: &Args) -> anyhow::Result<()> {
    let _rt = a.rt.apply(1);
    let (t, p) = (a.transport[0], a.payload[0]);
    let [prefix, dir, peer] = a.with.as_slice() else {
        anyhow::bail!("--pong needs --with PREFIX DIR PEER");
    };
    if t.name().starts_with("iox") {
        let node = rt_shell::ipc::node(prefix, "pong")?;
        iox::run_side(&node, t, p, false, (0, 0)).map_err(anyhow::Error::msg)?;
    } else {
        let (socket, address) =
            sockets::bind(t, Path::new(dir), false).map_err(anyhow::Error::msg)?;
        socket.connect(peer).map_err(anyhow::Error::msg)?;
        println!("ready {address}");
        sockets::run_side(&socket, t, p, false, (0, 0)).map_err(anyhow::Error::msg)?;
    }
    Ok(())
}
