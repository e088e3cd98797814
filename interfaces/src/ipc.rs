//! Host transport over iceoryx2 (DESIGN §2-§3): one byte-buffer publish-subscribe service and one
//! wake-up event service per direction, all named under the run id so parallel runs never meet.

use core::cell::Cell;
use core::time::Duration;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use crate::frame::{self, Frame, WIRE_CAPACITY};
use crate::host::doorbell::{Doorbell, yield_cpu};
use crate::host::monotonic_ns;
pub use crate::host::side::Side;

/// One frame's bytes as carried by iceoryx2 (zero-copy sample).
#[derive(Debug, ZeroCopySend)]
#[repr(C)]
pub struct WireFrame {
    /// Bytes used in `bytes`.
    pub len: u32,
    /// Encoded frame (header, payload, CRC).
    pub bytes: [u8; WIRE_CAPACITY],
}

impl Default for WireFrame {
    fn default() -> Self {
        Self {
            len: 0,
            bytes: [0; WIRE_CAPACITY],
        }
    }
}

impl WireFrame {
    /// The encoded frame.
    pub fn as_bytes(&self) -> &[u8] {
        let len = usize::try_from(self.len)
            .unwrap_or(usize::MAX)
            .min(WIRE_CAPACITY);
        self.bytes.get(..len).unwrap_or(&[])
    }
}

/// How long a lockstep wait spins for the peer's frame before it blocks on the event, ns. The
/// peer answers within a few µs (fsw compute p99 about 5 µs, the bench's cycle about 3 µs)
/// while a blocked wait pays the halted-vCPU wake-up, about 80 µs (DESIGN §9): spinning up to
/// that long first is never worse than twice the best choice made in hindsight, and catches
/// nearly every frame. Guidance cycles and a busy machine end in the blocking wait.
pub const SPIN_BEFORE_BLOCK_NS: u64 = 60_000;

/// A `sched_yield` that returns later than this may have given the CPU to a process other
/// than the peer for a time slice, ns: the peer's cycle takes microseconds, a CPU-bound
/// neighbour's slice some milliseconds. One late yield proves little (the fsw's start-up, the
/// bench's judging, a hypervisor pause: about 18 a run on the idle machine), many in a row do:
/// every hand-over then hands the neighbour a slice (beside `stress-ng --cpu 2`, 2.9 runs/min
/// against 131 idle, at `--jobs 2`).
pub const YIELD_STOLEN_NS: u64 = 500_000;

/// Spun waits that saw a late yield, within [`LATE_YIELD_WINDOW_WAITS`], that make the next
/// waits block at once.
pub const LATE_YIELDS_TO_BLOCK: u32 = 16;

/// The window of spun waits over which late yields are counted (about 5 s of flight at 50 Hz).
pub const LATE_YIELD_WINDOW_WAITS: u32 = 256;

/// Waits that block at once, without the spin phase, after a stolen yield: a blocked waiter is
/// woken as a sleeper, ahead of a CPU-bound neighbour, by the scheduler. About 20 s of flight
/// at 50 Hz, so a neighbour that went is noticed soon and an idle machine goes back to the spin.
pub const BLOCKING_WAITS_AFTER_STOLEN_YIELD: u32 = 1024;

/// Whether the lockstep waits of one end should skip their spin phase: counts the spun waits
/// that saw a late yield ([`YIELD_STOLEN_NS`]) over windows of [`LATE_YIELD_WINDOW_WAITS`].
#[derive(Debug, Default)]
struct YieldWatch {
    /// Waits left that block at once ([`BLOCKING_WAITS_AFTER_STOLEN_YIELD`]).
    blocking_left: Cell<u32>,
    /// Spun waits so far in the current window.
    spun: Cell<u32>,
    /// Those of them that saw a late yield.
    late: Cell<u32>,
}

impl YieldWatch {
    /// True when this wait blocks at once (and counts it off).
    fn block_at_once(&self) -> bool {
        let left = self.blocking_left.get();
        if left > 0 {
            self.blocking_left.set(left - 1);
        }
        left > 0
    }

    /// Records a spun wait: [`LATE_YIELDS_TO_BLOCK`] of them with a late yield in one window
    /// make the next [`BLOCKING_WAITS_AFTER_STOLEN_YIELD`] waits block at once.
    fn spun_wait(&self, late_yield: bool) {
        let late = self.late.get() + u32::from(late_yield);
        let spun = self.spun.get() + 1;
        if late >= LATE_YIELDS_TO_BLOCK {
            self.blocking_left.set(BLOCKING_WAITS_AFTER_STOLEN_YIELD);
        }
        if late >= LATE_YIELDS_TO_BLOCK || spun >= LATE_YIELD_WINDOW_WAITS {
            self.spun.set(0);
            self.late.set(0);
        } else {
            self.spun.set(spun);
            self.late.set(late);
        }
    }
}

