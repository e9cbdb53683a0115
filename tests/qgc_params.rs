//! The parameter set the daemon exposes, checked against the groups QGroundControl's ArduPilot
//! plugin dereferences together: where QGC looks one parameter up without reporting it missing
//! (`getParameterFact(…, false)` or after `parameterExists`) and then uses the others of its
//! group, a vehicle must expose the group whole or not at all. A partial group is at best a QML
//! error on a setup page; at worst a null `Fact*` in C++ — QGC master (October 2025) dies with
//! SIGSEGV in `APMFrameClass::APMFrameClass` when `FRAME_CLASS` exists without `FRAME_TYPE`.
//!
//! Read from mavlink/qgroundcontrol (v5.x and master, 2025): `src/AutoPilotPlugins/APM/`
//! `APMAirframeComponentController.cc`, `APMSensorsComponent.cc`, `APMRadioComponent.cc`,
//! `APMFlightModesComponentController.cc`, `APMSafetyComponentSummary.qml`,
//! `APMPowerComponentSummary.qml`, `APMFollowComponentSummary.qml`, `APMAutoPilotPlugin.cc`.

mod common;

use std::collections::HashMap;
use std::time::Duration;

use common::Daemon;
use mavlink::dialects::ardupilotmega::*;

/// What makes QGC dereference a group.
enum When {
    /// The named parameter exists.
    Exists(&'static str),
    /// The named parameter exists and is not 0.
    NonZero(&'static str),
}

/// One group: the QGC file that reads it, when, and what it then reads.
struct Group {
    source: &'static str,
    when: When,
    needs: &'static [&'static str],
}

/// The table. Each row: if `when` holds on the vehicle's parameters, every name of `needs`
/// must exist.
const GROUPS: &[Group] = &[
    // _fillFrameClasses builds an APMFrameClass per class with _frameTypeFact, which it
    // dereferences (enumValues) unchecked: the crash.
    Group {
        source: "APMAirframeComponentController.cc",
        when: When::Exists("FRAME_CLASS"),
        needs: &["FRAME_TYPE"],
    },
    Group {
        source: "APMAirframeComponentController.cc",
        when: When::Exists("FRAME_TYPE"),
        needs: &["FRAME_CLASS"],
    },
    // compassSetupNeeded: a compass with a device id is looked at by its USE flag and offsets.
    Group {
        source: "APMSensorsComponent.cc",
        when: When::NonZero("COMPASS_DEV_ID"),
        needs: &[
            "COMPASS_USE",
            "COMPASS_OFS_X",
            "COMPASS_OFS_Y",
            "COMPASS_OFS_Z",
        ],
    },
    Group {
        source: "APMSensorsComponent.cc",
        when: When::NonZero("COMPASS_DEV_ID2"),
        needs: &[
            "COMPASS_USE2",
            "COMPASS_OFS2_X",
            "COMPASS_OFS2_Y",
            "COMPASS_OFS2_Z",
        ],
    },
    Group {
        source: "APMSensorsComponent.cc",
        when: When::NonZero("COMPASS_DEV_ID3"),
        needs: &[
            "COMPASS_USE3",
            "COMPASS_OFS3_X",
            "COMPASS_OFS3_Y",
            "COMPASS_OFS3_Z",
        ],
    },
    // accelSetupNeeded reads the three offsets of the first accelerometer together.
    Group {
        source: "APMSensorsComponent.cc",
        when: When::Exists("INS_ACCOFFS_X"),
        needs: &["INS_ACCOFFS_Y", "INS_ACCOFFS_Z"],
    },
    // setupComplete: the four RCMAP_* are read together (and each mapped channel's
    // RCn_MIN/MAX/TRIM, checked by `mapped_channels_have_ranges` below).
    Group {
        source: "APMRadioComponent.cc",
        when: When::Exists("RCMAP_ROLL"),
        needs: &["RCMAP_PITCH", "RCMAP_YAW", "RCMAP_THROTTLE"],
    },
    // Simple modes are offered only with both; each is then written.
    Group {
        source: "APMFlightModesComponentController.cc",
        when: When::Exists("SIMPLE"),
        needs: &["SUPER_SIMPLE"],
    },
    Group {
        source: "APMFlightModesComponentController.cc",
        when: When::Exists("FLTMODE1"),
        needs: &[
            "FLTMODE2",
            "FLTMODE3",
            "FLTMODE4",
            "FLTMODE5",
            "FLTMODE6",
            "FLTMODE_CH",
        ],
    },
    // The copter's GeoFence row reads enable, type and action together.
    Group {
        source: "APMSafetyComponentSummary.qml",
        when: When::Exists("FENCE_ENABLE"),
        needs: &["FENCE_TYPE", "FENCE_ACTION"],
    },
    Group {
        source: "APMSafetyComponentSummary.qml",
        when: When::Exists("FENCE_TYPE"),
        needs: &["FENCE_ENABLE", "FENCE_ACTION"],
    },
    Group {
        source: "APMSafetyComponentSummary.qml",
        when: When::Exists("FENCE_ACTION"),
        needs: &["FENCE_ENABLE", "FENCE_TYPE"],
    },
    // A monitored battery shows its low and critical failsafe actions.
    Group {
        source: "APMSafetyComponentSummary.qml",
        when: When::NonZero("BATT_MONITOR"),
        needs: &["BATT_FS_LOW_ACT", "BATT_FS_CRT_ACT", "BATT_CAPACITY"],
    },
    Group {
        source: "APMSafetyComponentSummary.qml",
        when: When::NonZero("BATT2_MONITOR"),
        needs: &["BATT2_FS_LOW_ACT", "BATT2_FS_CRT_ACT"],
    },
    Group {
        source: "APMPowerComponentSummary.qml",
        when: When::Exists("BATT_CAPACITY"),
        needs: &["BATT_MONITOR"],
    },
    // APMSensorParams.qml: the compass priority list is read whole once PRIO1 exists, and the
    // three barometer ids once BARO1_DEVID exists (the Sensors summary).
    Group {
        source: "APMSensorParams.qml",
        when: When::Exists("COMPASS_PRIO1_ID"),
        needs: &["COMPASS_PRIO2_ID", "COMPASS_PRIO3_ID"],
    },
    Group {
        source: "APMSensorParams.qml",
        when: When::Exists("BARO1_DEVID"),
        needs: &["BARO2_DEVID", "BARO3_DEVID"],
    },
    // The follow page (debug builds) shows every FOLL_* once FOLL_SYSID exists.
    Group {
        source: "APMFollowComponentSummary.qml",
        when: When::Exists("FOLL_SYSID"),
        needs: &[
            "FOLL_ENABLE",
            "FOLL_DIST_MAX",
            "FOLL_OFS_X",
            "FOLL_OFS_Y",
            "FOLL_OFS_Z",
            "FOLL_OFS_TYPE",
            "FOLL_ALT_TYPE",
            "FOLL_YAW_BEHAVE",
        ],
    },
];

/// Parameters QGroundControl's ArduPilot plugin reads without asking whether they exist: each
/// missing one is reported ("Parameters are missing from firmware…", then the setup pages go
/// red). The list a real QGC master build (October 2025) reported against the daemon, and the
/// ones its v5 sources read the same way (`APMRadioComponent.cc`, `APMSensorsComponent.cc`,
/// `APMFlightModesComponent.qml`, `APMSafetyComponentSummary.qml`, `APMPowerComponentSummary.qml`,
/// `APMSafetyComponentCopter.qml`).
const UNCONDITIONAL: &[&str] = &[
    "RCMAP_ROLL",
    "RCMAP_PITCH",
    "RCMAP_YAW",
    "RCMAP_THROTTLE",
    "RC1_MIN",
    "RC1_MAX",
    "RC1_TRIM",
    "RC2_MIN",
    "RC2_MAX",
    "RC2_TRIM",
    "RC3_MIN",
    "RC3_MAX",
    "RC3_TRIM",
    "RC4_MIN",
    "RC4_MAX",
    "RC4_TRIM",
    "COMPASS_DEV_ID",
    "COMPASS_DEV_ID2",
    "COMPASS_DEV_ID3",
    "COMPASS_PRIMARY",
    "COMPASS_OFS_X",
    "COMPASS_OFS_Y",
    "COMPASS_OFS_Z",
    "COMPASS_OFS2_X",
    "COMPASS_OFS2_Y",
    "COMPASS_OFS2_Z",
    "COMPASS_OFS3_X",
    "COMPASS_OFS3_Y",
    "COMPASS_OFS3_Z",
    "COMPASS_DEC",
    "INS_ACCOFFS_X",
    "INS_ACCOFFS_Y",
    "INS_ACCOFFS_Z",
    "FLTMODE1",
    "FLTMODE2",
    "FLTMODE3",
    "FLTMODE4",
    "FLTMODE5",
    "FLTMODE6",
    "FLTMODE_CH",
    "SIMPLE",
    "SUPER_SIMPLE",
    "BATT_MONITOR",
    "BATT_CAPACITY",
    "FS_THR_ENABLE",
    "FS_OPTIONS",
    "FS_GCS_ENABLE",
    "FENCE_ENABLE",
    "FENCE_TYPE",
    "FENCE_ACTION",
    "FENCE_ALT_MAX",
    "FENCE_RADIUS",
    "ARMING_CHECK",
    "BATT_LOW_VOLT",
    "BATT_CRT_VOLT",
    "BATT_LOW_MAH",
    "BATT_CRT_MAH",
    "BATT_FS_LOW_ACT",
    "BATT_FS_CRT_ACT",
    "RTL_ALT",
    "LAND_SPEED",
    "FRAME_CLASS",
    "FRAME_TYPE",
];

/// Every parameter the daemon lists, by name, downloaded as a ground station does.
fn download(d: &Daemon) -> HashMap<String, f32> {
    let c = d.tcp_client();
    c.send(&MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: 1,
        target_component: 0,
    }));
    let mut by_index = HashMap::new();
    c.wait(Duration::from_secs(20), |_, m| match m {
        MavMessage::PARAM_VALUE(p) => {
            let name = p
                .param_id
                .to_str()
                .unwrap()
                .trim_end_matches('\0')
                .to_string();
            by_index.insert(p.param_index, (name, p.param_value));
            (by_index.len() == p.param_count as usize).then_some(())
        }
        _ => None,
    })
    .expect("every parameter within 20 s");
    by_index.into_values().collect()
}

