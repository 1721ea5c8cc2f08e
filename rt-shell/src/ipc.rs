//! iceoryx2 plumbing: a node under a run's prefix, and topics that pair a
//! publish/subscribe service with an event service of the same name, so a
//! receiver can sleep until a sample arrives instead of polling.

use std::fmt::Debug;
use std::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

/// The node type used everywhere.
pub type IpcNode = Node<ipc::Service>;

/// Samples a loop process's subscriber can hold before the oldest is overwritten.
pub const SUBSCRIBER_BUFFER: usize = 256;

/// Samples the supervisor's subscribers can hold. It is not real-time and may be
/// starved: under `stress-ng --cpu 2` at a 0.5 ms period, 256 samples (128 ms) were
/// not enough, it lost states, and every state lost is a row it cannot write.
/// 8192 are 4 s at 0.5 ms.
pub const WATCHER_BUFFER: usize = 8192;

/// An IPC set-up failure: what was being done, with iceoryx2's own typed error as
/// the source.
#[derive(Debug, thiserror::Error)]
#[error("{what}: {source}")]
pub struct IpcError {
    /// What was attempted, e.g. `opening service helmsman/ship_state`.
    pub what: String,
    /// The iceoryx2 error.
    #[source]
    pub source: Box<dyn std::error::Error + Send + Sync>,
}

fn err(what: impl Into<String>, e: impl std::error::Error + Send + Sync + 'static) -> IpcError {
    IpcError {
        what: what.into(),
        source: Box::new(e),
    }
}

/// Creates a node whose services live under `prefix` (one prefix per run, so
/// parallel and crashed runs never meet). iceoryx2 handles SIGINT/SIGTERM: check
/// [`termination_requested`].
pub fn node(prefix: &str, name: &str) -> Result<IpcNode, IpcError> {
    node_with(prefix, name, SignalHandlingMode::HandleTerminationRequests)
}

/// A node for a process that takes its signals itself (the supervisor, which
/// must also see SIGHUP and a signal that arrives before any node exists):
/// iceoryx2 installs no handler for it, and [`termination_requested`] never sees
/// a signal through it.
pub fn node_without_signal_handling(prefix: &str, name: &str) -> Result<IpcNode, IpcError> {
    node_with(prefix, name, SignalHandlingMode::Disabled)
}

fn node_with(prefix: &str, name: &str, mode: SignalHandlingMode) -> Result<IpcNode, IpcError> {
    // iceoryx2 warns that no config file was loaded on every start; its defaults are
    // what we want. IOX2_LOG_LEVEL still raises the level.
    set_log_level_from_env_or(LogLevel::Error);
    let config = config_for(prefix)?;
    let node_name = NodeName::new(name).map_err(|e| err(format!("node name `{name}`"), e))?;
    let made = NodeBuilder::new()
        .config(&config)
        .name(&node_name)
        .signal_handling_mode(mode)
        .create::<ipc::Service>()
        .map_err(|e| err(format!("creating node {name}"), e))?;
    restrict_domain_segment(prefix)?;
    Ok(made)
}

/// Moves the folder of a run's sockets and service files (iceoryx2's root,
/// `/tmp/iceoryx2/` by default) elsewhere, e.g. to `$XDG_RUNTIME_DIR/iceoryx2`.
/// Every process of a run inherits it from the supervisor.
pub const IPC_ROOT_ENV: &str = "HELMSMAN_IPC_ROOT";

/// iceoryx2's configuration for a run under `prefix`: its defaults, the root
/// from [`IPC_ROOT_ENV`] if set, and only once that root has been checked.
fn config_for(prefix: &str) -> Result<Config, IpcError> {
    use std::os::unix::ffi::OsStrExt;
    let mut config = Config::global_config().clone();
    if let Some(root) = std::env::var_os(IPC_ROOT_ENV) {
        let mut bytes = root.as_bytes().to_vec();
        if !bytes.ends_with(b"/") {
            bytes.push(b'/');
        }
        let path = <iceoryx2::prelude::Path as SemanticString<_>>::new(&bytes)
            .map_err(|e| err(format!("{IPC_ROOT_ENV}={}", root.to_string_lossy()), e))?;
        config.global.set_root_path(&path);
    }
    let root = std::path::PathBuf::from(std::ffi::OsStr::from_bytes(
        config.global.root_path().as_bytes(),
    ));
    check_root(&root)?;
    config.global.prefix =
        FileName::new(prefix.as_bytes()).map_err(|e| err(format!("prefix `{prefix}`"), e))?;
    Ok(config)
}

