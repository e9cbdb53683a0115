//! Many vehicles in one daemon: 20 over one loopback endpoint, each with its own heartbeat,
//! system id and independent state.

mod common;

use std::collections::{HashMap, HashSet};
use std::time::Duration;

use coaxsim::link::modes::AutopilotKind;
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
    assert_eq!(
        c.command_to(
            7,
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert_eq!(
        c.command_to(
            7,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert_eq!(
        c.command_to(
            7,
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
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
