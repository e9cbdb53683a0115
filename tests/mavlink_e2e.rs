//! End-to-end: the daemon over real loopback sockets, with the `mavlink` crate as the client.

mod common;

use std::collections::HashSet;
use std::time::{Duration, Instant};

use common::*;
use mavlink::dialects::ardupilotmega::*;
use mavlink::Message;

const NAN: f32 = f32::NAN;

#[test]
fn heartbeat_identity_and_autopilot_version() {
    let d = Daemon::start(1.0);
    let c = d.tcp_client();
    let (h, hb) = c.vehicle_heartbeat().expect("heartbeat");
    assert_eq!((h.system_id, h.component_id), (1, 1));
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA);
    assert!(hb
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED));
    assert!(!hb
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
    assert_eq!(hb.custom_mode, 0, "starts in STABILIZE");
    // Heartbeats at 1 Hz.
    let t0 = Instant::now();
    c.vehicle_heartbeat().unwrap();
    c.vehicle_heartbeat().unwrap();
    assert!(t0.elapsed() < Duration::from_millis(2600));
    // REQUEST_MESSAGE(AUTOPILOT_VERSION): ACK then the message (MAVSDK sends NaN in unused params).
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [148.0, NAN, NAN, NAN, NAN, NAN, NAN]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    let caps = c
        .wait(Duration::from_secs(2), |_, m| match m {
            MavMessage::AUTOPILOT_VERSION(v) => Some(v.capabilities),
            _ => None,
        })
        .expect("AUTOPILOT_VERSION");
    for bit in [
        MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED,
    ] {
        assert!(caps.contains(bit), "{bit:?}");
    }
    assert!(!caps.contains(MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_FTP));
    // Telemetry the ground stations need arrives.
    let want = [
        0u32, 1, 24, 30, 31, 32, 33, 36, 74, 105, 141, 147, 226, 245, 11030,
    ];
    let mut seen = HashSet::new();
    c.wait(Duration::from_secs(3), |h, m| {
        assert_eq!(h.component_id, 1);
        seen.insert(m.message_id());
        want.iter().all(|id| seen.contains(id)).then_some(())
    });
    for id in want {
        assert!(
            seen.contains(&id),
            "message {id} not streamed; got {seen:?}"
        );
    }
}

#[test]
fn modes_commands_and_bad_values() {
    let d = Daemon::start(1.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    // MAVSDK's PX4-style mission start (129, 4, 4) cannot be mapped: DENIED, mode unchanged.
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [129.0, 4.0, 4.0, NAN, NAN, NAN, NAN]
        ),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    assert_eq!(c.set_mode(5), Some(MavResult::MAV_RESULT_ACCEPTED));
    let hb = c.wait(Duration::from_secs(3), |_, m| match m {
        MavMessage::HEARTBEAT(h)
            if h.mavtype == MavType::MAV_TYPE_COAXIAL && h.custom_mode == 5 =>
        {
            Some(h.clone())
        }
        _ => None,
    });
    assert!(hb.is_some(), "LOITER shows in the heartbeat");
    assert_eq!(
        c.set_mode(3),
        Some(MavResult::MAV_RESULT_DENIED),
        "AUTO without a mission"
    );
    assert_eq!(
        c.set_mode(7),
        Some(MavResult::MAV_RESULT_DENIED),
        "not one of our modes"
    );
    // ARM with NaN or 0.5 in its meaningful field: DENIED.
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    // Takeoff while disarmed: DENIED; NaN altitude: DENIED.
    assert_eq!(
        c.command(MavCmd::MAV_CMD_NAV_TAKEOFF, [NAN; 7]),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    // A command we do not implement: UNSUPPORTED.
    assert_eq!(
        c.command(MavCmd::MAV_CMD_DO_DIGICAM_CONTROL, [0.0; 7]),
        Some(MavResult::MAV_RESULT_UNSUPPORTED)
    );
    // Component metadata: a quick UNSUPPORTED so QGC's connect does not stall.
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [397.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_UNSUPPORTED)
    );
    // AVAILABLE_MODES by index (QGC asks one at a time from 1).
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_REQUEST_MESSAGE,
            [435.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    let m = c
        .wait(Duration::from_secs(2), |_, m| match m {
            MavMessage::AVAILABLE_MODES(a) => Some(a.clone()),
            _ => None,
        })
        .unwrap();
    assert_eq!((m.mode_index, m.number_modes, m.custom_mode), (3, 8, 4));
    assert_eq!(
        m.mode_name.to_str().unwrap().trim_end_matches('\0'),
        "GUIDED"
    );
    // SET_MESSAGE_INTERVAL: ATTITUDE to 50 Hz.
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, 20_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
            [30.0, NAN, 0.0, 0.0, 0.0, 0.0, 0.0]
        ),
        Some(MavResult::MAV_RESULT_DENIED)
    );
    let mut n = 0;
    let t0 = Instant::now();
    c.wait(Duration::from_secs(2), |_, m| {
        if matches!(m, MavMessage::ATTITUDE(_)) {
            n += 1;
        }
        None::<()>
    });
    let rate = n as f64 / t0.elapsed().as_secs_f64();
    assert!((40.0..60.0).contains(&rate), "ATTITUDE at {rate} Hz");
}

