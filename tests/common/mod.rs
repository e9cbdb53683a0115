//! Test harness: a daemon in-process on ephemeral loopback ports, and a MAVLink client built
//! on the `mavlink` crate's own connections.
#![allow(dead_code)]

pub mod web;

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use coaxsim::daemon::{self, DaemonConfig, Report};
use coaxsim::link::vehicle::modes::{AutopilotKind, Identity};
use coaxsim::link::wire::endpoint::{bind, Endpoint};
use coaxsim::link::wire::signing::SigningSetup;
use coaxsim::model::Params;
use coaxsim::sim::port::Pacing;
use mavlink::dialects::ardupilotmega::*;
use mavlink::{MavConnection, MavHeader};

/// A running daemon.
pub struct Daemon {
    /// TCP server address.
    pub tcp: SocketAddr,
    /// UDP (udpin) server address.
    pub udp: SocketAddr,
    /// TCP and UDP server addresses of every endpoint group (more than one past 250 vehicles);
    /// group 0 is `tcp`, `udp`.
    pub groups: Vec<(SocketAddr, SocketAddr)>,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Report>>,
}

impl Daemon {
    /// Starts a daemon (ArduPilot personality) at `speedup` × real time.
    pub fn start(speedup: f64) -> Daemon {
        Daemon::start_with(speedup, AutopilotKind::ArduPilot, None)
    }

    /// Starts a daemon with a personality and an optional mission.
    pub fn start_with(
        speedup: f64,
        autopilot: AutopilotKind,
        mission: Option<Vec<MISSION_ITEM_INT_DATA>>,
    ) -> Daemon {
        Daemon::start_fleet(speedup, autopilot, mission, 1)
    }

    /// Starts a one-vehicle daemon with a link-loss failsafe of `failsafe_s` s.
    pub fn start_failsafe(speedup: f64, failsafe_s: f64) -> Daemon {
        Daemon::start_full(speedup, AutopilotKind::ArduPilot, None, 1, failsafe_s)
    }

    /// Starts a daemon flying `vehicles` vehicles (system ids 1..).
    pub fn start_fleet(
        speedup: f64,
        autopilot: AutopilotKind,
        mission: Option<Vec<MISSION_ITEM_INT_DATA>>,
        vehicles: usize,
    ) -> Daemon {
        Daemon::start_full(speedup, autopilot, mission, vehicles, 0.0)
    }

    /// Starts a one-vehicle daemon with MAVLink 2 signing.
    pub fn start_signed(speedup: f64, signing: SigningSetup) -> Daemon {
        Daemon::start_config(
            speedup,
            AutopilotKind::ArduPilot,
            None,
            1,
            0.0,
            Some(signing),
        )
    }

    fn start_full(
        speedup: f64,
        autopilot: AutopilotKind,
        mission: Option<Vec<MISSION_ITEM_INT_DATA>>,
        vehicles: usize,
        failsafe_s: f64,
    ) -> Daemon {
        Daemon::start_config(speedup, autopilot, mission, vehicles, failsafe_s, None)
    }

    /// Starts a daemon flying `vehicles` vehicles that records the session to `tlog` (and its
    /// replay journal beside it), with a link-loss failsafe of `failsafe_s` s.
    pub fn start_recorded(
        speedup: f64,
        vehicles: usize,
        failsafe_s: f64,
        tlog: std::path::PathBuf,
    ) -> Daemon {
        Daemon::start_cfg(
            speedup,
            AutopilotKind::ArduPilot,
            None,
            vehicles,
            failsafe_s,
            None,
            Some(tlog),
        )
    }

