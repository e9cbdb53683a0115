//! A live session over real sockets, recorded with `--record`, flies again bit for bit from its
//! tlog and journal: a take-off in GUIDED, a mission uploaded and flown in AUTO, a parameter
//! set mid-flight, a mode change, an RC override burst; the same inputs on a heavier vehicle
//! fly another flight; a record cut short replays to its last whole record; a fleet replays
//! each vehicle's inputs to its own system id.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use coaxsim::daemon::replay::{self, Change};
use coaxsim::record::journal;
use common::{item, offset, Client, Daemon};
use mavlink::dialects::ardupilotmega::*;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "coaxsim-flight-replay-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// `coaxsim replay TLOG --out OUT EXTRA…`, run to its end.
fn replay_cli(tlog: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .arg("replay")
        .arg(tlog)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .expect("runs")
}

/// Uploads `items` as a ground station does; the vehicle's MISSION_ACK result.
fn upload(c: &Client, items: &[MISSION_ITEM_INT_DATA]) -> MavMissionResult {
    c.send(&MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: items.len() as u16,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        opaque_id: 0,
    }));
    loop {
        let next = c
            .wait(Duration::from_secs(3), |_, m| match m {
                MavMessage::MISSION_REQUEST_INT(r) => Some(Ok(r.seq)),
                MavMessage::MISSION_ACK(a) => Some(Err(a.mavtype)),
                _ => None,
            })
            .expect("the vehicle drives the upload");
        match next {
            Ok(seq) => c.send(&MavMessage::MISSION_ITEM_INT(items[seq as usize].clone())),
            Err(result) => return result,
        }
    }
}

fn rc_override(ch3: u16) -> MavMessage {
    MavMessage::RC_CHANNELS_OVERRIDE(RC_CHANNELS_OVERRIDE_DATA {
        target_system: 1,
        target_component: 1,
        chan1_raw: 1500,
        chan2_raw: 1500,
        chan3_raw: ch3,
        chan4_raw: 1500,
        ..Default::default()
    })
}

