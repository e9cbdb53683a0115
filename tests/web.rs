//! The view in the browser, from outside: the page and its WebSocket over real loopback sockets,
//! a stalled client against the physics' real-time factor, many clients at 30 Hz, bad input.

mod common;
mod support;

use std::thread;
use std::time::Duration;

use common::web::{command, frames, get, ws, Served, Ws};
use tungstenite::Message;

#[test]
fn the_page_and_its_state_stream_at_the_rate_asked() {
    let d = Served::start(1);
    let (code, page) = get(d.web, "/");
    assert_eq!(code, 200);
    assert!(page.contains("<canvas id=\"scene\">"), "the page");
    let (code, cfg) = get(d.web, "/config.json");
    assert_eq!(code, 200);
    assert!(cfg.contains("\"mode\":\"live\""), "{cfg}");
    let mut w = ws(d.web);
    w.send(Message::Text(r#"{"rate_hz": 10}"#.into())).unwrap();
    let _ = frames(&mut w, 0.3); // the change of rate takes effect
    let (n, last) = frames(&mut w, 2.0);
    assert!((15..=25).contains(&n), "{n} frames in 2 s at 10 Hz");
    let v = &last["vehicles"][0];
    assert_eq!(v["id"], 1);
    assert_eq!(v["mode"], "STABILIZE");
    assert_eq!(v["landed"], true);
    assert!(v["t"].as_f64().unwrap() > 0.5, "{v}");
    // A malformed message is ignored (logged); the stream goes on.
    w.send(Message::Text("{not json".into())).unwrap();
    w.send(Message::Text(r#"{"rate_hz": "fast"}"#.into()))
        .unwrap();
    let (n, _) = frames(&mut w, 1.0);
    assert!(n >= 7, "still streaming after bad input: {n}");
    let r = d.stop();
    assert_eq!(r.overruns, 0);
}

#[test]
fn a_stalled_client_costs_the_physics_nothing_and_twenty_pages_get_30_hz() {
    let d = Served::start(4);
    // A client that asks for 60 Hz and never reads again.
    let mut stalled = ws(d.web);
    stalled
        .send(Message::Text(r#"{"rate_hz": 60}"#.into()))
        .unwrap();
    let mut pages: Vec<Ws> = (0..20).map(|_| ws(d.web)).collect();
    for p in pages.iter_mut() {
        p.send(Message::Text(r#"{"rate_hz": 30}"#.into())).unwrap();
    }
    thread::sleep(Duration::from_millis(500));
    // Each page read in its own thread for 4 s.
    let counts: Vec<(usize, serde_json::Value)> = thread::scope(|s| {
        let hs: Vec<_> = pages
            .iter_mut()
            .map(|p| s.spawn(move || frames(p, 4.0)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let r = d.stop();
    let least = counts.iter().map(|c| c.0).min().unwrap();
    eprintln!(
        "20 pages: at least {least} frames in 4 s each; daemon RTF {:.4}, {} overruns",
        r.realtime_factor, r.overruns
    );
    assert!(
        least >= 100,
        "30 Hz for 4 s is 120 frames; the slowest page got {least}"
    );
    assert_eq!(counts[0].1["vehicles"].as_array().unwrap().len(), 4);
    assert_eq!(r.overruns, 0);
    // The physics' own real-time factor (over its last 1-s window), as the pages saw it.
    let rtf = counts[0].1["vehicles"][0]["rtf"].as_f64().unwrap();
    assert!(
        (0.99..=1.01).contains(&rtf),
        "physics at {rtf} of real time"
    );
    assert!(r.realtime_factor > 0.97, "RTF {}", r.realtime_factor);
    drop(stalled);
}

#[test]
fn a_recorded_replay_is_served_as_columns() {
    let dir = support::tmp("web-replay");
    let csv = "t,north,east,down,vn,ve,vd,roll,pitch,yaw,p,q,r,thrust,gimbal_roll,gimbal_pitch,\
rpm_upper,rpm_lower,mode,landed,batt_voltage,batt_current,batt_remaining\n\
0,0,0,0,0,0,0,0,0,0,0,0,0,9,0,0,3000,3000,feedback,1,12,0,100\n\
0.5,0,0,-1.5,0,0,0,0,0,0,0,0,0,9,0,0,3000,3000,feedback,0,12,0,99\n";
    std::fs::write(dir.join("telemetry.csv"), csv).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&coaxsim::web::replay::load(&dir).unwrap()).unwrap();
    let v = &json["vehicles"][0];
    assert_eq!(v["id"], 1);
    assert_eq!(v["down"][1], -1.5);
    assert_eq!(v["mode"][0], "feedback");
    std::fs::write(dir.join("telemetry.csv"), "t,north\n0,0\n").unwrap();
    let e = coaxsim::web::replay::load(&dir).unwrap_err().to_string();
    assert!(e.contains("telemetry.csv line 1"), "{e}");
}

#[test]
fn with_web_control_the_page_commands_and_without_it_is_read_only() {
    let d = Served::start_with(2, true);
    let (_, cfg) = get(d.web, "/config.json");
    assert!(cfg.contains("\"control\":true"), "{cfg}");
    let mut w = ws(d.web);
    assert_eq!(
        command(&mut w, r#"{"command":"mode","id":2,"mode":"guided"}"#),
        "ACCEPTED"
    );
    assert_eq!(command(&mut w, r#"{"command":"arm","id":2}"#), "ACCEPTED");
    assert_eq!(
        command(&mut w, r#"{"command":"takeoff","id":2,"alt":3}"#),
        "ACCEPTED"
    );
    assert_eq!(
        command(&mut w, r#"{"command":"takeoff","id":2,"alt":1e9}"#),
        "DENIED"
    );
    assert_eq!(
        command(&mut w, r#"{"command":"mode","id":2,"mode":"FLY"}"#),
        "DENIED"
    );
    assert_eq!(
        command(&mut w, r#"{"command":"arm","id":9}"#),
        "NO_SUCH_VEHICLE"
    );
    thread::sleep(Duration::from_secs(2));
    let (_, last) = frames(&mut w, 0.5);
    let (one, two) = (&last["vehicles"][0], &last["vehicles"][1]);
    assert_eq!(
        (two["id"].as_u64(), two["armed"].as_bool()),
        (Some(2), Some(true))
    );
    assert_eq!(two["mode"], "GUIDED");
    assert!(-two["pos"][2].as_f64().unwrap() > 0.3, "climbing: {two}");
    assert_eq!(one["armed"], false, "the other vehicle is untouched");
    d.stop();

    let d = Served::start(1);
    let mut w = ws(d.web);
    assert_eq!(command(&mut w, r#"{"command":"arm","id":1}"#), "READ_ONLY");
    let (_, last) = frames(&mut w, 0.5);
    assert_eq!(last["vehicles"][0]["armed"], false);
    d.stop();
}