/// Refuses an IPC root that another user could change: one that is not a plain
/// folder (a link, a file), belongs to someone else, or is writable by group or
/// others. Whoever can write there can delete the run's event sockets and so
/// silence its wake-ups. A root that does not exist yet is iceoryx2's to create
/// (it makes it 0750).
fn check_root(root: &std::path::Path) -> Result<(), IpcError> {
    use std::os::unix::fs::MetadataExt;
    let what = || format!("the IPC root {}", root.display());
    let meta = match std::fs::symlink_metadata(root) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(err(what(), e)),
    };
    let me = nix::unistd::geteuid().as_raw();
    let problem = if meta.file_type().is_symlink() || !meta.is_dir() {
        Some("is not a folder (a link or a file)".to_string())
    } else if meta.uid() != me {
        Some(format!(
            "belongs to user {}, not to this one ({me})",
            meta.uid()
        ))
    } else if meta.mode() & 0o022 != 0 {
        Some(format!(
            "is writable by others (mode {:o})",
            meta.mode() & 0o7777
        ))
    } else {
        None
    };
    match problem {
        None => Ok(()),
        Some(p) => Err(err(
            what(),
            std::io::Error::other(format!(
                "{p}: another user could delete this run's sockets. Remove it if it is stale, or set {IPC_ROOT_ENV} to a folder of your own (e.g. {IPC_ROOT_ENV}=$XDG_RUNTIME_DIR/iceoryx2)"
            )),
        )),
    }
}

/// iceoryx2 creates a domain's management segment world-writable (0666, whatever
/// the umask), and another local user who overwrites it breaks every later node of
/// the run. It is made the owner's alone right after the first node creates it;
/// one that belongs to another user (planted before the run) is refused. The
/// other files of a run are 0600 or 0400 already.
fn restrict_domain_segment(prefix: &str) -> Result<(), IpcError> {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    let me = nix::unistd::geteuid().as_raw();
    for path in shm_files(prefix) {
        if !path.to_string_lossy().ends_with("global_mgmt") {
            continue;
        }
        let Ok(meta) = std::fs::metadata(&path) else {
            continue;
        };
        if meta.uid() != me {
            let owner =
                std::io::Error::other(format!("owned by user {}, not this one", meta.uid()));
            return Err(err(
                format!("joining the run's management segment {}", path.display()),
                owner,
            ));
        }
        if meta.mode() & 0o077 != 0 {
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600))
                .map_err(|e| err(format!("making {} owner-only", path.display()), e))?;
        }
    }
    Ok(())
}

/// Set once a termination request has been seen: iceoryx2 reports a signal to
/// one `wait` only, and a loop that asks twice (whether to stop, then with which
/// exit code) must get the same answer both times.
static TERMINATION_SEEN: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// The files in `/dev/shm` whose names start with `prefix`: a run's shared memory
/// (its management segment, data segments and connections).
pub fn shm_files(prefix: &str) -> Vec<std::path::PathBuf> {
    std::fs::read_dir("/dev/shm").map_or_else(
        |_| Vec::new(),
        |d| {
            d.filter_map(|e| e.ok())
                .filter(|e| e.file_name().to_string_lossy().starts_with(prefix))
                .map(|e| e.path())
                .collect()
        },
    )
}

/// True once SIGINT or SIGTERM has been received, and from then on.
pub fn termination_requested(node: &IpcNode) -> bool {
    use std::sync::atomic::Ordering;
    if TERMINATION_SEEN.load(Ordering::Relaxed) {
        return true;
    }
    let now = node.wait(Duration::ZERO).is_err();
    if now {
        TERMINATION_SEEN.store(true, Ordering::Relaxed);
    }
    now
}

/// How many publishers a topic allows.
#[derive(Debug, Clone, Copy)]
pub struct TopicLimits {
    /// Publishers (1 for the data topics).
    pub max_publishers: usize,
    /// Subscribers.
    pub max_subscribers: usize,
    /// Samples a new subscriber receives on connecting (1 lets a restarted process
    /// see the last state or command at once).
    pub history: usize,
    /// The deepest buffer a subscriber may ask for: [`WATCHER_BUFFER`] where the
    /// supervisor must keep up with every sample of the loop, less for a topic
    /// of a few samples a run, since every publisher's shared memory grows with
    /// it.
    pub subscriber_buffer: usize,
}

/// Keeps a created topic's services alive: iceoryx2 removes a service when its
/// last owner goes, so the supervisor holds these for the whole run.
pub struct TopicOwner {
    _pubsub: Box<dyn std::any::Any>,
    _event: iceoryx2::service::port_factory::event::PortFactory<ipc::Service>,
}

