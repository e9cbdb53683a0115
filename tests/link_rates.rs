//! Two ground stations on one endpoint: rates one of them sets are its own, and the other keeps
//! the default schedule, which goes on whether or not anyone else takes it. Over real loopback
//! TCP against a real daemon.

mod common;

use std::time::{Duration, Instant};

use common::Daemon;
use mavlink::dialects::ardupilotmega::*;

/// ATTITUDE (system 1) and GLOBAL_POSITION_INT messages `c` receives in `secs` seconds.
fn count(c: &common::Client, secs: f64) -> (usize, usize) {
    let (mut att, mut pos) = (0, 0);
    let end = Instant::now() + Duration::from_secs_f64(secs);
    c.wait(Duration::from_secs_f64(secs + 1.0), |h, m| {
        match m {
            MavMessage::ATTITUDE(_) if h.system_id == 1 => att += 1,
            MavMessage::GLOBAL_POSITION_INT(_) => pos += 1,
            _ => {}
        }
        (Instant::now() >= end).then_some(())
    });
    (att, pos)
}

#[test]
fn a_client_s_own_rates_leave_the_other_client_s_default_streams_alone() {
    let d = Daemon::start(1.0);
    let own = d.tcp_client();
    let other = d.tcp_client();
    assert_eq!(
        own.command(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, 20_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    // Both read for the same 2 s, each on its own thread (the `other` first drains what its
    // socket buffered while the command was answered).
    let _ = count(&other, 0.2);
    let (own, other, (own_att, own_pos), (other_att, other_pos)) = std::thread::scope(|s| {
        let a = s.spawn(move || {
            let r = count(&own, 2.0);
            (own, r)
        });
        let b = s.spawn(move || {
            let r = count(&other, 2.0);
            (other, r)
        });
        let (own, ra) = a.join().expect("reader");
        let (other, rb) = b.join().expect("reader");
        (own, other, ra, rb)
    });
    assert!(
        (80..=120).contains(&own_att),
        "50 Hz for the client that asked: {own_att}"
    );
    assert!(
        (12..=30).contains(&other_att),
        "10 Hz default for the other: {other_att}"
    );
    assert!(
        own_pos >= 6 && other_pos >= 6,
        "the rest at 5 Hz: {own_pos}, {other_pos}"
    );
    // The other client leaves: the one left has its own rates, and still gets them.
    drop(other);
    std::thread::sleep(Duration::from_millis(300));
    let (att, pos) = count(&own, 2.0);
    assert!(
        (80..=120).contains(&att) && pos >= 6,
        "after the other left: {att}, {pos}"
    );
    d.stop();
}