/// Frames a subscriber keeps before the oldest is overwritten.
pub const SUBSCRIBER_BUFFER: usize = 64;

/// Why the transport failed, with iceoryx2's own description.
#[derive(Debug)]
pub struct IpcError(pub String);

impl core::fmt::Display for IpcError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for IpcError {}

fn err(context: &str, e: impl core::fmt::Debug) -> IpcError {
    IpcError(format!("iceoryx2: {context}: {e:?}"))
}

/// Service name of one channel of a run: `tdsil/<run_id>/<channel>`.
pub fn service_name(run_id: &str, channel: &str) -> String {
    format!("tdsil/{run_id}/{channel}")
}

/// What a run id may be, as said to the user ([`valid_run_id`]).
pub const RUN_ID_RULE: &str = "allowed 1 to 32 characters of A-Z a-z 0-9 _ -, not starting with - (it would read as an option)";

/// Checks a run id: 1 to 32 characters of `[A-Za-z0-9_-]`, the first not `-`.
pub fn valid_run_id(run_id: &str) -> bool {
    (1..=32).contains(&run_id.len())
        && !run_id.starts_with('-')
        && run_id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// Silences iceoryx2's own console output below errors (it warns, for instance, when no config
/// file is installed; the built-in defaults are what this project uses).
pub fn quiet_logs() {
    set_log_level(LogLevel::Error);
}

/// The peer's node as the run's services list it ([`Link::peer_node`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerNode {
    /// Alive, with the process id its node id carries (when it can be read).
    Alive {
        /// Process id of the peer.
        pid: Option<u32>,
    },
    /// No live peer node: not attached yet, ended, or dead.
    Absent,
}

/// A publish-subscribe service of the link.
type PubSubService =
    iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, WireFrame, ()>;

/// One process's end of the bench-fsw link.
pub struct Link {
    node: Node<ipc::Service>,
    /// The service this end receives on: both nodes of the run are attached to it, which is how
    /// [`Self::peer_pid`] finds the peer's process.
    rx_service: PubSubService,
    publisher: Publisher<ipc::Service, WireFrame, ()>,
    subscriber: Subscriber<ipc::Service, WireFrame, ()>,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    sequence: u32,
    scratch: [u8; WIRE_CAPACITY],
    last_len: usize,
    notify: bool,
    doorbell: Option<Doorbell>,
    spin_ns: u64,
    yields: YieldWatch,
}