/// Creates the pub/sub and event services of a topic (the supervisor does this,
/// before any process starts, so the limits are the supervisor's).
pub fn create_topic<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &IpcNode,
    name: &str,
    limits: TopicLimits,
) -> Result<TopicOwner, IpcError> {
    let sname = ServiceName::new(name).map_err(|e| err(format!("service name {name}"), e))?;
    let pubsub = node
        .service_builder(&sname)
        .publish_subscribe::<T>()
        .max_publishers(limits.max_publishers)
        .max_subscribers(limits.max_subscribers)
        .subscriber_max_buffer_size(limits.subscriber_buffer)
        .history_size(limits.history)
        .enable_safe_overflow(true)
        .create()
        .map_err(|e| err(format!("creating service {name}"), e))?;
    let event = node
        .service_builder(&sname)
        .event()
        .max_notifiers(limits.max_publishers.max(1) + 1)
        .max_listeners(limits.max_subscribers.max(1))
        .create()
        .map_err(|e| err(format!("creating event service {name}"), e))?;
    Ok(TopicOwner {
        _pubsub: Box::new(pubsub),
        _event: event,
    })
}

/// Opens the pub/sub and event services of an existing topic.
fn open_services<T: Debug + ZeroCopySend + Copy + 'static>(
    node: &IpcNode,
    name: &str,
) -> Result<(PubSubFactory<T>, EventFactory), IpcError> {
    let sname = ServiceName::new(name).map_err(|e| err(format!("service name {name}"), e))?;
    let ps = node
        .service_builder(&sname)
        .publish_subscribe::<T>()
        .open()
        .map_err(|e| err(format!("opening service {name}"), e))?;
    let ev = node
        .service_builder(&sname)
        .event()
        .open()
        .map_err(|e| err(format!("opening event service {name}"), e))?;
    Ok((ps, ev))
}

type PubSubFactory<T> =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, T, ()>;
type EventFactory = iceoryx2::service::port_factory::event::PortFactory<ipc::Service>;

/// How a receiver waits for its next sample. Three processes share two cores,
/// so spinning is a trade of CPU for latency (docs/real-time-loop.md, "Waiting strategies").
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum WaitStrategy {
    /// Sleep on the event service's socket (`ppoll`) until notified.
    Event,
    /// Poll the subscriber without sleeping until a sample or the timeout.
    Spin,
    /// Poll for a bounded time, then sleep on the socket.
    Hybrid,
}

/// A wait strategy with its spin bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WaitMode {
    /// The strategy.
    pub strategy: WaitStrategy,
    /// How long `Hybrid` spins before sleeping.
    pub spin: Duration,
}

impl WaitMode {
    /// Sleep on the event, no spinning.
    pub const EVENT: WaitMode = WaitMode {
        strategy: WaitStrategy::Event,
        spin: Duration::ZERO,
    };
}

/// The sending end of a topic: a publisher and a notifier that wakes the
/// receivers.
pub struct Sender<T: Debug + ZeroCopySend + Copy + 'static> {
    publisher: Publisher<ipc::Service, T, ()>,
    notifier: Notifier<ipc::Service>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Sender<T> {
    /// Opens the sending end of an existing topic (created by the supervisor).
    /// Fails when the topic already has its publishers.
    pub fn open(node: &IpcNode, name: &str) -> Result<Self, IpcError> {
        let (ps, ev) = open_services::<T>(node, name)?;
        Ok(Sender {
            publisher: ps
                .publisher_builder()
                .create()
                .map_err(|e| err(format!("creating a publisher on {name}"), e))?,
            notifier: ev
                .notifier_builder()
                .create()
                .map_err(|e| err(format!("creating a notifier on {name}"), e))?,
        })
    }

    /// Publishes `value` and wakes the receivers. Returns false if it failed.
    pub fn send(&self, value: T) -> bool {
        let sent = match self.publisher.loan_uninit() {
            Ok(sample) => sample.write_payload(value).send().is_ok(),
            Err(_) => false,
        };
        let _ = self.notifier.notify();
        sent
    }

    /// Connects subscribers that appeared since the last send and hands them the
    /// history (iceoryx2 does this only on send): call while waiting, so a
    /// restarted peer gets the last sample at once.
    pub fn refresh(&self) {
        use iceoryx2::port::update_connections::UpdateConnections;
        let _ = self.publisher.update_connections();
    }
}

/// The receiving end of a topic: a subscriber and a listener to sleep on.
pub struct Receiver<T: Debug + ZeroCopySend + Copy + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Listener<ipc::Service>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Receiver<T> {
    /// Opens the receiving end of an existing topic (created by the supervisor).
    pub fn open(node: &IpcNode, name: &str) -> Result<Self, IpcError> {
        Self::open_with_buffer(node, name, SUBSCRIBER_BUFFER)
    }

