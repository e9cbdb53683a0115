//! Sequence numbers per link: a ground station that counts lost packets by MAVLink sequence
//! numbers (QGroundControl's and MAVProxy's link statistics) sees 0 % loss on loopback, however
//! many other clients share the endpoint at other stream rates and get replies of their own.
//! Over real loopback UDP and TCP against a real daemon, and across a fleet's endpoint groups.

mod common;

use std::collections::HashMap;
use std::time::{Duration, Instant};

use common::{Client, Daemon};
use mavlink::dialects::ardupilotmega::*;

/// What one client saw over `secs`: frames received and sequence numbers missing, counted per
/// sender (system, component) as a ground station does.
fn loss(c: &Client, secs: f64) -> (u64, u64) {
    let mut last: HashMap<(u32, u8), u8> = HashMap::new();
    let (mut got, mut missing) = (0u64, 0u64);
    let end = Instant::now() + Duration::from_secs_f64(secs);
    c.wait(Duration::from_secs_f64(secs + 1.0), |h, _| {
        got += 1;
        let key = (h.system_id, h.component_id);
        if let Some(prev) = last.insert(key, h.sequence) {
            missing += u64::from(h.sequence.wrapping_sub(prev).wrapping_sub(1));
        }
        (Instant::now() >= end).then_some(())
    });
    (got, missing)
}

/// [`loss`] of each client over the same `secs`, each read on a thread of its own.
fn read_all(clients: Vec<Client>, secs: f64) -> Vec<(u64, u64)> {
    let hs: Vec<_> = clients
        .into_iter()
        .map(|c| std::thread::spawn(move || loss(&c, secs)))
        .collect();
    hs.into_iter().map(|h| h.join().unwrap()).collect()
}

fn interval(c: &Client, sys: u8, id: f32, us: f32) {
    assert_eq!(
        c.command_to(
            sys,
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [id, us, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
}

#[test]
fn two_ground_stations_at_other_rates_each_see_no_gap_in_the_sequence() {
    let d = Daemon::start(1.0);
    // Two UDP peers of one endpoint (the first sets ATTITUDE at 100 Hz for that link and asks
    // for every parameter: replies only it gets), a TCP client at the default rates and one
    // with GLOBAL_POSITION_INT at 5 Hz.
    let fast = d.udp_client(201);
    let peer = d.udp_client(202);
    let plain = d.tcp_client();
    let own = d.tcp_client();
    interval(&fast, 1, 30.0, 10_000.0);
    interval(&own, 1, 33.0, 200_000.0);
    fast.send(&MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 1,
    }));
    let results = read_all(vec![fast, peer, plain, own], 3.0);
    d.stop();
    let names = ["udp 100 Hz", "udp peer", "tcp default", "tcp own rates"];
    for (name, (got, missing)) in names.iter().zip(&results) {
        eprintln!("{name}: {got} frames, {missing} missing by sequence");
        assert!(*got > 50, "{name} received {got}");
        assert_eq!(
            *missing, 0,
            "{name}: {missing} sequence numbers missing of {got}"
        );
    }
    assert!(
        results[0].0 > results[2].0 + 200,
        "the 100 Hz link gets more than the default one: {results:?}"
    );
}

#[test]
fn a_fleet_over_two_endpoint_groups_has_no_gap_on_either() {
    let d = Daemon::start_fleet(
        1.0,
        coaxsim::link::vehicle::modes::AutopilotKind::ArduPilot,
        None,
        260,
    );
    let a = d.group_tcp_client(0);
    let b = d.group_tcp_client(1);
    let own = d.tcp_client();
    interval(&own, 3, 30.0, 20_000.0); // one vehicle's ATTITUDE at 50 Hz on this link only
    let results = read_all(vec![a, b, own], 3.0);
    d.stop();
    for (name, (got, missing)) in ["group 0", "group 1", "group 0, own rates"]
        .iter()
        .zip(&results)
    {
        eprintln!("{name}: {got} frames, {missing} missing by sequence");
        assert!(*got > 1000, "{name} received {got}");
        assert_eq!(*missing, 0, "{name}: {missing} missing of {got}");
    }
}