#[test]
fn parameter_protocol() {
    let d = Daemon::start(1.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    c.send(&MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 0,
    }));
    let mut idx = HashSet::new();
    let mut count = 0;
    c.wait(Duration::from_secs(3), |_, m| match m {
        MavMessage::PARAM_VALUE(p) => {
            // Typed as stored (ArduCopter's types for its names), the value C-cast: an
            // integer type carries an integer.
            use MavParamType::*;
            assert!(
                matches!(
                    p.param_type,
                    MAV_PARAM_TYPE_REAL32
                        | MAV_PARAM_TYPE_INT8
                        | MAV_PARAM_TYPE_INT16
                        | MAV_PARAM_TYPE_INT32
                ),
                "{p:?}"
            );
            assert!(p.param_value.is_finite());
            if p.param_type != MAV_PARAM_TYPE_REAL32 {
                assert_eq!(p.param_value.fract(), 0.0, "{p:?}");
            }
            count = p.param_count;
            idx.insert(p.param_index);
            (idx.len() == count as usize).then_some(())
        }
        _ => None,
    })
    .expect("every parameter");
    assert!(count > 30);
    let read = |name: &str| {
        c.send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
        }));
        c.wait(Duration::from_secs(2), |_, m| match m {
            MavMessage::PARAM_VALUE(p)
                if p.param_id.to_str().unwrap().trim_end_matches('\0') == name =>
            {
                Some(p.param_value)
            }
            _ => None,
        })
    };
    assert_eq!(read("VEH_MASS"), Some(0.9));
    let set = |name: &str, v: f32| {
        c.send(&MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: v,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }));
        c.wait(Duration::from_secs(2), |_, m| match m {
            MavMessage::PARAM_VALUE(p)
                if p.param_id.to_str().unwrap().trim_end_matches('\0') == name =>
            {
                Some(p.param_value)
            }
            _ => None,
        })
    };
    assert_eq!(set("CTL_YAW_KP", 0.03), Some(0.03), "accepted");
    assert_eq!(
        set("VEH_MASS", f32::NAN),
        Some(0.9),
        "NaN refused, old value echoed"
    );
    assert_eq!(set("VEH_MASS", 1e6), Some(0.9), "out of range refused");
    assert_eq!(set("SIM_DT", 0.002), Some(0.001), "read-only while running");
    // By index.
    c.send(&MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: 0,
        target_system: 1,
        target_component: 1,
        param_id: "".into(),
    }));
    let p0 = c.wait(Duration::from_secs(2), |_, m| match m {
        MavMessage::PARAM_VALUE(p) if p.param_index == 0 => Some(
            p.param_id
                .to_str()
                .unwrap()
                .trim_end_matches('\0')
                .to_string(),
        ),
        _ => None,
    });
    assert_eq!(p0.as_deref(), Some("VEH_MASS"));
}

