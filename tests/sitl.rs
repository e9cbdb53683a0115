//! A fake ArduPilot SITL (written from the JSON backend's protocol, ArduPilot's SIM_JSON) against
//! the daemon in `--sitl ardupilot` mode over real UDP: reply format, lockstep, frames, channel
//! signs and a closed loop flown with ArduCopter's coax channel conventions.

use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use coaxsim::daemon::{self, DaemonConfig, SitlSetup};
use coaxsim::link::vehicle::modes::{AutopilotKind, Identity};
use coaxsim::link::wire::endpoint::{bind, Endpoint};
use coaxsim::model::Params;
use coaxsim::sim::port::Pacing;
use coaxsim::sitl::packet::ServoPacket;
use coaxsim::sitl::{ChannelMap, StepSize};
use serde_json::Value;

struct Physics {
    addr: SocketAddr,
    /// The true-state MAVLink link (TCP).
    truth: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<daemon::Report>>,
}

impl Physics {
    fn start() -> Physics {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        let addr = sock.local_addr().unwrap();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let (truth_tx, truth_rx) = std::sync::mpsc::channel();
        let thread = std::thread::spawn(move || {
            let rt = tokio::runtime::Runtime::new().unwrap();
            rt.block_on(async move {
                let p = Params::default();
                let map = ChannelMap::coax(&p);
                let tcp = bind(Endpoint::TcpIn("127.0.0.1:0".parse().unwrap()))
                    .await
                    .unwrap();
                truth_tx.send(tcp.local_addr().unwrap()).unwrap();
                let cfg = DaemonConfig {
                    identity: Identity {
                        sysid: 101,
                        compid: 1,
                        autopilot: AutopilotKind::ArduPilot,
                    },
                    sitl: Some(SitlSetup {
                        socket: sock,
                        map,
                        step: StepSize::FrameRate,
                        no_time_sync: false,
                    }),
                    ..DaemonConfig::new(p, Pacing::Speedup(1.0))
                };
                daemon::run(cfg, vec![tcp], async move {
                    let _ = stop_rx.await;
                })
                .await
                .unwrap()
            })
        });
        Physics {
            addr,
            truth: truth_rx.recv_timeout(Duration::from_secs(10)).unwrap(),
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    fn stop(mut self) -> daemon::Report {
        let _ = self.stop.take().unwrap().send(());
        self.thread.take().unwrap().join().unwrap()
    }
}

/// The fake SITL side.
struct FakeSitl {
    sock: UdpSocket,
    to: SocketAddr,
    frame: u32,
    last_ts: f64,
}

/// A parsed reply, with SITL's own framing checks applied.
#[derive(Debug, Clone)]
struct Reply {
    raw: String,
    ts: f64,
    gyro: [f64; 3],
    accel: [f64; 3],
    pos: [f64; 3],
    vel: [f64; 3],
    att: [f64; 3],
}

fn v3(v: &Value) -> [f64; 3] {
    [
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    ]
}

impl FakeSitl {
    fn new(to: SocketAddr) -> FakeSitl {
        let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
        sock.set_read_timeout(Some(Duration::from_millis(500)))
            .unwrap();
        FakeSitl {
            sock,
            to,
            frame: 0,
            last_ts: -1.0,
        }
    }

    fn send(&self, frame: u32, pwm: &[u16]) {
        let mut p = [0u16; 32];
        p[..pwm.len()].copy_from_slice(pwm);
        let pkt = ServoPacket {
            frame_rate: 1000,
            frame_count: frame,
            pwm: p,
            channels: 16,
        };
        self.sock.send_to(&pkt.encode(), self.to).unwrap();
    }

    fn recv(&self) -> Option<Reply> {
        let mut buf = [0u8; 4096];
        let n = self.sock.recv(&mut buf).ok()?;
        let raw = String::from_utf8(buf[..n].to_vec()).unwrap();
        // SITL's parser rules: leading and trailing newline, no space after a colon.
        assert!(
            raw.starts_with('\n') && raw.ends_with('\n'),
            "framing: {raw:?}"
        );
        assert!(!raw.contains(": "), "space after colon: {raw}");
        let v: Value = serde_json::from_str(raw.trim()).unwrap();
        let q = &v["quaternion"];
        assert!(q.as_array().unwrap().len() == 4);
        Some(Reply {
            ts: v["timestamp"].as_f64().unwrap(),
            gyro: v3(&v["imu"]["gyro"]),
            accel: v3(&v["imu"]["accel_body"]),
            pos: v3(&v["position"]),
            vel: v3(&v["velocity"]),
            att: v3(&v["attitude"]),
            raw,
        })
    }

    /// Sends the next frame and checks the reply's timestamp increases.
    fn step(&mut self, pwm: &[u16]) -> Reply {
        self.send(self.frame, pwm);
        let r = self.recv().expect("one reply per servo packet");
        assert!(
            r.ts > self.last_ts,
            "timestamp must increase: {} then {}",
            self.last_ts,
            r.ts
        );
        self.last_ts = r.ts;
        self.frame += 1;
        r
    }
}

const REST: [u16; 6] = [1500, 1500, 1500, 1500, 1000, 1000];

#[test]
fn replies_parse_under_sitl_rules_and_read_gravity_at_rest() {
    let ph = Physics::start();
    let mut f = FakeSitl::new(ph.addr);
    let boot = [1000u16; 16];
    for _ in 0..200 {
        f.step(&boot);
    }
    let r = f.step(&REST);
    assert!((r.ts - 0.201).abs() < 1e-9, "1/frame_rate steps: {}", r.ts);
    assert!(
        (r.accel[0]).abs() < 1e-9
            && (r.accel[1]).abs() < 1e-9
            && (r.accel[2] + 9.80665).abs() < 0.01,
        "{:?}",
        r.accel
    );
    assert!(r.pos.iter().all(|x| x.abs() < 1e-9) && r.gyro.iter().all(|x| x.abs() < 1e-9));
    assert!(r.raw.contains("\"gyro\":[") && r.raw.contains("\"accel_body\":["));
    let rep = ph.stop();
    assert_eq!(rep.sitl.unwrap().steps, 201);
}

#[test]
fn lockstep_duplicates_restarts_drops_and_garbage() {
    let ph = Physics::start();
    let mut f = FakeSitl::new(ph.addr);
    for _ in 0..50 {
        f.step(&REST);
    }
    // The same frame_count again: the cached reply, byte for byte, no step.
    f.send(f.frame - 1, &REST);
    let again = f.recv().unwrap();
    f.send(f.frame - 1, &REST);
    let third = f.recv().unwrap();
    assert_eq!(again.raw, third.raw);
    assert!((again.ts - 0.05).abs() < 1e-9);
    // Garbage and wrong sizes: counted and ignored (no reply), then the next packet is answered.
    f.sock.send_to(b"not a servo packet", ph.addr).unwrap();
    let mut bad = ServoPacket {
        frame_rate: 1000,
        frame_count: 99,
        pwm: [0; 32],
        channels: 16,
    }
    .encode();
    bad[0] = 0;
    f.sock.send_to(&bad, ph.addr).unwrap();
    assert!(f.recv().is_none(), "no reply to malformed datagrams");
    // A dropped packet (frame count jumps): answered, one step.
    f.frame += 3;
    let r = f.step(&REST);
    assert!((r.ts - 0.051).abs() < 1e-9);
    // SITL restarted (frame count back to 0): the vehicle resets to its start state.
    for _ in 0..300 {
        f.step(&[1500, 1500, 1500, 1500, 1900, 1900]);
    }
    let up = f.step(&REST);
    assert!(up.pos[2] < -0.1, "it climbed: {:?}", up.pos);
    f.frame = 0;
    f.last_ts = -1.0;
    let r = f.step(&REST);
    assert!(
        (r.ts - 0.001).abs() < 1e-9 && r.pos[2].abs() < 1e-9,
        "reset: {:?}",
        r
    );
    let stats = ph.stop().sitl.unwrap();
    assert_eq!((stats.duplicates, stats.resets, stats.missed), (2, 1, 1));
    assert!(stats.malformed >= 2);
}

/// Climbs to about `alt` m with both motors, then hovers with a simple PD loop (the fake SITL's
/// own controller, ArduCopter channel conventions) and returns the fake.
fn airborne(ph: &Physics, alt: f64) -> (FakeSitl, Reply) {
    let mut f = FakeSitl::new(ph.addr);
    let mut r = f.step(&REST);
    for _ in 0..20_000 {
        r = f.step(&hover_pwm(&r, alt, 0.0, 0.0, 0.0));
        if (-r.pos[2] - alt).abs() < 0.05
            && r.vel[2].abs() < 0.05
            && r.att[0].abs() < 0.01
            && r.att[1].abs() < 0.01
        {
            break;
        }
    }
    assert!(
        (-r.pos[2] - alt).abs() < 0.2,
        "reached {alt} m: {:?}",
        r.pos
    );
    (f, r)
}

/// A fake autopilot: altitude PD on the motors (ch5/ch6), attitude PD on the servos (ch1 roll,
/// ch2 pitch: above 1500 asks for +roll / +pitch), yaw hold by the motor difference.
fn hover_pwm(r: &Reply, alt: f64, roll_sp: f64, pitch_sp: f64, yaw_sp: f64) -> Vec<u16> {
    let hover = 3096.0 / 4600.0;
    let thr = (hover + 0.08 * (alt + r.pos[2]) + 0.08 * r.vel[2]).clamp(0.0, 1.0);
    let roll = (2.0 * (roll_sp - r.att[0]) - 0.3 * r.gyro[0]).clamp(-1.0, 1.0);
    let pitch = (2.0 * (pitch_sp - r.att[1]) - 0.3 * r.gyro[1]).clamp(-1.0, 1.0);
    let yaw = (0.05 * (yaw_sp - r.att[2]) - 0.02 * r.gyro[2]).clamp(-0.1, 0.1);
    let servo = |a: f64| (1500.0 + 400.0 * a).round() as u16;
    let motor = |t: f64| (1000.0 + 1000.0 * t.clamp(0.0, 1.0)).round() as u16;
    vec![
        servo(roll),
        servo(pitch),
        servo(-roll),
        servo(-pitch),
        motor(thr + yaw),
        motor(thr - yaw),
    ]
}

#[test]
fn channel_signs_follow_arducopter() {
    let ph = Physics::start();
    let (mut f, r0) = airborne(&ph, 5.0);
    let base = hover_pwm(&r0, 5.0, 0.0, 0.0, 0.0);
    // Climb: both motors up raises the vehicle.
    let mut r = r0.clone();
    for _ in 0..300 {
        let mut p = base.clone();
        p[4] += 100;
        p[5] += 100;
        r = f.step(&p);
    }
    assert!(r.vel[2] < -0.2, "climbing: vd = {}", r.vel[2]);
    let (mut f, r0) = airborne(&ph, 5.0);
    let base = hover_pwm(&r0, 5.0, 0.0, 0.0, 0.0);
    // Positive roll servo (ch1 > 1500) rolls right.
    let mut p = base.clone();
    p[0] = 1600;
    for _ in 0..50 {
        r = f.step(&p);
    }
    assert!(r.gyro[0] > 0.0 && r.att[0] > 0.0, "roll right: {:?}", r.att);
    let (mut f, r0) = airborne(&ph, 5.0);
    let base = hover_pwm(&r0, 5.0, 0.0, 0.0, 0.0);
    // Positive pitch servo (ch2 > 1500) pitches nose up.
    let mut p = base.clone();
    p[1] = 1600;
    for _ in 0..50 {
        r = f.step(&p);
    }
    assert!(r.gyro[1] > 0.0 && r.att[1] > 0.0, "nose up: {:?}", r.att);
    // Upper (CCW, ch5) faster than lower (ch6) yaws right.
    let (mut f, r0) = airborne(&ph, 5.0);
    let mut p = hover_pwm(&r0, 5.0, 0.0, 0.0, 0.0);
    p[4] += 40;
    p[5] -= 40;
    for _ in 0..100 {
        r = f.step(&p);
    }
    assert!(r.gyro[2] > 0.0, "yaw right: r = {}", r.gyro[2]);
    // Pitch forward (nose down, commanded through the loop) moves North.
    let (mut f, mut r) = airborne(&ph, 5.0);
    for _ in 0..2000 {
        r = f.step(&hover_pwm(&r, 5.0, 0.0, -0.1, 0.0));
    }
    assert!(
        r.att[1] < -0.05 && r.vel[0] > 0.3,
        "nose down flies North: att {:?} vel {:?}",
        r.att,
        r.vel
    );
    ph.stop();
}

#[test]
fn closed_loop_hover_on_the_fake_side() {
    let ph = Physics::start();
    let (mut f, mut r) = airborne(&ph, 5.0);
    let mut worst_alt: f64 = 0.0;
    let mut worst_tilt: f64 = 0.0;
    for k in 0..10_000 {
        // A roll step to 0.1 rad at 3 s, back at 6 s.
        let roll_sp = if (3000..6000).contains(&k) { 0.1 } else { 0.0 };
        r = f.step(&hover_pwm(&r, 5.0, roll_sp, 0.0, 0.0));
        worst_alt = worst_alt.max((-r.pos[2] - 5.0).abs());
        if k > 1000 && !(3000..6500).contains(&k) {
            worst_tilt = worst_tilt.max(r.att[0].abs().max(r.att[1].abs()));
        }
        if k == 5900 {
            assert!(
                (r.att[0] - 0.1).abs() < 0.02,
                "tracks the roll step: {}",
                r.att[0]
            );
        }
    }
    assert!(worst_alt < 0.5, "altitude held within {worst_alt} m");
    assert!(worst_tilt < 0.02, "level within {worst_tilt} rad");
    let stats = ph.stop().sitl.unwrap();
    assert_eq!(stats.malformed, 0);
}

#[test]
fn the_true_state_link_says_an_external_autopilot_flies() {
    use mavlink::dialects::ardupilotmega::*;
    use mavlink::MavConnection;
    let ph = Physics::start();
    let (mut f, _) = airborne(&ph, 2.0);
    let conn = mavlink::connect::<MavMessage>(&format!("tcpout:{}", ph.truth)).unwrap();
    let (mut hb, mut att) = (None, 0);
    let end = std::time::Instant::now() + Duration::from_secs(3);
    let mut r = f.step(&REST);
    while std::time::Instant::now() < end && (hb.is_none() || att < 3) {
        r = f.step(&hover_pwm(&r, 2.0, 0.0, 0.0, 0.0));
        if let Ok((h, m)) = conn.try_recv() {
            match m {
                MavMessage::HEARTBEAT(b) if h.system_id == 101 => hb = Some(b),
                MavMessage::ATTITUDE(_) => att += 1,
                _ => {}
            }
        }
    }
    let hb = hb.expect("a heartbeat on the true-state link");
    assert_eq!(hb.autopilot, MavAutopilot::MAV_AUTOPILOT_INVALID);
    assert!(!hb
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED));
    assert_eq!(hb.custom_mode, 0);
    assert!(att >= 3, "the true state streams");
    ph.stop();
}