/// The groups of [`GROUPS`] the set breaks, as readable lines.
fn broken(params: &HashMap<String, f32>) -> Vec<String> {
    let mut out = Vec::new();
    for g in GROUPS {
        let (holds, name) = match g.when {
            When::Exists(n) => (params.contains_key(n), n),
            When::NonZero(n) => (params.get(n).is_some_and(|v| *v != 0.0), n),
        };
        if !holds {
            continue;
        }
        let missing: Vec<_> = g
            .needs
            .iter()
            .filter(|n| !params.contains_key(**n))
            .collect();
        if !missing.is_empty() {
            out.push(format!("{}: {name} without {missing:?}", g.source));
        }
    }
    out
}

#[test]
fn the_daemon_exposes_every_qgc_parameter_group_whole_or_not_at_all() {
    let d = Daemon::start(1.0);
    let params = download(&d);
    d.stop();
    assert!(
        params.contains_key("FRAME_CLASS"),
        "the table is tested on a set with FRAME_CLASS"
    );
    let broken = broken(&params);
    assert!(
        broken.is_empty(),
        "partial QGroundControl groups:\n{}",
        broken.join("\n")
    );
}

#[test]
fn every_parameter_qgc_reads_unconditionally_exists_and_its_setup_pages_are_green() {
    let d = Daemon::start(1.0);
    let p = download(&d);
    d.stop();
    let missing: Vec<_> = UNCONDITIONAL
        .iter()
        .filter(|n| !p.contains_key(**n))
        .collect();
    assert!(missing.is_empty(), "missing: {missing:?}");
    // APMRadioComponent::setupComplete: every RCMAP_* > 0, and the mapped channels not all
    // at QGC's defaults 1100/1900/1500.
    let calibrated = ["RCMAP_ROLL", "RCMAP_PITCH", "RCMAP_YAW", "RCMAP_THROTTLE"]
        .iter()
        .any(|m| {
            let ch = p[*m] as i32;
            assert!(ch > 0, "{m} = {ch}");
            p[&format!("RC{ch}_MIN")] != 1100.0
                || p[&format!("RC{ch}_MAX")] != 1900.0
                || p[&format!("RC{ch}_TRIM")] != 1500.0
        });
    assert!(calibrated, "the radio looks uncalibrated to QGC");
    // APMSensorsComponent: accelerometer offsets not all zero; a used compass with offsets.
    assert!(["INS_ACCOFFS_X", "INS_ACCOFFS_Y", "INS_ACCOFFS_Z"]
        .iter()
        .any(|n| p[*n] != 0.0));
    for (id, used, ofs) in [
        ("COMPASS_DEV_ID", "COMPASS_USE", "COMPASS_OFS"),
        ("COMPASS_DEV_ID2", "COMPASS_USE2", "COMPASS_OFS2"),
        ("COMPASS_DEV_ID3", "COMPASS_USE3", "COMPASS_OFS3"),
    ] {
        if p[id] != 0.0 && p[used] != 0.0 {
            for ax in ["X", "Y", "Z"] {
                assert_ne!(
                    p[&format!("{ofs}_{ax}")],
                    0.0,
                    "{ofs}_{ax} of a used compass"
                );
            }
        }
    }
    assert_ne!(p["COMPASS_DEV_ID"], 0.0, "one simulated compass");
}