impl Link {
    /// Opens (or creates) the services of run `run_id` for `side`, cleaning up resources that
    /// dead processes of earlier runs left behind.
    pub fn open(run_id: &str, side: Side) -> Result<Self, IpcError> {
        if !valid_run_id(run_id) {
            return Err(IpcError(format!("run id {run_id:?}: {RUN_ID_RULE}")));
        }
        quiet_logs();
        if side == Side::Bench {
            Doorbell::clean_stale();
        }
        // Without the page (no /dev/shm), every send rings the peer, as a plain event link does.
        let doorbell = Doorbell::open(run_id, side).ok();
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| err("node", e))?;
        let _ = node.try_cleanup_dead_nodes();
        let (tx, rx) = match side {
            Side::Bench => ("to_fsw", "to_bench"),
            Side::Fsw => ("to_bench", "to_fsw"),
        };
        let open_pubsub = |channel: &str| {
            let name = service_name(run_id, channel);
            let name: ServiceName = name
                .as_str()
                .try_into()
                .map_err(|e| err("service name", e))?;
            retry(|| {
                node.service_builder(&name)
                    .publish_subscribe::<WireFrame>()
                    .subscriber_max_buffer_size(SUBSCRIBER_BUFFER)
                    .history_size(0)
                    .max_publishers(1)
                    .max_subscribers(1)
                    .max_nodes(2)
                    .open_or_create()
            })
            .map_err(|e| err(channel, e))
        };
        let open_event = |channel: &str| {
            let name = service_name(run_id, &format!("{channel}_wake"));
            let name: ServiceName = name
                .as_str()
                .try_into()
                .map_err(|e| err("service name", e))?;
            retry(|| {
                node.service_builder(&name)
                    .event()
                    .max_notifiers(1)
                    .max_listeners(1)
                    .max_nodes(2)
                    .open_or_create()
            })
            .map_err(|e| err(channel, e))
        };
        let tx_service = open_pubsub(tx)?;
        let rx_service = open_pubsub(rx)?;
        let tx_event = open_event(tx)?;
        let rx_event = open_event(rx)?;
        let publisher = tx_service
            .publisher_builder()
            .max_loaned_samples(2)
            .create()
            .map_err(|e| err("publisher", e))?;
        let subscriber = rx_service
            .subscriber_builder()
            .buffer_size(SUBSCRIBER_BUFFER)
            .create()
            .map_err(|e| err("subscriber", e))?;
        let notifier = tx_event
            .notifier_builder()
            .create()
            .map_err(|e| err("notifier", e))?;
        let listener = rx_event
            .listener_builder()
            .create()
            .map_err(|e| err("listener", e))?;
        Ok(Self {
            node,
            rx_service,
            publisher,
            subscriber,
            notifier,
            listener,
            sequence: 0,
            scratch: [0; WIRE_CAPACITY],
            last_len: 0,
            notify: true,
            doorbell,
            spin_ns: SPIN_BEFORE_BLOCK_NS,
            yields: YieldWatch::default(),
        })
    }

    /// Stops waking the peer on each send: for peers that both busy-poll (`--spin`), where the
    /// event is a wasted system call.
    pub fn without_wakeups(mut self) -> Self {
        self.notify = false;
        self.doorbell = None;
        self
    }

    /// Waits block at once, without the spin phase (`--block`): no CPU is spent waiting.
    pub fn blocking(mut self) -> Self {
        self.spin_ns = 0;
        self
    }

    /// The peer has opened its end: the doorbell page's name can go (the mappings stay), so a
    /// run killed later leaves nothing behind.
    pub fn peer_attached(&self) {
        if let Some(d) = &self.doorbell {
            d.unlink();
        }
    }

    /// The bytes of the last frame sent (for recording a run).
    pub fn last_sent(&self) -> &[u8] {
        self.scratch.get(..self.last_len).unwrap_or(&[])
    }

    /// Encodes and sends `payload` stamped with `sim_time_ns`, then wakes the peer.
    pub fn send<T: Frame>(&mut self, payload: &T, sim_time_ns: u64) -> Result<(), IpcError> {
        self.sequence = self.sequence.wrapping_add(1);
        let len = frame::encode(payload, self.sequence, sim_time_ns, &mut self.scratch)
            .map_err(|e| err("encode", e))?;
        self.send_bytes(len)
    }

    /// Sends raw bytes as one frame (for fault-injection tests of the peer's decoder).
    pub fn send_raw(&mut self, bytes: &[u8]) -> Result<(), IpcError> {
        let len = bytes.len().min(WIRE_CAPACITY);
        for (d, s) in self.scratch.iter_mut().zip(bytes).take(len) {
            *d = *s;
        }
        self.send_bytes(len)
    }

    fn send_bytes(&mut self, len: usize) -> Result<(), IpcError> {
        let mut sample = self.publisher.loan().map_err(|e| err("loan", e))?;
        let wire = sample.payload_mut();
        wire.len = u32::try_from(len).unwrap_or(0);
        // `len` is at most WIRE_CAPACITY, the length of both buffers.
        for (d, s) in wire.bytes.iter_mut().zip(&self.scratch).take(len) {
            *d = *s;
        }
        sample.send().map_err(|e| err("send", e))?;
        self.last_len = len;
        if self.notify && self.doorbell.as_ref().is_none_or(Doorbell::peer_sleeping) {
            self.notifier.notify().map_err(|e| err("notify", e))?;
        }
        Ok(())
    }

    /// Takes the oldest received frame and hands its bytes to `f`; `None` when none is waiting.
    pub fn receive<R>(&self, f: impl FnOnce(&[u8]) -> R) -> Result<Option<R>, IpcError> {
        match self.subscriber.receive().map_err(|e| err("receive", e))? {
            Some(sample) => Ok(Some(f(sample.payload().as_bytes()))),
            None => Ok(None),
        }
    }

    /// Whether a frame is waiting.
    pub fn has_frames(&self) -> Result<bool, IpcError> {
        self.subscriber
            .has_samples()
            .map_err(|e| err("has_samples", e))
    }

    /// Blocks until the peer signals a new frame or `timeout` passes; true when woken.
    /// Drains all pending wake-ups so the next call waits for a new one. A wait cut short by a
    /// signal (EINTR: a SIGINT the caller looks for, or the SIGCONT after the process was
    /// stopped) is a wake-up without an event, false: the caller loops and sees what came.
    pub fn wait(&self, timeout: Duration) -> Result<bool, IpcError> {
        let mut woken = false;
        match self.listener.timed_wait(|_| woken = true, timeout) {
            Ok(_) => {}
            Err(iceoryx2::port::listener::ListenerWaitError::InterruptSignal) => return Ok(false),
            Err(e) => return Err(err("wait", e)),
        }
        if woken {
            self.listener
                .try_wait(|_| ())
                .map_err(|e| err("drain", e))?;
        }
        Ok(woken)
    }

    /// Waits until a frame is waiting (true), or the peer signals, or `timeout` passes: polls
    /// for [`SPIN_BEFORE_BLOCK_NS`], yielding the CPU between polls, then tells the peer through
    /// the doorbell that it sleeps and blocks on the event ([`Self::wait`]).
    ///
    /// Yielding, not a bare spin: with nothing else to run, `sched_yield` returns at once and
    /// the poll is as quick as a spin; when both processes share one CPU (`--pin` lockstep,
    /// parallel runs) it hands the CPU to the peer. Measured on the 2-core machine under load
    /// 5 of other lockstep runs: a bare spin-then-block fell to about 100x real time, below
    /// blocking at once (about 700x); yielding kept 1000-1600x.
    ///
    /// A CPU-bound neighbour is the exception: each yield hands it a whole time slice. Yields
    /// seen to do so often ([`YIELD_STOLEN_NS`], [`LATE_YIELDS_TO_BLOCK`]) make the next
    /// [`BLOCKING_WAITS_AFTER_STOLEN_YIELD`] waits block at once. Measured beside `stress-ng --cpu 2`, two nominal runs at once:
    /// 48 s yielding, 3.7 s blocking (1.0 s and 2.1 s on the idle machine).
    pub fn wait_frames(&self, timeout: Duration) -> Result<bool, IpcError> {
        if self.spin_ns > 0 && !self.yields.block_at_once() {
            let mut late_yield = false;
            let start = monotonic_ns();
            loop {
                if self.has_frames()? {
                    return Ok(true);
                }
                let before_yield = monotonic_ns();
                if before_yield.saturating_sub(start) >= self.spin_ns {
                    break;
                }
                yield_cpu();
                if monotonic_ns().saturating_sub(before_yield) >= YIELD_STOLEN_NS {
                    late_yield = true;
                    break;
                }
            }
            self.yields.spun_wait(late_yield);
        }
        let Some(doorbell) = &self.doorbell else {
            return self.wait(timeout);
        };
        doorbell.going_to_sleep();
        let woken = if self.has_frames()? {
            Ok(true)
        } else {
            self.wait(timeout)
        };
        doorbell.awake();
        woken
    }

    /// The iceoryx2 node of this end.
    pub fn node(&self) -> &Node<ipc::Service> {
        &self.node
    }

    /// The peer's node on the service this end receives on (a run's services admit two
    /// nodes): alive, with its process id when iceoryx2 can tell it, or absent (not attached
    /// yet, gone, or dead: a killed process's node is listed dead until cleaned up).
    pub fn peer_node(&self) -> Result<PeerNode, IpcError> {
        use iceoryx2::node::NodeView;
        let me = self.node.id().value();
        let mut peer = PeerNode::Absent;
        self.rx_service
            .nodes(|state| match state {
                NodeState::Alive(view) if view.id().value() != me => {
                    let pid = view.id().pid::<ipc::Service>().ok();
                    peer = PeerNode::Alive {
                        pid: pid.and_then(|p| u32::try_from(p.value()).ok()),
                    };
                    CallbackProgression::Stop
                }
                _ => CallbackProgression::Continue,
            })
            .map_err(|e| err("node list", e))?;
        Ok(peer)
    }
}