/// Flies the session of the module's doc over TCP, recorded to `tlog`.
fn fly(tlog: &Path) {
    let d = Daemon::start_recorded(5.0, 1, 0.0, tlog.to_path_buf());
    let c = d.tcp_client();
    assert!(c.vehicle_heartbeat().is_some(), "no heartbeat");
    c.take_off(1, 4.0);
    c.wait(Duration::from_secs(2), |_, _| None::<()>);
    let (home_lat, home_lon) = offset(0.0, 0.0);
    let (lat, lon) = offset(6.0, 3.0);
    let wp = MavCmd::MAV_CMD_NAV_WAYPOINT;
    let items = [
        item(0, wp, home_lat, home_lon, 0.0, 0.0),
        item(1, wp, lat, lon, 5.0, 0.0),
        item(2, wp, home_lat, home_lon, 4.0, 0.0),
    ];
    assert_eq!(upload(&c, &items), MavMissionResult::MAV_MISSION_ACCEPTED);
    assert_eq!(c.set_mode(3), Some(MavResult::MAV_RESULT_ACCEPTED), "AUTO");
    assert_eq!(c.set_param("WPNAV_SPEED", 300.0), Some(300.0));
    c.wait(Duration::from_secs(2), |_, _| None::<()>);
    assert_eq!(
        c.set_mode(5),
        Some(MavResult::MAV_RESULT_ACCEPTED),
        "LOITER"
    );
    for k in 0..25 {
        c.send(&rc_override(1500 + 4 * k));
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(c.set_mode(9), Some(MavResult::MAV_RESULT_ACCEPTED), "LAND");
    c.wait(Duration::from_secs(1), |_, _| None::<()>);
    d.stop();
}

#[test]
fn a_live_session_replays_identical_and_a_heavier_vehicle_flies_another_flight() {
    let d = dir("session");
    let tlog = d.join("flight.tlog");
    fly(&tlog);
    assert!(
        journal::path_for(&tlog).exists(),
        "the journal is beside the tlog"
    );

    let r = replay::replay(&tlog, &Change::default()).expect("replays");
    assert!(
        r.identical(),
        "{:?} {:?}",
        r.comparison,
        r.recorded.problems
    );
    assert!(r.comparison.compared > 300, "{:?}", r.comparison);
    assert_eq!(r.comparison.compared, r.comparison.recorded);
    let m = &r.recorded.merits[0];
    assert!(m.max_altitude_m > 3.5, "it flew: {m:?}");
    assert!(m.settle_times_s.len() >= 2, "the goal moved: {m:?}");

    // Twice the same (SYSTEM_TIME's wall clock aside): the replay is a function of the record.
    let again = replay::run(&r.recording, &Change::default()).expect("replays");
    let first: Vec<(u64, &[u8])> = r
        .recorded
        .frames
        .iter()
        .map(|f| (0, f.as_slice()))
        .collect();
    assert!(replay::compare::compare(&first, &again.frames, false).identical());

    // The same inputs on a vehicle 40 % heavier: another flight, which the check tells apart.
    let heavier = Change {
        set: vec![(
            "VEH_MASS".into(),
            1.4 * coaxsim::model::Params::default().vehicle.mass,
        )],
        ..Change::default()
    };
    let h = replay::run(&r.recording, &heavier).expect("replays heavier");
    let hm = &h.merits[0];
    assert!(
        hm.energy_wh > m.energy_wh * 1.1,
        "{} vs {}",
        hm.energy_wh,
        m.energy_wh
    );
    let inbound = r.recording.inbound();
    let out = replay::compare::outbound(&r.recording.tlog, &inbound);
    let c = replay::compare::compare(&out, &h.frames, false);
    let div = c
        .divergence
        .expect("a heavier vehicle sends other telemetry");
    assert!(!div.message.is_empty() && !div.field.is_empty(), "{div:?}");

    // The same from the command line: a comparison, and exit 0.
    let out_dir = d.join("heavier");
    let o = replay_cli(&tlog, &out_dir, &["--set", "VEH_MASS=1.26", "--json"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out_dir.join("summary.json")).expect("summary"))
            .expect("json");
    assert_eq!(s["identical"], true);
    assert!(
        s["changed"]["difference"]["energy_wh"]
            .as_f64()
            .expect("a number")
            > 0.0,
        "{s}"
    );
    assert!(out_dir.join("recorded.csv").exists() && out_dir.join("telemetry.csv").exists());

    // Another parameter file (the global --params), and another controller's gains.
    let heavy_file = d.join("heavy.toml");
    let text = coaxsim::model::params::DEFAULT_TOML.replace("mass = 0.9\n", "mass = 1.1\n");
    assert_ne!(
        text,
        coaxsim::model::params::DEFAULT_TOML,
        "the mass line is found"
    );
    std::fs::write(&heavy_file, text).expect("write");
    for (flag, value) in [
        ("--params", heavy_file.display().to_string()),
        ("--gains", "thesis-printed".into()),
    ] {
        let out_dir = d.join(flag.trim_start_matches('-'));
        let o = replay_cli(&tlog, &out_dir, &[flag, &value, "--plot", "--json"]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{flag}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let s: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        assert!(
            s["changed"]["with"]
                .as_str()
                .expect("with")
                .starts_with(flag),
            "{s}"
        );
        assert!(
            s["changed"]["difference"]["energy_wh"]
                .as_f64()
                .expect("a number")
                != 0.0
        );
        assert!(out_dir.join("comparison.png").exists());
    }

    // A record whose tlog says something else: exit 4, and where.
    let tampered = d.join("tampered.tlog");
    let mut recs = coaxsim::record::tlog::read(&std::fs::read(&tlog).expect("tlog"));
    let att = recs
        .iter_mut()
        .rev()
        .find(|(_, f)| f[0] == 0xFD && f[7] == 30 && f[1] > 8)
        .expect("an ATTITUDE frame");
    att.1[14] ^= 0x55; // a byte of its roll
    let bytes: Vec<u8> = recs
        .iter()
        .flat_map(|(ts, f)| ts.to_be_bytes().into_iter().chain(f.iter().copied()))
        .collect();
    std::fs::write(&tampered, bytes).expect("write");
    std::fs::copy(journal::path_for(&tlog), journal::path_for(&tampered)).expect("copy");
    let o = replay_cli(&tampered, &d.join("tampered"), &[]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(4), "{text}");
    assert!(
        text.contains("replay diverged") && text.contains("ATTITUDE roll"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_record_cut_short_replays_to_its_last_whole_record_and_says_where() {
    let d = dir("cut");
    let tlog = d.join("flight.tlog");
    fly(&tlog);
    let j = std::fs::read(journal::path_for(&tlog)).expect("journal");
    let cut = d.join("cut.tlog");
    let t = std::fs::read(&tlog).expect("tlog");
    std::fs::write(&cut, &t[..t.len() * 2 / 3]).expect("write");
    // The last third of the journal gone and half a record of garbage in its place.
    let mut short = j[..j.len() * 2 / 3].to_vec();
    short.extend_from_slice(&[1, 200, 0, 0, 0, 9, 9]);
    std::fs::write(journal::path_for(&cut), short).expect("write");
    let r = replay::replay(&cut, &Change::default()).expect("replays what is whole");
    let at = r.recording.journal.cut.clone().expect("the cut is found");
    assert!(at.offset > 1000 && at.records > 100, "{at:?}");
    assert!(
        r.identical(),
        "{:?} {:?}",
        r.comparison,
        r.recorded.problems
    );
    assert!(r.comparison.compared > 100);
    let o = replay_cli(&cut, &d.join("out"), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains(&format!("the journal ends early at byte {}", at.offset)),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_fleet_session_replays_each_vehicles_inputs_to_its_own_system_id() {
    let d = dir("fleet");
    let tlog = d.join("fleet.tlog");
    {
        let daemon = Daemon::start_recorded(5.0, 3, 0.0, tlog.clone());
        let c = daemon.tcp_client();
        assert!(c.vehicle_heartbeat().is_some());
        c.take_off(2, 3.0);
        let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
        assert_eq!(
            c.command_to(3, arm, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        c.wait(Duration::from_secs(2), |_, _| None::<()>);
        daemon.stop();
    }
    let r = replay::replay(&tlog, &Change::default()).expect("replays");
    assert!(
        r.identical(),
        "{:?} {:?}",
        r.comparison,
        r.recorded.problems
    );
    let m = &r.recorded.merits;
    assert_eq!(m.len(), 3);
    assert!(m[1].max_altitude_m > 2.0, "system 2 took off: {:?}", m[1]);
    assert!(m[0].max_altitude_m < 0.1 && m[2].max_altitude_m < 0.1);
    assert!(
        !m[0].armed_at_end && m[2].armed_at_end,
        "system 3 only armed"
    );
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_journal_of_valid_records_with_nonsense_in_them_is_replayed_without_a_panic_or_a_hang() {
    use coaxsim::daemon::replay::session::Session;
    use coaxsim::daemon::DaemonConfig;
    use coaxsim::record::journal::{encode, Entry, MAGIC};
    use coaxsim::sim::journal::Note;
    use coaxsim::sim::port::Pacing;

    let d = dir("nonsense");
    let tlog = d.join("x.tlog");
    std::fs::write(&tlog, [0u8; 5]).expect("tlog");
    let cfg = DaemonConfig::new(coaxsim::model::Params::default(), Pacing::Speedup(1.0));
    let header = serde_json::to_string(&Session::of(&cfg, 250)).expect("json");
    let from: std::net::SocketAddr = "127.0.0.1:9".parse().expect("addr");
    let garbage = Entry::Incoming {
        now_ns: 5,
        link: 99,
        group: 7,
        from,
        frame: vec![0xFD, 200, 1, 2],
    };
    let heartbeat = coaxsim::link::wire::codec::encode(
        255,
        190,
        0,
        &MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            param1: 1.0,
            target_system: 1,
            target_component: 1,
            ..Default::default()
        }),
    );
    let entries = [
        Entry::Header(header),
        garbage,
        Entry::Tick { now_ns: u64::MAX },
        Entry::Read {
            step: u64::MAX,
            requests: 0,
        },
        Entry::Applied {
            vehicle: 999,
            step: 5,
        },
        Entry::Sent {
            vehicle: 7,
            note: Some(Note::SetMode(999)),
        },
        Entry::Event {
            vehicle: 3,
            what: "nothing".into(),
        },
        Entry::Emitted {
            vehicle: 3,
            step: u64::MAX,
        },
        Entry::Open { links: vec![] },
        Entry::Incoming {
            now_ns: 6,
            link: 1,
            group: 0,
            from,
            frame: heartbeat,
        },
        Entry::Applied {
            vehicle: 0,
            step: 2,
        },
        Entry::End { step: 100 },
    ];
    let mut bytes = MAGIC.to_vec();
    entries.iter().for_each(|e| encode(e, &mut bytes));
    std::fs::write(journal::path_for(&tlog), bytes).expect("journal");
    let t = std::time::Instant::now();
    let r = replay::replay(&tlog, &Change::default()).expect("replays what it can");
    assert!(t.elapsed() < Duration::from_secs(60), "{:?}", t.elapsed());
    assert!(!r.identical() && !r.recorded.problems.is_empty());
    assert!(r.recorded.steps <= 100, "no step past the recorded end");
    let _ = std::fs::remove_dir_all(d);
}