    /// Like [`Receiver::open`], with the supervisor's deep buffer
    /// ([`WATCHER_BUFFER`]).
    pub fn open_watcher(node: &IpcNode, name: &str) -> Result<Self, IpcError> {
        Self::open_with_buffer(node, name, WATCHER_BUFFER)
    }

    fn open_with_buffer(node: &IpcNode, name: &str, buffer: usize) -> Result<Self, IpcError> {
        let (ps, ev) = open_services::<T>(node, name)?;
        Ok(Receiver {
            subscriber: ps
                .subscriber_builder()
                .buffer_size(buffer)
                .create()
                .map_err(|e| err(format!("creating a subscriber on {name}"), e))?,
            listener: ev
                .listener_builder()
                .create()
                .map_err(|e| err(format!("creating a listener on {name}"), e))?,
        })
    }

    /// Whether a sample is waiting to be drained.
    pub fn has_samples(&self) -> bool {
        self.subscriber.has_samples().unwrap_or(false)
    }

    /// Waits for a sample as `mode` says, at most `timeout`.
    pub fn wait_with(&self, mode: WaitMode, timeout: Duration) {
        match mode.strategy {
            WaitStrategy::Event => self.wait(timeout),
            WaitStrategy::Spin => {
                self.spin(timeout);
            }
            WaitStrategy::Hybrid => {
                let spun = mode.spin.min(timeout);
                if !self.spin(spun) {
                    self.wait(timeout - spun);
                }
            }
        }
    }

    /// Polls for a sample for at most `limit`; true if one came.
    fn spin(&self, limit: Duration) -> bool {
        let until = crate::monotonic_ns() + limit.as_nanos() as u64;
        loop {
            if self.has_samples() {
                return true;
            }
            if crate::monotonic_ns() >= until {
                return false;
            }
            std::hint::spin_loop();
        }
    }

    /// Attaches this receiver's listener to a WaitSet (for the benchmarks, which
    /// compare it with the `ppoll` wait).
    pub fn attach_to<'w>(
        &'w self,
        waitset: &'w iceoryx2::waitset::WaitSet<ipc::Service>,
    ) -> Result<iceoryx2::waitset::WaitSetGuard<'w, 'w, ipc::Service>, IpcError> {
        waitset
            .attach_notification(&self.listener)
            .map_err(|e| err("attaching a listener to a WaitSet", e))
    }

    /// Consumes the pending notifications, so the next wait blocks again.
    pub fn clear_notifications(&self) {
        let _ = self.listener.try_wait(|_| {});
    }

    /// Calls `f` for every sample received since the last call, oldest first.
    pub fn drain(&self, mut f: impl FnMut(T)) {
        while let Ok(Some(sample)) = self.subscriber.receive() {
            f(*sample);
        }
    }

    /// Sleeps until a notification arrives or `timeout` passes (then drains the
    /// listener, so the next wait blocks again).
    ///
    /// iceoryx2 0.10's `Listener::timed_wait` blocked about 8 ms whatever timeout
    /// it was given (measured here: 100 us -> 8.3 ms), which made the plant
    /// oversleep its tick whenever a command was late. So this waits on the
    /// listener's socket with `ppoll`, which honours a nanosecond timeout.
    pub fn wait(&self, timeout: Duration) {
        if poll_readable(&self.listener, timeout) {
            let _ = self.listener.try_wait(|_| {});
        }
    }
}

/// A subscriber without a listener, for an observer outside the loop (`supervisor
/// watch`): it polls at its own pace, and since it has no listener the loop's
/// notifications do not reach it; a publisher's only extra work is one more
/// queue to put each sample's offset in. A watcher that falls behind loses its
/// oldest samples (iceoryx2's safe overflow), never slows the publisher.
pub struct Tap<T: Debug + ZeroCopySend + Copy + 'static> {
    subscriber: Subscriber<ipc::Service, T, ()>,
}