#[test]
fn guided_takeoff_hold_and_land() {
    let d = Daemon::start(10.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    assert_eq!(c.set_mode(4), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(c.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(
        c.command(
            MavCmd::MAV_CMD_NAV_TAKEOFF,
            [NAN, NAN, NAN, NAN, NAN, NAN, 5.0]
        ),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    let p = c.wait_position(Duration::from_secs(10), |p| {
        (p.relative_alt - 5000).abs() < 150
    });
    assert!(p.is_some(), "reached 5 m");
    // Disarm in the air is refused without force.
    assert_eq!(c.arm(false), Some(MavResult::MAV_RESULT_DENIED));
    // Go to a local target 4 m north.
    c.send(&MavMessage::SET_POSITION_TARGET_LOCAL_NED(
        SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: 0,
            x: 4.0,
            y: 0.0,
            z: -5.0,
            vx: 0.0,
            vy: 0.0,
            vz: 0.0,
            afx: 0.0,
            afy: 0.0,
            afz: 0.0,
            yaw: 0.0,
            yaw_rate: 0.0,
            type_mask: PositionTargetTypemask::from_bits_truncate(0x0FF8),
            target_system: 1,
            target_component: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        },
    ));
    let got = c.wait(Duration::from_secs(15), |_, m| match m {
        MavMessage::LOCAL_POSITION_NED(l) if (l.x - 4.0).abs() < 0.2 && (l.z + 5.0).abs() < 0.2 => {
            Some(())
        }
        _ => None,
    });
    assert!(got.is_some(), "reached the local target");
    assert_eq!(
        c.command(MavCmd::MAV_CMD_NAV_LAND, [NAN; 7]),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    assert!(
        c.wait_disarmed(Duration::from_secs(30)),
        "landed and disarmed itself"
    );
    let r = d.stop();
    assert_eq!(r.overruns, 0);
}

#[test]
fn mission_upload_download_and_auto_flight() {
    let d = Daemon::start(10.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    let (la1, lo1) = offset(5.0, 0.0);
    let (la2, lo2) = offset(5.0, 5.0);
    let items = [
        item(0, MavCmd::MAV_CMD_NAV_WAYPOINT, HOME.0, HOME.1, 0.0, 0.0),
        item(1, MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 4.0, 0.0),
        item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, la1, lo1, 4.0, 0.0),
        item(3, MavCmd::MAV_CMD_NAV_WAYPOINT, la2, lo2, 4.0, 1.0),
        item(4, MavCmd::MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, 0.0),
    ];
    c.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: items.len() as u16,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    }));
    let ack = c.wait(Duration::from_secs(5), |_, m| match m {
        MavMessage::MISSION_REQUEST_INT(r) => {
            c.send(&MavMessage::MISSION_ITEM_INT(items[r.seq as usize].clone()));
            None
        }
        MavMessage::MISSION_ACK(a) => Some(a.mavtype),
        _ => None,
    });
    assert_eq!(ack, Some(MavMissionResult::MAV_MISSION_ACCEPTED));
    // Download: same count, items 1.. round-trip (NaN yaw included), seq 0 is home.
    c.send(&MavMessage::MISSION_REQUEST_LIST(
        MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ));
    let n = c.wait(Duration::from_secs(2), |_, m| match m {
        MavMessage::MISSION_COUNT(k) => Some(k.count),
        _ => None,
    });
    assert_eq!(n, Some(5));
    for seq in 0..5u16 {
        c.send(&MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }));
        let it = c
            .wait(Duration::from_secs(2), |_, m| match m {
                MavMessage::MISSION_ITEM_INT(i) if i.seq == seq => Some(i.clone()),
                _ => None,
            })
            .unwrap();
        let want = &items[seq as usize];
        assert_eq!(
            (it.command, it.x, it.y),
            (want.command, want.x, want.y),
            "item {seq}"
        );
        if seq > 0 {
            assert_eq!(
                (it.z, it.frame, it.param1),
                (want.z, want.frame, want.param1)
            );
            assert!(it.param4.is_nan());
        }
    }
    // Fly it: GUIDED, arm, MISSION_START (as QGC does).
    assert_eq!(c.set_mode(4), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(c.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(
        c.command(MavCmd::MAV_CMD_MISSION_START, [0.0; 7]),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
    let mut reached = Vec::new();
    let mut current = HashSet::new();
    c.wait(Duration::from_secs(60), |_, m| {
        match m {
            MavMessage::MISSION_ITEM_REACHED(r) => reached.push(r.seq),
            MavMessage::MISSION_CURRENT(mc) => {
                current.insert(mc.seq);
            }
            MavMessage::HEARTBEAT(h)
                if h.mavtype == MavType::MAV_TYPE_COAXIAL
                    && reached.len() >= 3
                    && !h
                        .base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED) =>
            {
                return Some(());
            }
            _ => {}
        }
        None
    })
    .expect("mission flown and landed");
    // The final LAND (item 4) is reached on touchdown, as the vehicle disarms.
    assert_eq!(reached, vec![1, 2, 3, 4]);
    assert!(current.contains(&2) && current.contains(&4), "{current:?}");
    // Clear.
    c.send(&MavMessage::MISSION_CLEAR_ALL(MISSION_CLEAR_ALL_DATA {
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }));
    let ack = c.wait(Duration::from_secs(2), |_, m| match m {
        MavMessage::MISSION_ACK(a) => Some(a.mavtype),
        _ => None,
    });
    assert_eq!(ack, Some(MavMissionResult::MAV_MISSION_ACCEPTED));
}

#[test]
fn manual_control_in_stabilize_drives_the_actuators() {
    let d = Daemon::start(5.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    assert_eq!(c.arm(true), Some(MavResult::MAV_RESULT_ACCEPTED));
    let mc = |z: i16| {
        MavMessage::MANUAL_CONTROL(MANUAL_CONTROL_DATA {
            x: 0,
            y: 0,
            z,
            r: 0,
            buttons: 0,
            target: 1,
            buttons2: 0,
            enabled_extensions: 0,
            s: 0,
            t: 0,
            aux1: 0,
            aux2: 0,
            aux3: 0,
            aux4: 0,
            aux5: 0,
            aux6: 0,
        })
    };
    c.send(&mc(650)); // 65 % of 18 N = 11.7 N > weight
    let up = c.wait_position(Duration::from_secs(10), |p| p.relative_alt > 2000);
    assert!(up.is_some(), "manual thrust climbs");
    let servo = c.wait(Duration::from_secs(2), |_, m| match m {
        MavMessage::RPM(r) => Some(r.rpm1),
        _ => None,
    });
    assert!(servo.unwrap() > 3000.0);
    c.send(&mc(0));
}

#[test]
fn two_ground_stations_on_one_udp_port() {
    let d = Daemon::start(1.0);
    let a = d.udp_client(250);
    let b = d.udp_client(251);
    assert!(a.vehicle_heartbeat().is_some());
    assert!(b.vehicle_heartbeat().is_some());
    assert!(a
        .wait(Duration::from_secs(2), |_, m| matches!(
            m,
            MavMessage::ATTITUDE(_)
        )
        .then_some(()))
        .is_some());
    assert!(b
        .wait(Duration::from_secs(2), |_, m| matches!(
            m,
            MavMessage::ATTITUDE(_)
        )
        .then_some(()))
        .is_some());
    assert_eq!(a.set_mode(5), Some(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(b.set_mode(0), Some(MavResult::MAV_RESULT_ACCEPTED));
    // Both still get telemetry afterwards.
    assert!(a.vehicle_heartbeat().is_some() && b.vehicle_heartbeat().is_some());
}

#[test]
fn garbage_and_malformed_frames_do_not_disturb_the_vehicle() {
    let d = Daemon::start(1.0);
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let mut rng = 0x2545F4914F6CDD1Du64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let good = coaxsim::link::wire::codec::encode(
        200,
        190,
        0,
        &command_long(
            1,
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        ),
    );
    let t0 = Instant::now();
    for i in 0..10_000 {
        let len = (next() % 300) as usize;
        let mut buf: Vec<u8> = (0..len).map(|_| next() as u8).collect();
        if i % 3 == 0 {
            // A real frame with a corrupted byte: must never execute (it would arm).
            let mut f = good.clone();
            let k = 10 + (next() as usize % (f.len() - 10));
            f[k] ^= 1 + (next() as u8 % 255);
            buf = f;
        } else if i % 3 == 1 && !buf.is_empty() {
            buf[0] = if i % 2 == 0 { 0xFD } else { 0xFE };
        }
        let _ = sock.send_to(&buf, d.udp);
    }
    let flood = t0.elapsed();
    let c = d.tcp_client();
    let (_, hb) = c.vehicle_heartbeat().expect("heartbeat after the flood");
    assert!(
        !hb.base_mode
            .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
        "a corrupted ARM never executed"
    );
    assert_eq!(
        c.set_mode(5),
        Some(MavResult::MAV_RESULT_ACCEPTED),
        "answers a command afterwards"
    );
    std::thread::sleep(Duration::from_millis(1500));
    let r = d.stop();
    assert_eq!(r.overruns, 0, "kept real-time pace");
    assert!(
        r.realtime_factor > 0.9,
        "real-time factor {}",
        r.realtime_factor
    );
    assert!(r.bad_frames > 1000, "bad frames counted: {}", r.bad_frames);
    eprintln!("flood of 10k datagrams took {flood:?}; report {r:?}");
}

#[test]
fn a_port_in_use_is_a_clear_error() {
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        use coaxsim::link::wire::endpoint::{bind, Endpoint};
        let a = bind(Endpoint::UdpIn("127.0.0.1:0".parse().unwrap()))
            .await
            .unwrap();
        let port = a.local_addr().unwrap().port();
        let e = bind(Endpoint::UdpIn(
            format!("127.0.0.1:{port}").parse().unwrap(),
        ))
        .await
        .unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("udpin:127.0.0.1:{port}"))
                && msg.to_lowercase().contains("in use"),
            "{msg}"
        );
    });
}

