//! `coaxsim bench --sitl`: lock-step speed against a fake ArduCopter JSON backend that behaves
//! as the real one does (one servo packet in flight at 1,200 Hz, waiting for each reply), with
//! the server's busy-poll on and off, side by side in one run — and the same fake against a
//! do-nothing responder that answers every packet with a fixed reply, waiting for packets the
//! same way: the ratio of the two exchange rates is what the physics and the lock-step rules
//! cost beyond the sockets.

use std::net::UdpSocket;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use coaxsim::daemon::quantile;
use coaxsim::model::{Params, Vehicle};
use coaxsim::sitl::lockstep::{Lockstep, StepSize};
use coaxsim::sitl::mapping::ChannelMap;
use coaxsim::sitl::packet::ServoPacket;
use coaxsim::sitl::receive::next_datagram;
use coaxsim::sitl::server::{initial_status, serve_with, Waiting};
use serde_json::json;

/// ArduCopter SITL's physics rate, Hz.
const FRAME_RATE: u16 = 1200;

/// What answers the fake autopilot.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Responder {
    /// coaxsim's lock-step server.
    Coaxsim,
    /// A fixed reply to every packet, nothing computed.
    DoNothing,
}

fn lockstep() -> Lockstep {
    let p = Params::default();
    Lockstep::new(
        Vehicle::new(p.clone()),
        ChannelMap::coax(&p),
        StepSize::FrameRate,
        false,
    )
}

/// Answers every datagram on `sock` with `reply` until `stop`, waiting as `waiting` says.
fn do_nothing(sock: UdpSocket, reply: String, waiting: Waiting, stop: &AtomicBool) {
    let _ = sock.set_read_timeout(Some(Duration::from_millis(100)));
    let (mut busy, mut buf) = (Duration::ZERO, [0u8; 2048]);
    while !stop.load(Ordering::Relaxed) {
        match next_datagram(&sock, &mut buf, busy) {
            Some(r) => {
                let _ = sock.send_to(reply.as_bytes(), r.from);
                busy = waiting.busy_poll;
            }
            None => busy = Duration::ZERO,
        }
    }
}

/// One run of `secs` s against `who`: (simulated / wall speed, round-trip times in µs).
fn exchange(who: Responder, waiting: Waiting, secs: f64) -> Result<(f64, Vec<u32>)> {
    let server = UdpSocket::bind("127.0.0.1:0")?;
    let addr = server.local_addr()?;
    let ls = lockstep();
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let thread = match who {
        Responder::Coaxsim => {
            let (status_tx, _status_rx) = tokio::sync::watch::channel(initial_status(&ls));
            let (_req_tx, req_rx) = std::sync::mpsc::channel();
            std::thread::spawn(move || {
                let _keep = _req_tx;
                let stopped = move || stop2.load(Ordering::Relaxed);
                serve_with(server, ls, req_rx, status_tx, stopped, waiting);
            })
        }
        Responder::DoNothing => {
            // The reply coaxsim gives to the first packet, sent for every packet.
            let mut ls = ls;
            let first = ServoPacket {
                frame_rate: FRAME_RATE,
                frame_count: 1,
                pwm: [1500; 32],
                channels: 16,
            };
            let reply = ls.handle(&first.encode()).unwrap_or_default().to_string();
            std::thread::spawn(move || do_nothing(server, reply, waiting, &stop2))
        }
    };
    let sitl = UdpSocket::bind("127.0.0.1:0")?;
    sitl.set_read_timeout(Some(Duration::from_secs(1)))?;
    let mut pwm = [0u16; 32];
    pwm[..6].copy_from_slice(&[1500, 1500, 1500, 1500, 1650, 1650]);
    let mut rtt = Vec::new();
    let mut buf = [0u8; 4096];
    let t0 = Instant::now();
    let mut frames = 0u32;
    while t0.elapsed().as_secs_f64() < secs {
        let pkt = ServoPacket {
            frame_rate: FRAME_RATE,
            frame_count: frames + 1,
            pwm,
            channels: 16,
        };
        let t = Instant::now();
        sitl.send_to(&pkt.encode(), addr)?;
        sitl.recv(&mut buf)
            .context("no reply from the SITL server")?;
        rtt.push(t.elapsed().as_micros().min(u32::MAX as u128) as u32);
        frames += 1;
    }
    let wall = t0.elapsed().as_secs_f64();
    stop.store(true, Ordering::Relaxed);
    let _ = thread.join();
    Ok((f64::from(frames) / f64::from(FRAME_RATE) / wall, rtt))
}

/// `rounds` interleaved rounds of `secs` s each with the busy-poll on and off, against coaxsim
/// and against the do-nothing responder; medians of the speeds and exchange rates, their ratio,
/// and the round-trip quantiles of all rounds.
pub fn sitl_figures(secs: f64, rounds: usize) -> Result<serde_json::Value> {
    let mut fig = serde_json::Map::new();
    let modes = [
        ("busy_poll", Waiting::default()),
        (
            "blocking",
            Waiting {
                busy_poll: Duration::ZERO,
            },
        ),
    ];
    let mut speeds = vec![Vec::new(); modes.len()];
    let mut floor = vec![Vec::new(); modes.len()];
    let mut rtts = vec![Vec::new(); modes.len()];
    for _round in 0..rounds.max(1) {
        for (k, (_, w)) in modes.iter().enumerate() {
            let (speed, rtt) = exchange(Responder::Coaxsim, *w, secs)?;
            speeds[k].push(speed);
            rtts[k].extend(rtt);
            floor[k].push(exchange(Responder::DoNothing, *w, secs)?.0);
        }
    }
    let rate = |speed: f64| speed * f64::from(FRAME_RATE);
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for (k, (name, _)) in modes.iter().enumerate() {
        let s = &mut speeds[k];
        s.sort_by(f64::total_cmp);
        let r = &mut rtts[k];
        fig.insert(format!("sitl_speed_x_{name}"), json!(s[s.len() / 2]));
        fig.insert(format!("sitl_speed_x_{name}_rounds"), json!(s.clone()));
        fig.insert(format!("sitl_rtt_p50_us_{name}"), json!(quantile(r, 0.5)));
        fig.insert(format!("sitl_rtt_p99_us_{name}"), json!(quantile(r, 0.99)));
        fig.insert(
            format!("sitl_rtt_p999_us_{name}"),
            json!(quantile(r, 0.999)),
        );
        let ours = rate(s[s.len() / 2]);
        let none = rate(median(&mut floor[k]));
        fig.insert(format!("sitl_exchanges_per_s_{name}"), json!(ours));
        fig.insert(
            format!("sitl_exchanges_per_s_do_nothing_{name}"),
            json!(none),
        );
        fig.insert(format!("sitl_exchanges_ratio_{name}"), json!(ours / none));
        if k == 0 {
            // The headline figures: busy-poll, the mode `--speedup fast` uses.
            fig.insert("sitl_exchanges_per_s".into(), json!(ours));
            fig.insert("sitl_exchanges_ratio".into(), json!(ours / none));
        }
    }
    Ok(serde_json::Value::Object(fig))
}