    fn start_config(
        speedup: f64,
        autopilot: AutopilotKind,
        mission: Option<Vec<MISSION_ITEM_INT_DATA>>,
        vehicles: usize,
        failsafe_s: f64,
        signing: Option<SigningSetup>,
    ) -> Daemon {
        Daemon::start_cfg(
            speedup, autopilot, mission, vehicles, failsafe_s, signing, None,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn start_cfg(
        speedup: f64,
        autopilot: AutopilotKind,
        mission: Option<Vec<MISSION_ITEM_INT_DATA>>,
        vehicles: usize,
        failsafe_s: f64,
        signing: Option<SigningSetup>,
        record: Option<std::path::PathBuf>,
    ) -> Daemon {
        let (addr_tx, addr_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let rt = runtime();
            rt.block_on(async move {
                let mut groups = Vec::new();
                let mut addrs = Vec::new();
                for _ in 0..daemon::groups_needed(vehicles, 1) {
                    let tcp = bind(Endpoint::TcpIn("127.0.0.1:0".parse().unwrap()))
                        .await
                        .unwrap();
                    let udp = bind(Endpoint::UdpIn("127.0.0.1:0".parse().unwrap()))
                        .await
                        .unwrap();
                    addrs.push((tcp.local_addr().unwrap(), udp.local_addr().unwrap()));
                    groups.push(vec![tcp, udp]);
                }
                addr_tx.send(addrs).unwrap();
                let cfg = DaemonConfig {
                    params: Params::default(),
                    identity: Identity {
                        sysid: 1,
                        compid: 1,
                        autopilot,
                    },
                    pacing: Pacing::Speedup(speedup),
                    mission,
                    sitl: None,
                    vehicles,
                    record,
                    failsafe_s,
                    signing,
                    limits: Default::default(),
                    web: None,
                };
                daemon::run_grouped(cfg, groups, async move {
                    let _ = stop_rx.await;
                })
                .await
                .unwrap()
            })
        });
        let groups = addr_rx.recv_timeout(Duration::from_secs(10)).unwrap();
        let (tcp, udp) = groups[0];
        Daemon {
            tcp,
            udp,
            groups,
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    /// A TCP client.
    pub fn tcp_client(&self) -> Client {
        Client::new(&format!("tcpout:{}", self.tcp), 255)
    }

    /// A TCP client of endpoint group `g`.
    pub fn group_tcp_client(&self, g: usize) -> Client {
        Client::new(&format!("tcpout:{}", self.groups[g].0), 255)
    }

    /// A UDP client with its own system id.
    pub fn udp_client(&self, sysid: u8) -> Client {
        Client::new(&format!("udpout:{}", self.udp), sysid)
    }

    /// A UDP client that signs what it sends with `key` (link id `link`) and accepts only
    /// correctly signed frames.
    pub fn signed_udp_client(&self, sysid: u8, key: [u8; 32], link: u8) -> Client {
        let cfg = mavlink::SigningConfig::new(key, link, true, false);
        Client::with_signing(&format!("udpout:{}", self.udp), sysid, Some(cfg))
    }

    /// Stops the daemon and returns its report.
    pub fn stop(mut self) -> Report {
        let _ = self.stop.take().unwrap().send(());
        self.thread.take().unwrap().join().unwrap()
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// A ground station's HEARTBEAT.
pub fn gcs_heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_GCS,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// COMMAND_LONG `command` with parameters `p` to system `sys`, component 1.
pub fn command_long(sys: u8, command: MavCmd, p: [f32; 7]) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p[0],
        param2: p[1],
        param3: p[2],
        param4: p[3],
        param5: p[4],
        param6: p[5],
        param7: p[6],
        command,
        target_system: sys,
        target_component: 1,
        confirmation: 0,
    })
}

/// PARAM_SET of `name` to `v` on system 1.
pub fn param_set(name: &str, v: f32) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: v,
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
        param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
    })
}

/// A ground-station client.
pub struct Client {
    /// The connection.
    pub conn: mavlink::Connection<MavMessage>,
    /// Our system id.
    pub sysid: u8,
    seq: std::cell::Cell<u8>,
    /// When set, `wait` stops sending GCS heartbeats (to simulate a lost link).
    pub silent: std::cell::Cell<bool>,
}

impl Client {
    fn new(addr: &str, sysid: u8) -> Client {
        Client::with_signing(addr, sysid, None)
    }

