//! `coaxsim bench --jitter`: every case is measured from a client process against a real daemon
//! (or the plain timer loop) and reports a 50 Hz stream's tails. Not a timing test: it checks
//! that each case ran and measured a 50 Hz stream, not how steady the stream was.

mod support;

#[test]
fn the_jitter_matrix_measures_every_case_of_a_50_hz_stream() {
    let out = support::coaxsim_ok([
        "bench",
        "--jitter",
        "--runs",
        "1",
        "--seconds",
        "1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON line");
    let cases = v["client_jitter"].as_object().expect("client_jitter");
    let mut names: Vec<&str> = cases.keys().map(String::as_str).collect();
    names.sort_unstable();
    let mut want = Vec::new();
    for t in ["tcp", "udp"] {
        for who in ["1", "250", "floor"] {
            for load in ["idle", "busy"] {
                want.push(format!("{t}_{who}_{load}"));
            }
        }
    }
    want.sort_unstable();
    assert_eq!(names, want);
    for (name, c) in cases {
        let run = &c["runs"][0];
        let n = run["samples"].as_u64().expect("samples");
        // 1 s of a 50 Hz stream is 50 intervals; 10 Hz (the default rate) would give 10.
        assert!((44..=56).contains(&n), "{name}: {n} samples");
        let (p50, p99, p999) = (
            c["p50_ms"].as_f64().unwrap(),
            c["p99_ms"].as_f64().unwrap(),
            c["p999_ms"].as_f64().unwrap(),
        );
        assert!(p50 <= p99 && p99 <= p999, "{name}: {p50} {p99} {p999}");
        // A stream at any rate but 50 Hz would be off by ≥ 10 ms at the median.
        assert!(p50 < 5.0, "{name}: p50 {p50} ms");
    }
}
