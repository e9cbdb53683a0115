//! `coaxsim bench --sitl`: lock-step speed against a fake ArduCopter JSON backend that behaves
//! as the real one does (one servo packet in flight at 1,200 Hz, waiting for each reply), with
//! the server's busy-poll on and off, side by side in one run.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use coaxsim::daemon::quantile;
use coaxsim::model::{Params, Vehicle};
use coaxsim::sitl::lockstep::{Lockstep, StepSize};
use coaxsim::sitl::mapping::ChannelMap;
use coaxsim::sitl::packet::ServoPacket;
use coaxsim::sitl::server::{initial_status, serve_with, Waiting};
use serde_json::json;

/// ArduCopter SITL's physics rate, Hz.
const FRAME_RATE: u16 = 1200;

/// One run of `secs` s: (simulated / wall speed, round-trip times in µs).
fn exchange(waiting: Waiting, secs: f64) -> Result<(f64, Vec<u32>)> {
    let server = UdpSocket::bind("127.0.0.1:0")?;
    let addr = server.local_addr()?;
    let p = Params::default();
    let ls = Lockstep::new(
        Vehicle::new(p.clone()),
        ChannelMap::coax(&p),
        StepSize::FrameRate,
        false,
    );
    let (status_tx, _status_rx) = tokio::sync::watch::channel(initial_status(&ls));
    let (_req_tx, req_rx) = std::sync::mpsc::channel();
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let stop2 = stop.clone();
    let thread = std::thread::spawn(move || {
        serve_with(
            server,
            ls,
            req_rx,
            status_tx,
            move || stop2.load(std::sync::atomic::Ordering::Relaxed),
            waiting,
        )
    });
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
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = thread.join();
    Ok((f64::from(frames) / f64::from(FRAME_RATE) / wall, rtt))
}

/// Five interleaved rounds of `secs` s each with the busy-poll on and off; medians of the
/// speeds, and the round-trip quantiles of all rounds.
pub fn sitl_figures(secs: f64) -> Result<serde_json::Value> {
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
    let mut rtts = vec![Vec::new(); modes.len()];
    for _round in 0..5 {
        for (k, (_, w)) in modes.iter().enumerate() {
            let (speed, rtt) = exchange(*w, secs)?;
            speeds[k].push(speed);
            rtts[k].extend(rtt);
        }
    }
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
    }
    Ok(serde_json::Value::Object(fig))
}