#[test]
fn mavlink_ftp_gets_a_quick_nak_and_timesync_an_answer() {
    let d = Daemon::start(1.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    // MAVProxy/QGC open @PARAM/param.pck (OpenFileRO = 4) first.
    let mut payload = [0u8; 251];
    payload[0] = 7; // seq
    payload[3] = 4; // OpenFileRO
    c.send(&MavMessage::FILE_TRANSFER_PROTOCOL(
        FILE_TRANSFER_PROTOCOL_DATA {
            target_network: 0,
            target_system: 1,
            target_component: 1,
            payload,
        },
    ));
    let nak = c
        .wait(Duration::from_secs(1), |_, m| match m {
            MavMessage::FILE_TRANSFER_PROTOCOL(f) => Some(f.payload),
            _ => None,
        })
        .expect("FTP answer");
    assert_eq!(
        (nak[0], nak[3], nak[5], nak[12]),
        (8, 129, 4, 10),
        "NAK FileNotFound for the open"
    );
    c.send(&MavMessage::TIMESYNC(TIMESYNC_DATA {
        tc1: 0,
        ts1: 12345,
        target_system: 1,
        target_component: 1,
    }));
    let ts = c.wait(Duration::from_secs(1), |_, m| match m {
        MavMessage::TIMESYNC(t) if t.tc1 != 0 => Some(t.ts1),
        _ => None,
    });
    assert_eq!(ts, Some(12345));
}

#[test]
fn link_loss_failsafe_holds_then_lands_and_reconnecting_restores_control() {
    let d = Daemon::start_failsafe(2.0, 1.0);
    let c = d.tcp_client();
    c.vehicle_heartbeat().unwrap();
    c.take_off(1, 4.0);
    c.wait_position(Duration::from_secs(10), |p| p.relative_alt > 3500)
        .expect("airborne");
    // The ground station falls silent.
    c.silent.set(true);
    let t0 = Instant::now();
    let mut texts = Vec::new();
    let mut saw_loiter = None;
    let landing = c.wait(Duration::from_secs(6), |_, m| {
        match m {
            MavMessage::STATUSTEXT(t) => texts.push(
                t.text
                    .to_str()
                    .unwrap_or("")
                    .trim_end_matches('\0')
                    .to_string(),
            ),
            MavMessage::HEARTBEAT(h) if h.mavtype == MavType::MAV_TYPE_COAXIAL => {
                if h.custom_mode == 5 && saw_loiter.is_none() {
                    saw_loiter = Some(t0.elapsed());
                }
                if h.custom_mode == 9 {
                    return Some(t0.elapsed());
                }
            }
            _ => {}
        }
        None
    });
    let hold = saw_loiter.expect("failsafe switched to LOITER");
    let land = landing.expect("then to LAND");
    // The last heartbeat went out up to 0.9 s before the silence began; the timeout is 1 s.
    assert!(
        hold >= Duration::from_millis(50) && hold < Duration::from_millis(2500),
        "hold after {hold:?}"
    );
    assert!(land > hold, "land after {land:?}");
    assert!(
        texts.iter().any(|t| t.contains("GCS link lost, LOITER")),
        "{texts:?}"
    );
    // The link comes back: announced, and the ground station can take control again.
    c.silent.set(false);
    c.heartbeat();
    let back = c.wait(Duration::from_secs(3), |_, m| match m {
        MavMessage::STATUSTEXT(t) if t.text.to_str().unwrap_or("").contains("regained") => Some(()),
        _ => None,
    });
    assert!(back.is_some());
    assert_eq!(c.set_mode(5), Some(MavResult::MAV_RESULT_ACCEPTED));
}

#[test]
fn command_and_parameter_flood_from_several_clients_while_flying() {
    let d = Daemon::start(1.0);
    let pilot = d.tcp_client();
    pilot.vehicle_heartbeat().unwrap();
    pilot.take_off(1, 3.0);
    // Near the target (the last 0.3 m of a jerk-limited climb take a few tenths of a second).
    pilot
        .wait_position(Duration::from_secs(10), |p| p.relative_alt > 2850)
        .expect("airborne");
    let udp = d.udp;
    let flood_for = Duration::from_secs(3);
    let floods: Vec<_> = (0..3u8)
        .map(|k| {
            std::thread::spawn(move || {
                let sock = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
                let mut n = 0u64;
                let t0 = Instant::now();
                while t0.elapsed() < flood_for {
                    let m = if n.is_multiple_of(10) {
                        MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
                            target_system: 1,
                            target_component: 1,
                        })
                    } else {
                        command_long(
                            1,
                            MavCmd::MAV_CMD_REQUEST_MESSAGE,
                            [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                        )
                    };
                    let _ = sock.send_to(
                        &coaxsim::link::wire::codec::encode(200 + k, 190, n as u8, &m),
                        udp,
                    );
                    n += 1;
                    if n.is_multiple_of(20) {
                        std::thread::sleep(Duration::from_millis(1)); // about 10-20k messages/s per client
                    }
                }
                n
            })
        })
        .collect();
    // Meanwhile the pilot's telemetry keeps its rate and the vehicle keeps flying.
    let t0 = Instant::now();
    let mut att = 0;
    let mut alt = Vec::new();
    pilot.wait(flood_for, |_, m| {
        match m {
            MavMessage::ATTITUDE(_) => att += 1,
            MavMessage::GLOBAL_POSITION_INT(p) => alt.push(p.relative_alt),
            _ => {}
        }
        None::<()>
    });
    let secs = t0.elapsed().as_secs_f64();
    let sent: u64 = floods.into_iter().map(|h| h.join().unwrap()).sum();
    let rate = att as f64 / secs;
    // Replies to the flood go through the flooders' own link queues, not the pilot's.
    assert!(
        (7.0..=12.5).contains(&rate),
        "ATTITUDE at {rate:.1} Hz during the flood"
    );
    assert!(
        alt.iter().all(|a| (a - 3000).abs() < 300),
        "held 3 m: {alt:?}"
    );
    assert_eq!(
        pilot.set_mode(5),
        Some(MavResult::MAV_RESULT_ACCEPTED),
        "still answers the pilot"
    );
    let r = d.stop();
    eprintln!(
        "flood: {sent} messages from 3 clients in {secs:.1} s ({:.0}/s); ATTITUDE {rate:.1} Hz; {} commands acked; \
         inbound dropped {}, outbound skipped for slow peers {}, replies dropped by full link queues {}; overruns {}; real-time factor {:.3}",
        sent as f64 / secs, r.commands_acked, r.dropped_in, r.lagged_out, r.link_queue_drops, r.overruns, r.realtime_factor
    );
    assert_eq!(r.overruns, 0, "no deadline overruns");
    assert!(r.realtime_factor > 0.95);
    assert!(sent > 10_000);
}

#[test]
fn the_report_counts_each_transport_on_its_own() {
    let d = Daemon::start(1.0);
    let tcp = d.tcp_client();
    tcp.vehicle_heartbeat().expect("vehicle heard over TCP");
    for _ in 0..3 {
        assert_eq!(
            tcp.command(
                MavCmd::MAV_CMD_REQUEST_MESSAGE,
                [148.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
            ),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
    }
    let r = d.stop();
    let tcp_in = r
        .drivers
        .iter()
        .find(|x| x.endpoint.starts_with("tcpin"))
        .expect("a TCP driver");
    let udp_in = r
        .drivers
        .iter()
        .find(|x| x.endpoint.starts_with("udp"))
        .expect("a UDP driver");
    assert!(tcp_in.counts.rx_frames >= 3, "{:?}", tcp_in);
    assert_eq!(udp_in.counts.rx_frames, 0, "nobody spoke UDP: {:?}", udp_in);
    assert!(tcp_in.counts.tx_packets > 0);
    let sum: u64 = r.drivers.iter().map(|x| x.counts.rx_frames).sum();
    assert_eq!(sum, r.rx_frames, "the total is the drivers' sum");
}