#[test]
fn mapped_channels_have_ranges() {
    // APMRadioComponent::setupComplete and _connectSetupTriggers read RCn_MIN/MAX/TRIM of the
    // channel each RCMAP_* names (through getParameter, which reports a missing one).
    let d = Daemon::start(1.0);
    let params = download(&d);
    d.stop();
    for map in ["RCMAP_ROLL", "RCMAP_PITCH", "RCMAP_YAW", "RCMAP_THROTTLE"] {
        let Some(ch) = params.get(map) else { continue };
        for end in ["MIN", "MAX", "TRIM"] {
            let name = format!("RC{}_{end}", *ch as i32);
            assert!(params.contains_key(&name), "{map} = {ch} without {name}");
        }
    }
}

#[test]
fn the_table_catches_a_partial_group() {
    // The check itself can fail: FRAME_CLASS alone, a used compass without offsets.
    let set = |names: &[(&str, f32)]| -> HashMap<String, f32> {
        names.iter().map(|(n, v)| (n.to_string(), *v)).collect()
    };
    let b = broken(&set(&[("FRAME_CLASS", 9.0)]));
    assert_eq!(b.len(), 1, "{b:?}");
    assert!(b[0].contains("FRAME_TYPE"));
    assert_eq!(broken(&set(&[("COMPASS_DEV_ID", 0.0)])).len(), 0);
    assert_eq!(broken(&set(&[("COMPASS_DEV_ID", 97539.0)])).len(), 1);
    assert!(broken(&set(&[("FRAME_CLASS", 9.0), ("FRAME_TYPE", 1.0)])).is_empty());
}