    pub fn with_signing(addr: &str, sysid: u8, signing: Option<mavlink::SigningConfig>) -> Client {
        let mut conn = mavlink::connect::<MavMessage>(addr).unwrap();
        conn.set_protocol_version(mavlink::MavlinkVersion::V2);
        conn.setup_signing(signing);
        let c = Client {
            conn,
            sysid,
            seq: std::cell::Cell::new(0),
            silent: std::cell::Cell::new(false),
        };
        c.heartbeat();
        c
    }

    /// Sends a message from (sysid, 190).
    pub fn send(&self, m: &MavMessage) {
        let h = MavHeader {
            system_id: self.sysid as u32,
            component_id: 190,
            sequence: self.seq.get(),
        };
        self.seq.set(self.seq.get().wrapping_add(1));
        self.conn.send(&h, m).unwrap();
    }

    /// Sends a GCS heartbeat.
    pub fn heartbeat(&self) {
        self.send(&gcs_heartbeat());
    }

    /// Receives until `f` returns Some or `timeout` passes.
    pub fn wait<T>(
        &self,
        timeout: Duration,
        mut f: impl FnMut(&MavHeader, &MavMessage) -> Option<T>,
    ) -> Option<T> {
        let end = Instant::now() + timeout;
        let mut last_hb = Instant::now();
        while Instant::now() < end {
            if !self.silent.get() && last_hb.elapsed() > Duration::from_millis(900) {
                self.heartbeat();
                last_hb = Instant::now();
            }
            match self.conn.try_recv() {
                Ok((h, m)) => {
                    if let Some(t) = f(&h, &m) {
                        return Some(t);
                    }
                }
                Err(_) => std::thread::sleep(Duration::from_millis(1)),
            }
        }
        None
    }

    /// Sends COMMAND_LONG and waits for its ACK.
    pub fn command(&self, command: MavCmd, p: [f32; 7]) -> Option<MavResult> {
        self.command_to(1, command, p)
    }

    /// Sends COMMAND_LONG to system `sys` and waits for its ACK from that system.
    pub fn command_to(&self, sys: u8, command: MavCmd, p: [f32; 7]) -> Option<MavResult> {
        self.send(&command_long(sys, command, p));
        self.wait(Duration::from_secs(3), |h, m| match m {
            MavMessage::COMMAND_ACK(a) if a.command == command && h.system_id == sys as u32 => {
                Some(a.result)
            }
            _ => None,
        })
    }

    /// Puts system `sys` in GUIDED, arms it and commands a take-off to `alt_m` m, asserting that
    /// each is accepted.
    pub fn take_off(&self, sys: u8, alt_m: f32) {
        let steps = [
            (
                MavCmd::MAV_CMD_DO_SET_MODE,
                [1.0, 4.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            (
                MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
            (
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt_m],
            ),
        ];
        for (cmd, p) in steps {
            assert_eq!(
                self.command_to(sys, cmd, p),
                Some(MavResult::MAV_RESULT_ACCEPTED),
                "system {sys}: {cmd:?}"
            );
        }
    }

    /// Reads parameter `name` of system 1 (None: no answer to three requests, 0.7 s each). Like
    /// a ground station it asks again: a UDP reply can be lost when the client's receive buffer
    /// is full of telemetry it has not read yet.
    pub fn read_param(&self, name: &str) -> Option<f32> {
        let req = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: -1,
            target_system: 1,
            target_component: 1,
            param_id: name.into(),
        });
        self.ask_param(&req, name)
    }

    /// Sets parameter `name` of system 1; the value the vehicle echoes (None: no answer to three
    /// tries).
    pub fn set_param(&self, name: &str, v: f32) -> Option<f32> {
        self.ask_param(&param_set(name, v), name)
    }

    fn ask_param(&self, req: &MavMessage, name: &str) -> Option<f32> {
        (0..3).find_map(|_| {
            self.send(req);
            self.param_value(name)
        })
    }

    fn param_value(&self, name: &str) -> Option<f32> {
        self.wait(Duration::from_millis(700), |_, m| match m {
            MavMessage::PARAM_VALUE(p)
                if p.param_id.to_str().unwrap().trim_end_matches('\0') == name =>
            {
                Some(p.param_value)
            }
            _ => None,
        })
    }

