//! `coaxsim bench`: measured figures in one place (release build): ns per RK4 step, replay
//! real-time factor, MAVLink encode/decode throughput, and a live daemon on loopback (achieved
//! real-time factor, telemetry-tick lateness, ATTITUDE jitter at 50 Hz, COMMAND_LONG→ACK latency).

use std::hint::black_box;
use std::time::{Duration, Instant};

use anyhow::Result;
use coaxsim::daemon::{self, quantile, DaemonConfig};
use coaxsim::link::codec::{encode, Decoder};
use coaxsim::link::endpoint::{bind, Endpoint};
use coaxsim::link::modes::{AutopilotKind, Identity};
use coaxsim::model::{
    AirframeInput, Disturbance, Params, PlanarDisturbance, PlanarModel, RigidModel, RigidState,
};
use coaxsim::scenario::bench::SCENARIO_60S;
use coaxsim::scenario::{run, Scenario};
use coaxsim::sim::stepper::Pacing;
use mavlink::dialects::ardupilotmega::*;
use mavlink::{MavConnection, MavHeader};
use serde_json::json;

/// Options of `coaxsim bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Seconds to run the live daemon part.
    #[arg(long, default_value_t = 10.0)]
    pub seconds: f64,
    /// Print one JSON line only.
    #[arg(long)]
    pub json: bool,
    /// Skip the fleet search (max real-time vehicles) and the memory figures.
    #[arg(long)]
    pub skip_fleet: bool,
    /// Only run a live daemon of N vehicles (ATTITUDE at 50 Hz each, a client per endpoint
    /// group) for `--seconds` and print its figures and whether it holds real time.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub fleet: Option<u16>,
}

/// Median and best ns per call of `f` over 7 rounds of `n` calls (a round disturbed by the host
/// does not set the median; the best is what the machine does undisturbed).
fn median_ns(n: u32, mut f: impl FnMut()) -> (f64, f64) {
    let mut rounds: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_nanos() as f64 / f64::from(n)
        })
        .collect();
    rounds.sort_by(f64::total_cmp);
    (rounds[3], rounds[0])
}

/// Median and best ns per RK4 step of the planar and the 6-DOF model (inputs opaque to the
/// optimiser). Each restarts every simulated second, so that every step is an ordinary flight
/// step (left alone, the vehicles tumble).
fn step_ns() -> ((f64, f64), (f64, f64)) {
    let p = Params::default();
    let planar = PlanarModel::new(&p);
    let n = 400_000;
    let x0 = [0.1, 0.2, 5.0, 0.1, 0.02, 0.01];
    let mut x = x0;
    let mut k = 0u32;
    let planar_ns = median_ns(n, || {
        k += 1;
        if k % 1000 == 0 {
            x = x0;
        }
        x = planar.step(
            black_box(&x),
            black_box([8.829, 0.0]),
            &PlanarDisturbance::default(),
            1e-3,
        );
    });
    black_box(x);
    let rigid = RigidModel {
        ground: false,
        ..RigidModel::new(&p)
    };
    let s0 = RigidState {
        p_n: nalgebra::Vector3::new(0.0, 0.0, -5.0),
        ..Default::default()
    };
    let mut s = s0;
    let u = AirframeInput {
        thrust_n: 8.829,
        gimbal_roll: 1e-3,
        gimbal_pitch: -1e-3,
        rotor_torque_nm: 1e-4,
    };
    let six_ns = median_ns(n, || {
        k += 1;
        if k % 1000 == 0 {
            s = s0;
        }
        s = rigid.step(black_box(&s), black_box(&u), &Disturbance::default(), 1e-3);
    });
    black_box(s);
    (planar_ns, six_ns)
}

fn replay_rtf() -> f64 {
    let sc = Scenario::parse(SCENARIO_60S, "bench60.toml", None).expect("built-in scenario");
    let t = Instant::now();
    let mut rows = 0usize;
    run(&sc, |_| rows += 1);
    black_box(rows);
    sc.end_time / t.elapsed().as_secs_f64()
}

