//! rt-shell's links over real iceoryx2 services, each test under its own prefix.
#![allow(clippy::disallowed_methods)] // tests keep their own time and threads

use std::time::{Duration, Instant};

use ipc_types::{Heartbeat, ShipState};
use rt_shell::ipc::{create_topic, node, remove_domain_segment, Receiver, Sender, TopicLimits};

fn prefix(tag: &str) -> String {
    format!(
        "rtshell{tag}{}x{}",
        std::process::id(),
        rt_shell::monotonic_ns() % 1_000_000_000
    )
}

const ONE_PUBLISHER: TopicLimits = TopicLimits {
    max_publishers: 1,
    max_subscribers: 2,
    history: 1,
    subscriber_buffer: rt_shell::ipc::WATCHER_BUFFER,
};

#[test]
fn a_sample_sent_is_received_once_and_in_order() {
    let p = prefix("order");
    {
        let n = node(&p, "test").unwrap();
        let _owner = create_topic::<ShipState>(&n, "test/state", ONE_PUBLISHER).unwrap();
        let tx = Sender::<ShipState>::open(&n, "test/state").unwrap();
        let rx = Receiver::<ShipState>::open(&n, "test/state").unwrap();
        for k in 0..5 {
            assert!(tx.send(ShipState {
                sequence: k,
                ..ShipState::default()
            }));
        }
        rx.wait(Duration::from_secs(5));
        let mut got = Vec::new();
        rx.drain(|s| got.push(s.sequence));
        assert_eq!(got, [0, 1, 2, 3, 4]);
        rx.drain(|s| got.push(s.sequence));
        assert_eq!(got.len(), 5, "a drained sample came again");
    }
    remove_domain_segment(&p).unwrap();
}

#[test]
fn a_second_sender_on_a_one_publisher_topic_is_refused_with_the_topic_named() {
    let p = prefix("intruder");
    {
        let n = node(&p, "test").unwrap();
        let _owner = create_topic::<Heartbeat>(&n, "test/command", ONE_PUBLISHER).unwrap();
        let _first = Sender::<Heartbeat>::open(&n, "test/command").unwrap();
        let Err(e) = Sender::<Heartbeat>::open(&n, "test/command") else {
            panic!("a second publisher was admitted");
        };
        assert!(
            e.to_string()
                .contains("creating a publisher on test/command"),
            "{e}"
        );
        assert!(
            std::error::Error::source(&e).is_some(),
            "the iceoryx2 error is kept"
        );
    }
    remove_domain_segment(&p).unwrap();
}

#[test]
fn opening_a_topic_nobody_created_fails_instead_of_creating_it() {
    let p = prefix("absent");
    {
        let n = node(&p, "test").unwrap();
        let Err(e) = Receiver::<ShipState>::open(&n, "test/absent") else {
            panic!("a topic appeared from nowhere");
        };
        assert!(e.to_string().contains("opening service test/absent"), "{e}");
    }
    remove_domain_segment(&p).unwrap();
}

#[test]
fn waiting_with_nothing_sent_returns_after_the_timeout() {
    let p = prefix("wait");
    {
        let n = node(&p, "test").unwrap();
        let _owner = create_topic::<ShipState>(&n, "test/quiet", ONE_PUBLISHER).unwrap();
        let rx = Receiver::<ShipState>::open(&n, "test/quiet").unwrap();
        let t = Instant::now();
        rx.wait(Duration::from_millis(20));
        // Only a lower bound: an upper one would fail on a loaded machine.
        assert!(t.elapsed() >= Duration::from_millis(20));
        let mut n_samples = 0;
        rx.drain(|_| n_samples += 1);
        assert_eq!(n_samples, 0);
    }
    remove_domain_segment(&p).unwrap();
}

#[test]
fn every_wait_strategy_sees_a_sample_already_waiting() {
    use rt_shell::{WaitMode, WaitStrategy};
    let p = prefix("strategies");
    {
        let n = node(&p, "test").unwrap();
        let _owner = create_topic::<ShipState>(&n, "test/strategy", ONE_PUBLISHER).unwrap();
        let tx = Sender::<ShipState>::open(&n, "test/strategy").unwrap();
        let rx = Receiver::<ShipState>::open(&n, "test/strategy").unwrap();
        for strategy in [
            WaitStrategy::Event,
            WaitStrategy::Spin,
            WaitStrategy::Hybrid,
        ] {
            assert!(!rx.has_samples());
            tx.send(ShipState::default());
            let mode = WaitMode {
                strategy,
                spin: Duration::from_micros(50),
            };
            rx.wait_with(mode, Duration::from_secs(5));
            assert!(rx.has_samples(), "{strategy:?}");
            let mut got = 0;
            rx.drain(|_| got += 1);
            assert_eq!(got, 1, "{strategy:?}");
        }
    }
    remove_domain_segment(&p).unwrap();
}