    /// The next heartbeat from the vehicle.
    pub fn vehicle_heartbeat(&self) -> Option<(MavHeader, HEARTBEAT_DATA)> {
        self.wait(Duration::from_secs(3), |h, m| match m {
            MavMessage::HEARTBEAT(hb)
                if h.component_id == 1 && hb.mavtype == MavType::MAV_TYPE_COAXIAL =>
            {
                Some((*h, hb.clone()))
            }
            _ => None,
        })
    }

    /// Waits until the vehicle reports `pred` on its GLOBAL_POSITION_INT.
    pub fn wait_position(
        &self,
        timeout: Duration,
        mut pred: impl FnMut(&GLOBAL_POSITION_INT_DATA) -> bool,
    ) -> Option<GLOBAL_POSITION_INT_DATA> {
        self.wait(timeout, |_, m| match m {
            MavMessage::GLOBAL_POSITION_INT(p) if pred(p) => Some(p.clone()),
            _ => None,
        })
    }

    /// Whether a STATUSTEXT containing `text` arrives within `secs`.
    pub fn said(&self, text: &str, secs: u64) -> bool {
        self.wait(Duration::from_secs(secs), |_, m| match m {
            MavMessage::STATUSTEXT(t)
                if String::from_utf8_lossy(&t.text.to_vec()).contains(text) =>
            {
                Some(())
            }
            _ => None,
        })
        .is_some()
    }

    /// The last value `f` picks from what arrives over `window` (what the socket buffered is
    /// read first): the state now, not when the buffer filled.
    pub fn latest<T>(
        &self,
        window: Duration,
        mut f: impl FnMut(&MavHeader, &MavMessage) -> Option<T>,
    ) -> Option<T> {
        let mut last = None;
        let end = Instant::now() + window;
        self.wait(window + Duration::from_millis(100), |h, m| {
            if let Some(t) = f(h, m) {
                last = Some(t);
            }
            (Instant::now() > end).then_some(())
        });
        last
    }

    /// Waits until the vehicle's heartbeat says disarmed (after a landing); whether it did.
    pub fn wait_disarmed(&self, timeout: Duration) -> bool {
        self.wait(timeout, |_, m| match m {
            MavMessage::HEARTBEAT(h)
                if h.mavtype == MavType::MAV_TYPE_COAXIAL
                    && !h
                        .base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED) =>
            {
                Some(())
            }
            _ => None,
        })
        .is_some()
    }

    /// Sets a mode with DO_SET_MODE(1, mode).
    pub fn set_mode(&self, mode: u32) -> Option<MavResult> {
        self.command(
            MavCmd::MAV_CMD_DO_SET_MODE,
            [1.0, mode as f32, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }

    /// Arms (true) or disarms.
    pub fn arm(&self, arm: bool) -> Option<MavResult> {
        self.command(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            [f32::from(u8::from(arm)), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        )
    }
}

/// A MISSION_ITEM_INT in GLOBAL_RELATIVE_ALT_INT.
pub fn item(
    seq: u16,
    command: MavCmd,
    lat: f64,
    lon: f64,
    alt: f32,
    p1: f32,
) -> MISSION_ITEM_INT_DATA {
    MISSION_ITEM_INT_DATA {
        param1: p1,
        param2: 0.0,
        param3: 0.0,
        param4: f32::NAN,
        x: (lat * 1e7).round() as i32,
        y: (lon * 1e7).round() as i32,
        z: alt,
        seq,
        command,
        target_system: 1,
        target_component: 1,
        #[allow(deprecated)]
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        current: 0,
        autocontinue: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    }
}

/// Default home.
pub const HOME: (f64, f64) = (-35.363262, 149.165237);

/// Latitude/longitude `n` m north and `e` m east of home.
pub fn offset(n: f64, e: f64) -> (f64, f64) {
    let h = coaxsim::sim::geo::Home {
        lat_deg: HOME.0,
        lon_deg: HOME.1,
        alt_m: 584.0,
    };
    let (la, lo, _) = h.to_global([n, e, 0.0]);
    (la, lo)
}

/// A two-worker runtime with timers and I/O, as the daemon's tests run it.
pub fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("a tokio runtime")
}