fn codec_msgs_per_s() -> f64 {
    let msg = MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: 1,
        roll: 0.1,
        pitch: 0.2,
        yaw: 0.3,
        rollspeed: 0.0,
        pitchspeed: 0.0,
        yawspeed: 0.0,
    });
    let n = 500_000;
    let t = Instant::now();
    let mut dec = Decoder::new();
    let mut got = 0;
    for i in 0..n {
        let f = encode(1, 1, i as u8, &msg);
        dec.push(&f);
        while dec.next_frame().is_some() {
            got += 1;
        }
    }
    assert_eq!(got, n);
    n as f64 / t.elapsed().as_secs_f64()
}

fn pct(v: &mut [u32], q: f64) -> f64 {
    quantile(v, q) as f64 / 1000.0
}

/// The client's header.
const CLIENT: MavHeader = MavHeader {
    system_id: 255,
    component_id: 190,
    sequence: 0,
};

/// A COMMAND_LONG to system `sys`, component 1, with its first two parameters.
fn command(sys: u8, command: MavCmd, p1: f32, p2: f32) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: p1,
        param2: p2,
        param3: 0.0,
        param4: 0.0,
        param5: 0.0,
        param6: 0.0,
        param7: 0.0,
        command,
        target_system: sys,
        target_component: 1,
        confirmation: 0,
    })
}

/// Asks systems 1..=`members` on `conn` for ATTITUDE (id 30) at 50 Hz.
fn attitude_at_50hz<C: MavConnection<MavMessage>>(conn: &C, members: usize) -> Result<()> {
    for sys in 1..=members {
        let sys = u8::try_from(sys)?;
        conn.send(
            &CLIENT,
            &command(sys, MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, 30.0, 20_000.0),
        )?;
    }
    Ok(())
}

/// Runs the daemon on loopback for `secs` and measures it from a client.
fn live(secs: f64) -> Result<serde_json::Value> {
    live_fleet(secs, 1).map(|(v, _)| v)
}