impl<T: Debug + ZeroCopySend + Copy + 'static> Tap<T> {
    /// Opens a tap on an existing topic, with the supervisor's deep buffer.
    pub fn open(node: &IpcNode, name: &str) -> Result<Self, IpcError> {
        Self::open_with_buffer(node, name, WATCHER_BUFFER)
    }

    /// Opens a tap on a topic of a few samples a run, with the loop's buffer
    /// ([`SUBSCRIBER_BUFFER`]).
    pub fn open_shallow(node: &IpcNode, name: &str) -> Result<Self, IpcError> {
        Self::open_with_buffer(node, name, SUBSCRIBER_BUFFER)
    }

    fn open_with_buffer(node: &IpcNode, name: &str, buffer: usize) -> Result<Self, IpcError> {
        let (ps, _) = open_services::<T>(node, name)?;
        Ok(Tap {
            subscriber: ps
                .subscriber_builder()
                .buffer_size(buffer)
                .create()
                .map_err(|e| err(format!("creating a subscriber on {name}"), e))?,
        })
    }

    /// Calls `f` for every sample received since the last call, oldest first.
    pub fn drain(&self, mut f: impl FnMut(T)) {
        while let Ok(Some(sample)) = self.subscriber.receive() {
            f(*sample);
        }
    }
}

/// Reclaims what dead processes of this run left (after a SIGKILL, say). Call on
/// a live node before dropping it.
pub fn cleanup_dead_nodes(node: &IpcNode) {
    let _ = node.try_cleanup_dead_nodes();
}

/// Removes the run's global management segment, the one file iceoryx2 leaves per
/// prefix. Call only after every node of `prefix` is gone: the supervisor does, once
/// its children have exited and its own node is dropped. Returns whether a segment
/// was removed.
#[allow(unsafe_code)]
pub fn remove_domain_segment(prefix: &str) -> Result<bool, IpcError> {
    let config = config_for(prefix)?;
    // SAFETY: iceoryx2 requires that no other process uses the same domain. The
    // prefix is unique to one run (pid + clock, see the supervisor) and this is
    // called after all of that run's processes have exited and its nodes dropped.
    unsafe { iceoryx2::testing::remove_global_mgmt_segment::<ipc::Service>(&config) }
        .map_err(|e| err(format!("removing the management segment of {prefix}"), e))
}

/// Whether the listener's descriptor became readable within `timeout`.
#[allow(unsafe_code)]
fn poll_readable(l: &Listener<ipc::Service>, timeout: Duration) -> bool {
    use std::os::fd::BorrowedFd;

    use nix::poll::{ppoll, PollFd, PollFlags};
    use nix::sys::time::TimeSpec;
    // SAFETY: the descriptor belongs to `l`, which outlives this call; it is only
    // borrowed for the duration of ppoll and never closed here.
    let fd = unsafe { BorrowedFd::borrow_raw(l.file_descriptor().native_handle()) };
    let mut fds = [PollFd::new(fd, PollFlags::POLLIN)];
    matches!(ppoll(&mut fds, Some(TimeSpec::from_duration(timeout)), None), Ok(n) if n > 0)
}

/// A process's heartbeat sender: one place that fills in the sample.
pub struct Heartbeats {
    link: Sender<ipc_types::Heartbeat>,
    process: u32,
    rt_flags: u32,
}

impl Heartbeats {
    /// Opens the heartbeat topic for `process` ([`ipc_types::process_id`]), reporting
    /// the real-time privileges `rt_flags` in force.
    pub fn open(node: &IpcNode, process: u32, rt_flags: u32) -> Result<Self, IpcError> {
        Ok(Heartbeats {
            link: Sender::open(node, ipc_types::service::HEARTBEAT)?,
            process,
            rt_flags,
        })
    }

    fn send(&self, sequence: u64, compute_ns: u64, lateness_ns: u64, state: u32) {
        self.link.send(ipc_types::Heartbeat {
            layout_version: ipc_types::LAYOUT_VERSION,
            process: self.process,
            sequence,
            stamp_ns: crate::monotonic_ns(),
            last_compute_ns: compute_ns,
            last_wake_lateness_ns: lateness_ns,
            state,
            rt_flags: self.rt_flags,
        });
    }

    /// After step `sequence`; `finished` when it was the run's last.
    pub fn stepped(&self, sequence: u64, compute_ns: u64, lateness_ns: u64, finished: bool) {
        use ipc_types::heartbeat_state::{FINISHED, STEPPED};
        self.send(
            sequence,
            compute_ns,
            lateness_ns,
            if finished { FINISHED } else { STEPPED },
        );
    }

    /// While waiting on a peer: waiting is not being hung.
    pub fn waiting(&self, sequence: u64) {
        self.send(sequence, 0, 0, ipc_types::heartbeat_state::WAITING);
    }

    /// The run is over without a step of its own at the end: the plant's last
    /// state came while step `sequence` was still unanswered, and no answer to it
    /// can be applied any more.
    pub fn finished(&self, sequence: u64) {
        self.send(sequence, 0, 0, ipc_types::heartbeat_state::FINISHED);
    }
}
