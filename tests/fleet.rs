//! Many vehicles in one daemon: 20 over one loopback endpoint, each with its own heartbeat,
//! system id and independent state; 300 in two endpoint groups of 250 system ids.

mod common;

use std::collections::{HashMap, HashSet};
use std::time::Duration;

use coaxsim::link::vehicle::modes::AutopilotKind;
use common::*;
use mavlink::dialects::ardupilotmega::*;

#[test]
fn twenty_vehicles_each_with_its_own_identity_and_state() {
    let d = Daemon::start_fleet(5.0, AutopilotKind::ArduPilot, None, 20);
    let c = d.tcp_client();
    let mut hb = HashSet::new();
    let mut lon: HashMap<u32, i32> = HashMap::new();
    c.wait(Duration::from_secs(5), |h, m| {
        match m {
            MavMessage::HEARTBEAT(x) if x.mavtype == MavType::MAV_TYPE_COAXIAL => {
                assert_eq!(h.component_id, 1);
                hb.insert(h.system_id);
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                lon.insert(h.system_id, p.lon);
            }
            _ => {}
        }
        (hb.len() == 20 && lon.len() == 20).then_some(())
    })
    .expect("20 heartbeats and positions");
    assert_eq!(hb, (1..=20).collect::<HashSet<u32>>());
    let distinct: HashSet<i32> = lon.values().copied().collect();
    assert_eq!(distinct.len(), 20, "homes 3 m apart");
    // Fly vehicle 7 only.
    c.take_off(7, 3.0);
    let mut alt: HashMap<u32, i32> = HashMap::new();
    c.wait(Duration::from_secs(10), |h, m| {
        if let MavMessage::GLOBAL_POSITION_INT(p) = m {
            alt.insert(h.system_id, p.relative_alt);
        }
        (alt.get(&7).is_some_and(|a| (a - 3000).abs() < 150) && alt.len() == 20).then_some(())
    })
    .expect("vehicle 7 climbs to 3 m");
    for (sys, a) in &alt {
        if *sys != 7 {
            assert!(a.abs() < 50, "system {sys} stayed on the ground: {a} mm");
        }
    }
    // Vehicle 8 is still disarmed in STABILIZE; vehicle 7 is armed in GUIDED.
    let mut modes: HashMap<u32, (u32, bool)> = HashMap::new();
    c.wait(Duration::from_secs(3), |h, m| {
        if let MavMessage::HEARTBEAT(x) = m {
            if x.mavtype == MavType::MAV_TYPE_COAXIAL {
                modes.insert(
                    h.system_id,
                    (
                        x.custom_mode,
                        x.base_mode
                            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                    ),
                );
            }
        }
        (modes.contains_key(&7) && modes.contains_key(&8)).then_some(())
    });
    assert_eq!(modes[&7], (4, true));
    assert_eq!(modes[&8], (0, false));
    let r = d.stop();
    assert_eq!(r.overruns, 0);
}

/// System ids heard in heartbeats of vehicles, and each one's longitude, over `secs` s.
fn census(c: &Client, secs: u64) -> HashMap<u32, i32> {
    let mut lon = HashMap::new();
    let mut hb = HashSet::new();
    let _ = c.wait(Duration::from_secs(secs), |h, m| {
        match m {
            MavMessage::HEARTBEAT(x) if x.mavtype == MavType::MAV_TYPE_COAXIAL => {
                hb.insert(h.system_id);
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                lon.insert(h.system_id, p.lon);
            }
            _ => {}
        }
        None::<()>
    });
    lon.retain(|s, _| hb.contains(s));
    lon
}

#[test]
fn three_hundred_vehicles_in_two_endpoint_groups() {
    let d = Daemon::start_fleet(1.0, AutopilotKind::ArduPilot, None, 300);
    assert_eq!(d.groups.len(), 2);
    let a = d.group_tcp_client(0);
    let b = d.group_tcp_client(1);
    // Group 0 carries vehicles 0..250 as system ids 1..=250, group 1 vehicles 250..300 as 1..=50.
    let first = census(&a, 4);
    let second = census(&b, 4);
    assert_eq!(
        first.keys().copied().collect::<HashSet<_>>(),
        (1..=250).collect()
    );
    assert_eq!(
        second.keys().copied().collect::<HashSet<_>>(),
        (1..=50).collect()
    );
    // They are different vehicles: group 1's system 1 (vehicle 250) is 750 m East of home.
    assert!(
        second[&1] > first[&250],
        "{} vs {}",
        second[&1],
        first[&250]
    );
    // A command through group 1 reaches only group 1's system 3.
    b.take_off(3, 2.0);
    let mut alt_b = None;
    b.wait(Duration::from_secs(15), |h, m| {
        if let MavMessage::GLOBAL_POSITION_INT(p) = m {
            if h.system_id == 3 {
                alt_b = Some(p.relative_alt);
            }
        }
        alt_b.filter(|a| (a - 2000).abs() < 200)
    })
    .expect("group 1's system 3 climbs to 2 m");
    let alt_a = a.wait(Duration::from_secs(3), |h, m| match m {
        MavMessage::GLOBAL_POSITION_INT(p) if h.system_id == 3 => Some(p.relative_alt),
        _ => None,
    });
    assert!(
        alt_a.is_some_and(|a| a.abs() < 50),
        "group 0's system 3 stayed down: {alt_a:?}"
    );
    d.stop();
}