/// Runs a daemon with `vehicles` vehicles on loopback for `secs`, a client connected to each
/// endpoint group (250 vehicles each) and draining all telemetry; returns the figures (measured
/// on group 0) and the daemon's report.
fn live_fleet(secs: f64, vehicles: usize) -> Result<(serde_json::Value, daemon::Report)> {
    let (addr_tx, addr_rx) = std::sync::mpsc::channel();
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = std::thread::spawn(move || -> Result<daemon::Report> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()?;
        rt.block_on(async move {
            let mut groups = Vec::new();
            let mut addrs = Vec::new();
            for _ in 0..daemon::groups_needed(vehicles, 1) {
                let tcp = bind(Endpoint::TcpIn("127.0.0.1:0".parse()?)).await?;
                addrs.push(tcp.local_addr()?);
                groups.push(vec![tcp]);
            }
            addr_tx.send(addrs)?;
            let cfg = DaemonConfig {
                params: Params::default(),
                identity: Identity {
                    sysid: 1,
                    compid: 1,
                    autopilot: AutopilotKind::ArduPilot,
                },
                pacing: Pacing::Speedup(1.0),
                mission: None,
                sitl: None,
                vehicles,
                record: None,
                failsafe_s: 0.0,
                signing: None,
            };
            Ok(daemon::run_grouped(cfg, groups, async move {
                let _ = stop_rx.await;
            })
            .await?)
        })
    });
    let addrs = addr_rx.recv_timeout(Duration::from_secs(10))?;
    let per = daemon::group_size(1);
    let conn = mavlink::connect::<MavMessage>(&format!("tcpout:{}", addrs[0]))?;
    attitude_at_50hz(&conn, vehicles.min(per))?;
    // The other groups' telemetry is read too, as ground stations would.
    let draining = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(true));
    let mut drains = Vec::new();
    for (g, addr) in addrs.iter().enumerate().skip(1) {
        let c = mavlink::connect::<MavMessage>(&format!("tcpout:{addr}"))?;
        attitude_at_50hz(&c, per.min(vehicles - g * per))?;
        let on = draining.clone();
        drains.push(std::thread::spawn(move || {
            let (mut got, mut att) = (0u64, 0u64);
            while on.load(std::sync::atomic::Ordering::Relaxed) {
                match c.recv() {
                    Ok((_, MavMessage::ATTITUDE(_))) => att += 1,
                    Ok(_) => {}
                    Err(_) => break,
                }
                got += 1;
            }
            (got, att)
        }));
    }
    let start = Instant::now();
    let warmup = Duration::from_secs(1);
    let mut last_att: Option<Instant> = None;
    let mut jitter_us = Vec::new();
    let mut ack_us = Vec::new();
    let mut sent_at: Option<Instant> = None;
    let mut next_cmd = start + warmup;
    let (mut received, mut attitudes) = (0u64, 0u64);
    while start.elapsed().as_secs_f64() < secs + 1.0 {
        let now = Instant::now();
        if sent_at.is_none() && now >= next_cmd {
            conn.send(
                &CLIENT,
                &command(1, MavCmd::MAV_CMD_REQUEST_MESSAGE, 2.0, 0.0),
            )?;
            sent_at = Some(Instant::now());
            next_cmd = now + Duration::from_millis(100);
        }
        let got = conn.recv();
        received += u64::from(got.is_ok());
        match got {
            Ok((h, MavMessage::ATTITUDE(_))) => {
                attitudes += 1;
                if h.system_id != 1 {
                    continue;
                }
                let t = Instant::now();
                if let Some(prev) = last_att {
                    if t.duration_since(start) > warmup {
                        let dt = t.duration_since(prev).as_secs_f64();
                        jitter_us.push(((dt - 0.020).abs() * 1e6) as u32);
                    }
                }
                last_att = Some(t);
            }
            Ok((_, MavMessage::COMMAND_ACK(a))) if a.command == MavCmd::MAV_CMD_REQUEST_MESSAGE => {
                if let Some(s) = sent_at.take() {
                    ack_us.push(s.elapsed().as_micros() as u32);
                }
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    draining.store(false, std::sync::atomic::Ordering::Relaxed);
    let _ = stop_tx.send(());
    let wall = start.elapsed().as_secs_f64();
    for d in drains {
        let (got, att) = d.join().unwrap_or((0, 0));
        received += got;
        attitudes += att;
    }
    let report = server
        .join()
        .map_err(|_| anyhow::anyhow!("daemon thread panicked"))??;
    let fig = json!({
        "daemon_realtime_factor": report.realtime_factor,
        "daemon_overruns": report.overruns,
        "telemetry_lateness_p50_ms": report.telemetry_lateness_p50_ms,
        "telemetry_lateness_p99_ms": report.telemetry_lateness_p99_ms,
        "attitude_jitter_p50_ms": pct(&mut jitter_us, 0.5),
        "attitude_jitter_p99_ms": pct(&mut jitter_us, 0.99),
        "attitude_samples": jitter_us.len(),
        "command_ack_p50_ms": pct(&mut ack_us, 0.5),
        "command_ack_p99_ms": pct(&mut ack_us, 0.99),
        "command_samples": ack_us.len(),
        "client_msgs_per_s": received as f64 / wall,
        "client_attitude_per_s_per_vehicle": attitudes as f64 / wall / vehicles as f64,
        "lagged_out": report.lagged_out,
    });
    Ok((fig, report))
}

/// Physics-only fleet throughput: ns per vehicle-step for 1000 hovering vehicles stepped as the
/// daemon does (in parallel on all cores).
fn fleet_ns_per_vehicle_step() -> f64 {
    use coaxsim::sim::stepper::Craft;
    use rayon::prelude::*;
    let mut fleet: Vec<Craft> = (0..1000).map(|_| Craft::new(Params::default())).collect();
    for c in fleet.iter_mut() {
        c.vehicle.state.p_n.z = -5.0;
        c.vehicle.landed = false;
        let _ = c.flight.arm(true, false, &c.vehicle);
        let _ = c.flight.set_mode(coaxsim::sim::Mode::Loiter, &c.vehicle);
    }
    let steps = 500;
    let t = Instant::now();
    for _ in 0..steps {
        fleet.par_iter_mut().for_each(Craft::step);
    }
    black_box(&fleet);
    t.elapsed().as_nanos() as f64 / (steps * fleet.len()) as f64
}

/// Whether a live fleet's figures hold real time with its telemetry: 1 kHz physics with no
/// overrun and a real-time factor above 0.97; every vehicle's telemetry (ATTITUDE at 50 Hz, the
/// rest at default rates) delivered to a client on each endpoint group without a frame skipped,
/// at least 95 % of 50 ATTITUDE/s per vehicle arriving, emission lateness p99 < 5 ms.
fn holds(fig: &serde_json::Value, r: &daemon::Report) -> bool {
    let rate = fig["client_attitude_per_s_per_vehicle"]
        .as_f64()
        .unwrap_or(0.0);
    r.overruns == 0
        && r.realtime_factor > 0.97
        && r.lagged_out == 0
        && rate >= 0.95 * 50.0
        && r.telemetry_lateness_p99_ms < 5.0
}

/// The figures of a 3 s live fleet of `n` if it [`holds`] real time.
fn holds_real_time(n: usize) -> Result<Option<serde_json::Value>> {
    let (fig, r) = live_fleet(3.0, n)?;
    Ok(holds(&fig, &r).then_some(fig))
}

/// The largest fleet (≤ 1000) that holds real time, and its figures.
fn max_realtime_vehicles() -> Result<(usize, serde_json::Value)> {
    let mut lo = (1, serde_json::Value::Null);
    let mut hi = coaxsim::model::swarm::MAX_VEHICLES;
    if let Some(fig) = holds_real_time(hi)? {
        return Ok((hi, fig));
    }
    while hi - lo.0 > (lo.0 / 10).max(1) {
        let mid = (lo.0 + hi) / 2;
        match holds_real_time(mid)? {
            Some(fig) => lo = (mid, fig),
            None => hi = mid,
        }
    }
    Ok(lo)
}

/// Resident memory of a `coaxsim run --vehicles n` process after 2 s, MB (Linux /proc).
fn rss_mb(n: usize) -> Result<Option<f64>> {
    let exe = std::env::current_exe()?;
    let mut child = std::process::Command::new(exe)
        .args([
            "run",
            "--no-default-endpoints",
            "--endpoint",
            "udpin:127.0.0.1:0",
            "--vehicles",
            &n.to_string(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    std::thread::sleep(Duration::from_secs(2));
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id())).ok();
    let _ = std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let _ = child.wait();
    Ok(status.and_then(|s| {
        s.lines()
            .find(|l| l.starts_with("VmRSS:"))
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|kb| kb.parse::<f64>().ok())
            .map(|kb| kb / 1024.0)
    }))
}

/// Runs every measurement and prints the figures.
pub fn run_bench(args: &BenchArgs) -> Result<()> {
    if let Some(n) = args.fleet {
        let (mut fig, r) = live_fleet(args.seconds, n.into())?;
        fig["vehicles"] = json!(n);
        fig["holds_real_time"] = json!(holds(&fig, &r));
        return print(&fig, args.json);
    }
    let (planar, six) = step_ns();
    let rtf = replay_rtf();
    let codec = codec_msgs_per_s();
    let mut out = json!({
        "step_ns_planar": planar.0,
        "step_ns_6dof": six.0,
        "step_ns_planar_best": planar.1,
        "step_ns_6dof_best": six.1,
        "replay_realtime_factor": rtf,
        "mavlink_msgs_per_s": codec,
    });
    let live = live(args.seconds)?;
    out.as_object_mut()
        .expect("object")
        .extend(live.as_object().expect("object").clone());
    let per = fleet_ns_per_vehicle_step();
    out["fleet_ns_per_vehicle_step"] = json!(per);
    out["physics_vehicles_at_1khz"] = json!((1e6 / per).floor());
    if !args.skip_fleet {
        let (n, fig) = max_realtime_vehicles()?;
        out["max_realtime_vehicles"] = json!(n);
        out["max_fleet_client_msgs_per_s"] = fig["client_msgs_per_s"].clone();
        out["max_fleet_telemetry_lateness_p99_ms"] = fig["telemetry_lateness_p99_ms"].clone();
        out["rss_mb_one_vehicle"] = json!(rss_mb(1)?);
        out["rss_mb_n_vehicles"] = json!(rss_mb(n)?);
        out["rss_n_vehicles"] = json!(n);
    }
    print(&out, args.json)
}

fn print(out: &serde_json::Value, one_line: bool) -> Result<()> {
    if one_line {
        println!("{out}");
    } else {
        println!("{}", serde_json::to_string_pretty(out)?);
    }
    Ok(())
}
