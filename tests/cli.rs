//! The `coaxsim` binary's commands, run as a user would.

mod common;
mod support;

use std::process::Command;

fn coaxsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coaxsim"))
}

/// Runs `cmd`, asserts that it succeeds (showing its stderr if not), and returns its stdout.
fn success(cmd: &mut Command) -> Vec<u8> {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Asserts that an error names the UDP endpoint on loopback `port` and says it is in use.
fn assert_names_busy_port(err: &str, port: u16) {
    assert!(
        err.contains(&format!("udpin:127.0.0.1:{port}")) && err.to_lowercase().contains("in use"),
        "{err}"
    );
}

/// Runs `cmd`, asserts that it fails, and returns its stderr.
fn failure(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(!out.status.success(), "expected a failure");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn params_prints_the_embedded_file() {
    let out = success(coaxsim().arg("params"));
    assert_eq!(
        String::from_utf8(out).unwrap(),
        coaxsim::model::params::DEFAULT_TOML
    );
}

#[test]
fn a_bad_params_file_is_refused_with_key_and_reason() {
    let dir = support::tmp("cli-params");
    let path = dir.join("bad.toml");
    let text =
        coaxsim::model::params::DEFAULT_TOML.replace("thrust_arm = 0.14", "thrust_arm = 7.0");
    std::fs::write(&path, text).unwrap();
    let err = failure(coaxsim().arg("--params").arg(&path).arg("params"));
    assert!(
        err.contains("vehicle.thrust_arm") && err.contains("out of range"),
        "{err}"
    );
    assert!(
        failure(coaxsim().args(["--params", "/nonexistent/x.toml", "params"])).contains("x.toml")
    );
}

#[test]
fn run_refuses_a_malformed_mission_file_with_its_line() {
    let dir = support::tmp("cli-mission");
    let f = dir.join("bad.waypoints");
    std::fs::write(
        &f,
        "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-35.36\t149.16\t584\t1\n1\t0\t3\t16\t0\t0\t0\n",
    )
    .unwrap();
    let err = failure(
        coaxsim()
            .args([
                "run",
                "--no-default-endpoints",
                "--endpoint",
                "udpin:127.0.0.1:0",
                "--mission",
            ])
            .arg(&f),
    );
    assert!(
        err.contains("bad.waypoints:3") && err.contains("12 fields"),
        "{err}"
    );
}

#[test]
fn run_reports_a_port_in_use_and_exits() {
    let busy = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = busy.local_addr().unwrap().port();
    let err = failure(coaxsim().args([
        "run",
        "--no-default-endpoints",
        "--endpoint",
        &format!("udpin:127.0.0.1:{port}"),
    ]));
    assert_names_busy_port(&err, port);
}

#[test]
fn a_second_vehicle_group_binds_every_port_plus_ten() {
    // 251 vehicles need a second endpoint group on port + 10: with that port taken, the daemon
    // names it and exits.
    let busy = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = busy.local_addr().unwrap().port();
    let err = failure(coaxsim().args([
        "run",
        "--vehicles",
        "251",
        "--no-default-endpoints",
        "--endpoint",
        &format!("udpin:127.0.0.1:{}", port - 10),
    ]));
    assert_names_busy_port(&err, port);
    let err = failure(coaxsim().args(["run", "--vehicles", "5001"]));
    assert!(err.contains("5001") && err.contains("1..=5000"), "{err}");
}

#[test]
fn run_preloads_the_shipped_missions_and_stops_cleanly_on_sigterm() {
    use mavlink::dialects::ardupilotmega::*;
    use mavlink::MavConnection;
    for file in ["square.plan", "square.waypoints"] {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scripts/missions")
            .join(file);
        let child = coaxsim()
            .args([
                "run",
                "--no-default-endpoints",
                "--endpoint",
                &format!("tcpin:127.0.0.1:{port}"),
                "--mission",
            ])
            .arg(&path)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut conn = None;
        for _ in 0..100 {
            if let Ok(c) = mavlink::connect::<MavMessage>(&format!("tcpout:127.0.0.1:{port}")) {
                conn = Some(c);
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        let conn = conn.expect("daemon listening");
        let h = mavlink::MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
        conn.send(
            &h,
            &MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
                target_system: 1,
                target_component: 1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            }),
        )
        .unwrap();
        let mut count = None;
        for _ in 0..500 {
            if let Ok((_, MavMessage::MISSION_COUNT(c))) = conn.recv() {
                count = Some(c.count);
                break;
            }
        }
        assert_eq!(count, Some(6), "{file}: home + takeoff + 3 waypoints + RTL");
        let pid = child.id().to_string();
        std::process::Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "SIGTERM exits 0: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("realtime_factor"));
    }
}

#[test]
fn run_sitl_mode_answers_servo_packets_on_its_port() {
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let child = coaxsim()
        .args([
            "run",
            "--sitl",
            "ardupilot",
            "--sitl-port",
            &port.to_string(),
            "--no-default-endpoints",
        ])
        .args(["--endpoint", "tcpin:127.0.0.1:0", "--speedup", "fast"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let sock = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(std::time::Duration::from_millis(200)))
        .unwrap();
    let mut pkt = vec![0x1a, 0x48, 0xe8, 0x03, 0, 0, 0, 0];
    pkt.extend([0xe8u8, 0x03].repeat(16));
    let mut reply = None;
    for _ in 0..50 {
        sock.send_to(&pkt, ("127.0.0.1", port)).unwrap();
        let mut buf = [0u8; 2048];
        if let Ok(n) = sock.recv(&mut buf) {
            reply = Some(String::from_utf8_lossy(&buf[..n]).to_string());
            break;
        }
    }
    let reply = reply.expect("a reply from the SITL physics port");
    assert!(
        reply.starts_with("\n{\"timestamp\":") && reply.contains("\"no_time_sync\":1"),
        "{reply}"
    );
    std::process::Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("\"sitl\":{\"packets\":"));
}

fn start_recording(port: u16, tlog: &std::path::Path) -> std::process::Child {
    coaxsim()
        .args([
            "run",
            "--no-default-endpoints",
            "--endpoint",
            &format!("tcpin:127.0.0.1:{port}"),
            "--record",
        ])
        .arg(tlog)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

fn connect(port: u16) -> mavlink::Connection<mavlink::dialects::ardupilotmega::MavMessage> {
    for _ in 0..100 {
        if let Ok(c) = mavlink::connect(&format!("tcpout:127.0.0.1:{port}")) {
            return c;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    panic!("daemon not listening on {port}");
}

#[test]
fn tlog_record_survives_sigterm_and_sigkill() {
    use coaxsim::link::wire::codec::decode_frame;
    use coaxsim::record::tlog::read;
    use mavlink::dialects::ardupilotmega::*;
    use mavlink::MavConnection;
    let dir = support::tmp("tlog");
    for signal in ["-TERM", "-KILL"] {
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap()
            .port();
        let path = dir.join(format!("rec{signal}.tlog"));
        let mut child = start_recording(port, &path);
        let conn = connect(port);
        let h = mavlink::MavHeader {
            system_id: 255,
            component_id: 190,
            sequence: 0,
        };
        conn.send(
            &h,
            &common::command_long(
                1,
                MavCmd::MAV_CMD_DO_SET_MODE,
                [5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            ),
        )
        .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        std::process::Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        let _ = child.wait();
        let records = read(&std::fs::read(&path).unwrap());
        assert!(records.len() > 20, "{signal}: {} records", records.len());
        let msgs: Vec<MavMessage> = records
            .iter()
            .filter_map(|(_, f)| decode_frame(f).map(|(_, m)| m))
            .collect();
        assert_eq!(msgs.len(), records.len(), "{signal}: every record decodes");
        assert!(
            records.windows(2).all(|w| w[0].0 <= w[1].0),
            "timestamps in order"
        );
        assert!(
            msgs.iter()
                .any(|m| matches!(m, MavMessage::COMMAND_LONG(_))),
            "{signal}: received frame recorded"
        );
        if signal == "-TERM" {
            // SIGTERM loses nothing: the ACK and the last heartbeats are there.
            assert!(msgs.iter().any(|m| matches!(m, MavMessage::COMMAND_ACK(_))));
        }
    }
}

#[test]
fn replay_csv_survives_sigkill_with_whole_rows() {
    let dir = support::tmp("replay-kill");
    let scen = dir.join("long.toml");
    std::fs::write(
        &scen,
        "name = \"long\"\nmodel = \"6dof\"\ncontroller = true\nend_time = 36000.0\nrate_hz = 1000\n\
         [[event]]\nat = 0.0\nsetpoint = [2.0, 1.0, -3.0]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let mut child = coaxsim()
        .args([
            "replay",
            scen.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "still running");
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let text = std::fs::read_to_string(out.join("telemetry.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cols = lines[0].split(',').count();
    assert_eq!(cols, 23);
    assert!(
        lines.len() > 1000,
        "rows written during the run: {}",
        lines.len()
    );
    // A SIGKILL in the middle of a write may cut the last line short; every other row is whole.
    let whole = if text.ends_with('\n') {
        lines.len()
    } else {
        lines.len() - 1
    };
    for l in &lines[1..whole] {
        assert_eq!(l.split(',').count(), cols, "whole row: {l}");
    }
}

#[test]
fn replay_onto_a_full_disk_names_the_file_and_fails() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let dir = support::tmp("cli-full");
    // The CSV's name leads to a device on which every write fails with ENOSPC.
    std::os::unix::fs::symlink("/dev/full", dir.join("telemetry.csv")).unwrap();
    let err = failure(coaxsim().args([
        "replay",
        support::shipped("thesis_fig4_1.toml").to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]));
    let csv = dir.join("telemetry.csv");
    assert_eq!(
        err.trim_end(),
        format!(
            "error: writing {}: No space left on device (os error 28)",
            csv.display()
        )
    );
    assert!(
        !dir.join("summary.json").exists(),
        "no summary of a lost run"
    );
}

#[test]
fn bench_fleet_measures_every_group_from_live_clients() {
    // 260 vehicles: two endpoint groups, each read by its own client; the figures come from
    // what those clients received (a debug build need not hold real time, so only the
    // measurement is checked).
    let out = success(coaxsim().args(["bench", "--fleet", "260", "--seconds", "2", "--json"]));
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(v["vehicles"], 260);
    assert!(v["holds_real_time"].is_boolean());
    let rate = v["client_attitude_per_s_per_vehicle"].as_f64().unwrap();
    assert!(rate > 10.0 && rate < 55.0, "ATTITUDE per vehicle {rate}/s");
    assert!(v["client_msgs_per_s"].as_f64().unwrap() > 260.0 * rate);
    assert!(v["command_samples"].as_u64().unwrap() > 5, "{v}");
    // Replies have their own queue per link: the fleet's telemetry cannot push an ACK out
    // (one may be late on a slow machine; the client sends again after 1 s).
    assert!(v["command_acks_lost"].as_u64().unwrap() <= 1, "{v}");
}

/// Runs `coaxsim ARGS` with `RUST_BACKTRACE=1` (as on many Rust developers' machines) and
/// asserts a user error: exit code 2, exactly one line on stderr starting `error: `, and no
/// backtrace. Returns that line.
fn one_line_error(args: &[&str]) -> String {
    let out = coaxsim()
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: one line, got:\n{err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(!err.to_lowercase().contains("backtrace"), "{args:?}: {err}");
    err
}

#[test]
fn user_errors_are_one_line_without_a_backtrace() {
    let e = one_line_error(&["run", "--speedup", "0"]);
    assert!(e.contains("--speedup"), "{e}");
    let e = one_line_error(&["run", "--sysid", "0"]);
    assert!(e.contains("--sysid"), "{e}");
    // Errors clap finds are one line too, with the values that would do.
    let e = one_line_error(&["run", "--autopilot", "px4"]);
    assert!(
        e.contains("--autopilot") && e.contains("ardupilot, generic"),
        "{e}"
    );
    let e = one_line_error(&["run", "--vehicles", "0"]);
    assert!(e.contains("--vehicles") && e.contains("1..=5000"), "{e}");
    let e = one_line_error(&["bench", "--jitter", "--case", "tcp_7_idle"]);
    assert!(
        e.contains("--case tcp_7_idle") && e.contains("tcp_1_idle"),
        "{e}"
    );
    let e = one_line_error(&["bench", "--case", "tcp_1_idle"]);
    assert!(e.contains("--jitter"), "{e}");
    let e = one_line_error(&["replay"]);
    assert!(e.contains("<FILE>"), "{e}");
    let e = one_line_error(&["run", "--endpoint", "tcp:nowhere"]);
    assert!(e.contains("tcp:nowhere"), "{e}");
    // A flag that only SITL pairing reads is refused without it, not ignored.
    let e = one_line_error(&["run", "--dt", "0.002"]);
    assert!(e.contains("--dt") && e.contains("--sitl"), "{e}");
    let dir = support::tmp("cli-neg");
    let neg = dir.join("neg.toml");
    std::fs::write(
        &neg,
        coaxsim::model::params::DEFAULT_TOML.replace("mass = 0.9", "mass = -1"),
    )
    .unwrap();
    let e = one_line_error(&["--params", neg.to_str().unwrap(), "params"]);
    for part in ["neg.toml", "vehicle.mass", "-1", "[0.1, 20]", "kg"] {
        assert!(e.contains(part), "{part} in {e}");
    }
    let syntax = dir.join("syntax.toml");
    std::fs::write(&syntax, "[vehicle]\nmass = \"heavy\"\n").unwrap();
    let e = one_line_error(&["--params", syntax.to_str().unwrap(), "params"]);
    assert!(e.contains("syntax.toml") && e.contains("line 2"), "{e}");
}

#[test]
fn a_bad_signing_key_is_refused_before_any_endpoint_opens() {
    let probe = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let port = probe.local_addr().unwrap().port();
    drop(probe);
    let endpoint = format!("udpin:127.0.0.1:{port}");
    let e = one_line_error(&[
        "run",
        "--no-default-endpoints",
        "--endpoint",
        &endpoint,
        "--signing-key",
        "abc",
    ]);
    assert!(e.contains("--signing-key"), "{e}");
    // Nothing was bound or logged as listening: the error is the only line (checked above).
}

#[test]
fn a_closed_stdout_pipe_ends_quietly() {
    for args in [vec!["params"], vec!["gains"]] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = coaxsim()
            .args(&args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
    }
    // replay into `head -2`: its first lines are read, then the pipe closes.
    let dir = support::tmp("pipe");
    let scen = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/scenarios/thesis_fig4_1.toml"
    );
    let mut child = coaxsim()
        .args(["replay", scen, "--out", dir.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 16];
    use std::io::Read;
    child.stdout.take().unwrap().read_exact(&mut first).unwrap(); // then dropped: closed
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn replay_reads_its_params_flag() {
    let scen = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scripts/scenarios/thesis_fig4_1.toml"
    );
    let dir = support::tmp("replay-params");
    let e = one_line_error(&["--params", "/nonexistent/missing.toml", "replay", scen]);
    assert!(e.contains("missing.toml"), "{e}");
    // A heavier inertia (not overridden by the scenario) changes the flight.
    let heavy = dir.join("heavy.toml");
    std::fs::write(
        &heavy,
        coaxsim::model::params::DEFAULT_TOML.replace("inertia_yy = 0.00856", "inertia_yy = 0.02"),
    )
    .unwrap();
    assert_ne!(
        std::fs::read_to_string(&heavy).unwrap(),
        coaxsim::model::params::DEFAULT_TOML,
        "the test must change the inertia"
    );
    let tilt = |params: Option<&std::path::Path>| {
        let mut c = coaxsim();
        if let Some(p) = params {
            c.arg("--params").arg(p);
        }
        let out = success(c.args(["replay", scen, "--json", "--out", dir.to_str().unwrap()]));
        let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
        v["metrics"]["max_tilt_deg"].as_f64().unwrap()
    };
    let (plain, with_params) = (tilt(None), tilt(Some(&heavy)));
    assert!(
        (plain - with_params).abs() > 0.1,
        "{plain} vs {with_params}"
    );
    // bench does not use a parameter file, and says so rather than ignoring it.
    let e = one_line_error(&["--params", heavy.to_str().unwrap(), "bench"]);
    assert!(e.contains("--params"), "{e}");
}

#[test]
fn udpout_to_a_host_name_sends_telemetry_there() {
    let gcs = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    gcs.set_read_timeout(Some(std::time::Duration::from_secs(5)))
        .unwrap();
    let port = gcs.local_addr().unwrap().port();
    let mut child = coaxsim()
        .args(["run", "--no-default-endpoints", "--endpoint"])
        .arg(format!("udpout:localhost:{port}"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut buf = [0u8; 512];
    let got = gcs.recv(&mut buf);
    child.kill().unwrap();
    child.wait().unwrap();
    let n = got.expect("telemetry from udpout:localhost");
    assert!(
        n > 8 && (buf[0] == 0xFD || buf[0] == 0xFE),
        "a MAVLink frame"
    );
    let e = one_line_error(&["run", "--endpoint", "udpout:no-such-host.invalid:1"]);
    assert!(e.contains("udpout:no-such-host.invalid:1"), "{e}");
}

#[test]
fn a_web_port_in_use_fails_at_start_naming_it() {
    let held = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let at = held.local_addr().unwrap().to_string();
    let e = one_line_error(&[
        "run",
        "--no-default-endpoints",
        "--endpoint",
        "tcpin:127.0.0.1:0",
        "--web",
        &at,
    ]);
    assert!(e.contains("web view") && e.contains(&at), "{e}");
    let e = one_line_error(&["run", "--web", "localhost"]);
    assert!(e.contains("--web"), "{e}");
    // Commands from the page are not signed: with signing, only on loopback.
    let e = one_line_error(&[
        "run",
        "--no-default-endpoints",
        "--endpoint",
        "tcpin:127.0.0.1:0",
        "--signing-passphrase",
        "x",
        "--web",
        "0.0.0.0:0",
        "--web-control",
    ]);
    assert!(e.contains("--web-control") && e.contains("loopback"), "{e}");
    let e = one_line_error(&["run", "--web-control"]);
    assert!(e.contains("--web"), "{e}");
    let e = one_line_error(&["view", "/nonexistent-coaxsim-dir"]);
    assert!(e.contains("/nonexistent-coaxsim-dir"), "{e}");
}