/// Retries an `open_or_create` that may race a peer creating, or a cleanup removing, the service.
fn retry<T, E: core::fmt::Debug>(mut f: impl FnMut() -> Result<T, E>) -> Result<T, E> {
    const ATTEMPTS: u32 = 20;
    let mut last = f();
    for _ in 1..ATTEMPTS {
        if last.is_ok() {
            break;
        }
        std::thread::sleep(Duration::from_millis(10));
        last = f();
    }
    last
}

#[cfg(test)]
mod tests {
    use super::*;

    fn blocking_waits(watch: &YieldWatch, waits: u32) -> u32 {
        (0..waits).filter(|_| watch.block_at_once()).count() as u32
    }

    #[test]
    fn many_late_yields_in_a_window_switch_to_blocking_for_a_while() {
        let watch = YieldWatch::default();
        for _ in 0..LATE_YIELDS_TO_BLOCK - 1 {
            assert!(!watch.block_at_once());
            watch.spun_wait(true);
        }
        assert!(
            !watch.block_at_once(),
            "one short of the threshold still spins"
        );
        watch.spun_wait(true);
        assert_eq!(
            blocking_waits(&watch, BLOCKING_WAITS_AFTER_STOLEN_YIELD + 10),
            BLOCKING_WAITS_AFTER_STOLEN_YIELD
        );
        assert!(!watch.block_at_once(), "then spins again");
    }

    #[test]
    fn late_yields_spread_over_windows_never_switch() {
        let watch = YieldWatch::default();
        // One short of the threshold in every window, for 100 windows.
        for wait in 0..100 * LATE_YIELD_WINDOW_WAITS {
            assert!(!watch.block_at_once(), "wait {wait} blocked");
            watch.spun_wait(wait % LATE_YIELD_WINDOW_WAITS < LATE_YIELDS_TO_BLOCK - 1);
        }
    }
}
