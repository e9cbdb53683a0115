//! `coaxsim fit` as a user runs it: test-stand recordings made by the simulator give back the
//! model they came from, the parameter file it writes flies, bad recordings are refused with
//! the line at fault, and no CSV text makes it panic.

mod support;

use std::path::Path;

use coaxsim::fit::synth::thrust_stand;
use coaxsim::fit::thrust::fit;
use coaxsim::fit::{Table, ThrustData};
use coaxsim::model::thrust::ThrustModel;
use coaxsim::model::Params;
use proptest::prelude::*;
use support::{coaxsim_ok, tmp};

fn data(text: &str) -> ThrustData {
    ThrustData::from_table(&Table::parse(text).unwrap()).unwrap()
}

#[test]
fn a_noisy_sweep_gives_back_c_and_d_within_their_intervals() {
    let p = Params::default();
    let d = data(&thrust_stand(&p, (500.0, 4500.0), 41, (0.05, 0.0005), 1));
    let f = fit(&d, &p, false).unwrap();
    assert!(f.correction.covers(0.35), "C {:?}", f.correction);
    assert!(f.linear_term.covers(-2e-4), "D {:?}", f.linear_term);
    assert!(f.torque.unwrap().0.covers(p.rotor.drag_torque_coeff));
    // The regression through the origin against the same fit of the noiseless thrust.
    let m = ThrustModel::new(&p);
    let (num, den) = d.rpm.iter().fold((0.0, 0.0), |(a, b), w| {
        (a + m.thrust(*w, *w) * w * w, b + w * w * w * w)
    });
    let clean = num / den;
    assert!(
        (f.regression.value / clean - 1.0).abs() < 0.01,
        "regression {} vs {clean}",
        f.regression.value
    );
    // The intervals mean what they say: over 200 seeds C's covers the truth about 95 % of the
    // time (binomial: 95 % ± 3 σ is 180 to 200).
    let covered = (0..200)
        .filter(|s| {
            let d = data(&thrust_stand(&p, (500.0, 4500.0), 41, (0.05, 0.0), 100 + s));
            fit(&d, &p, false).unwrap().correction.covers(0.35)
        })
        .count();
    assert!(
        (180..200).contains(&covered),
        "C's interval covered the truth {covered}/200 times"
    );
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_string()
}

fn json(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn eq_3_22_gives_1e_6_to_the_printed_digits() {
    let dir = tmp("fit-eq322");
    let mut csv = String::from("# eq 3.22's curve\nt,rpm,thrust\n");
    for i in 0..=45 {
        let w = 100.0 * f64::from(i);
        csv.push_str(&format!("{},{w},{}\n", f64::from(i), 1e-6 * w * w));
    }
    let file = write(&dir, "eq322.csv", &csv);
    let v = json(&coaxsim_ok(["fit", "thrust", &file, "--json"]));
    for key in [
        "thrust_quadratic_n_per_rpm2",
        "correction",
        "thrust_linear_n_per_rpm",
        "residual_mean_n",
        "residual_max_n",
        "r2",
    ] {
        assert!(v[key].is_f64(), "{key} in {v}");
    }
    let a = v["eq3_22"]["quadratic"]["value"].as_f64().unwrap();
    assert_eq!(format!("{a:.3e}"), "1.000e-6");
    let table = String::from_utf8(coaxsim_ok(["fit", "thrust", &file]).stdout).unwrap();
    assert!(table.contains("1.00000e-6"), "{table}");
}

#[test]
fn the_json_top_level_is_the_model_that_flies() {
    // The shipped stand recording: truth C = 0.35, D = -2e-4 N/rpm on the embedded rotors,
    // thrust with 0.05 N of noise.
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts/fit_data/thrust_stand.csv")
        .to_str()
        .unwrap()
        .to_string();
    let v = json(&coaxsim_ok(["fit", "thrust", &file, "--json"]));
    let (q, l) = (
        v["thrust_quadratic_n_per_rpm2"].as_f64().unwrap(),
        v["thrust_linear_n_per_rpm"].as_f64().unwrap(),
    );
    let k = v["pair_coefficient_n_per_rpm2"].as_f64().unwrap();
    assert_eq!(q, v["correction"].as_f64().unwrap() * k);
    let a = v["eq3_22"]["quadratic"]["value"].as_f64().unwrap();
    let truth = |w: f64| 0.35 * k * w * w - 2e-4 * w;
    for w in [1000.0, 2500.0, 4500.0] {
        let top = q * w * w + l * w;
        assert!(
            (top - truth(w)).abs() < 0.02 * truth(w),
            "{w} rpm: {top} vs {}",
            truth(w)
        );
        // Eq 3.22's a is a model of its own: paired with D it misses the thrust by far more.
        let mixed = a * w * w + l * w;
        assert!(
            (mixed - truth(w)).abs() > 0.05 * truth(w),
            "{w} rpm: {mixed}"
        );
    }
}

/// Settling times (north, up) of Fig 4.1 on the 6-DOF vehicle with realistic actuators (where
/// the thrust model sets the rotor speeds) flown with `params`.
fn fig4_1_settling(dir: &Path, params: Option<&str>) -> (f64, f64) {
    let sc = std::fs::read_to_string(support::shipped("thesis_fig4_1_6dof.toml"))
        .unwrap()
        .replace("actuators = \"ideal\"", "actuators = \"realistic\"");
    let file = write(dir, "fig4_1_realistic.toml", &sc);
    let out = dir.join(params.map_or("embedded", |_| "fitted"));
    let mut args = vec![];
    if let Some(p) = params {
        args.extend(["--params".to_string(), p.to_string()]);
    }
    args.extend([
        "replay".into(),
        file,
        "--json".into(),
        "--out".into(),
        out.to_str().unwrap().into(),
    ]);
    let v = json(&coaxsim_ok(&args));
    let m = &v["metrics"];
    (
        m["north"]["settling_time_s"].as_f64().unwrap(),
        m["up"]["settling_time_s"].as_f64().unwrap(),
    )
}

#[test]
fn a_parameter_file_fitted_to_the_embedded_vehicle_flies_fig_4_1_alike() {
    let dir = tmp("fit-flies");
    let p = Params::default();
    let clean = write(
        &dir,
        "clean.csv",
        &thrust_stand(&p, (500.0, 4500.0), 41, (0.0, 0.0), 1),
    );
    let toml = dir.join("fitted.toml");
    coaxsim_ok(["fit", "thrust", &clean, "--out", toml.to_str().unwrap()]);
    let text = std::fs::read_to_string(&toml).unwrap();
    assert!(text.contains("# Fitted by `coaxsim fit thrust"), "{text}");
    let fitted = Params::from_toml(&text).unwrap();
    assert!((fitted.rotor.thrust_correction - 0.35).abs() < 1e-9);
    assert!((fitted.rotor.thrust_linear + 2e-4).abs() < 1e-12);
    let embedded = fig4_1_settling(&dir, None);
    let flown = fig4_1_settling(&dir, Some(toml.to_str().unwrap()));
    assert_eq!(embedded, flown);
    // The check can fail: a stand that measured 20 % less thrust settles differently.
    let mut weak = p.clone();
    weak.rotor.thrust_correction = 0.28;
    weak.rotor.thrust_linear = -5e-4;
    let weak_csv = write(
        &dir,
        "weak.csv",
        &thrust_stand(&weak, (500.0, 4500.0), 41, (0.0, 0.0), 1),
    );
    let weak_toml = dir.join("weak.toml");
    coaxsim_ok([
        "fit",
        "thrust",
        &weak_csv,
        "--out",
        weak_toml.to_str().unwrap(),
    ]);
    let other = fig4_1_settling(&dir, Some(weak_toml.to_str().unwrap()));
    assert_ne!(
        embedded, other,
        "the thrust model does not reach the flight"
    );
}

fn refusal(args: &[&str]) -> String {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coaxsim"))
        .args(args)
        .output()
        .unwrap();
    assert!(!out.status.success(), "{args:?} succeeded");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn bad_recordings_are_refused_naming_the_line_and_column() {
    let dir = tmp("fit-refusals");
    let nan = write(&dir, "nan.csv", "rpm,thrust\n1000,1\n2000,4\nNaN,3\n");
    assert!(refusal(&["fit", "thrust", &nan])
        .contains("line 4, column rpm: NaN is not a finite number"));
    let neg = write(&dir, "neg.csv", "rpm,thrust\n1000,1\n-2000,4\n3000,9\n");
    assert!(refusal(&["fit", "thrust", &neg]).contains("line 3, column rpm: -2000 is negative"));
    let mut uneven = String::from("t,rpm,thrust\n");
    for k in 0..200 {
        let t = if k < 120 {
            k as f64 * 0.01
        } else {
            k as f64 * 0.01 + 0.004
        };
        uneven.push_str(&format!("{t},{},{}\n", 1000 + k, 1.0 + k as f64));
    }
    let uneven = write(&dir, "uneven.csv", &uneven);
    let err = refusal(&["fit", "tf", &uneven, "--orders", "1:0"]);
    assert!(
        err.contains("line 122, column t: not uniformly sampled"),
        "{err}"
    );
    let mut negative = String::from("t,rpm,thrust\n");
    for k in 0..100 {
        negative.push_str(&format!(
            "{k},{},{}\n",
            if k == 40 { -5 } else { 1000 + k },
            k % 7
        ));
    }
    let negative = write(&dir, "negative.csv", &negative);
    let err = refusal(&["fit", "tf", &negative, "--orders", "1:0"]);
    assert!(err.contains("line 42, column rpm: -5 is negative"), "{err}");
    let constant = write(
        &dir,
        "constant.csv",
        &(0..100).fold(String::from("t,rpm,thrust\n"), |s, k| {
            s + &format!("{k},3000,{}\n", k % 7)
        }),
    );
    assert!(refusal(&["fit", "tf", &constant, "--orders", "1:0"]).contains("the input is constant"));
    assert!(refusal(&["fit", "tf", &constant, "--orders", "5:6"]).contains("order '5:6'"));
    let short = write(
        &dir,
        "short.csv",
        "t,rpm,thrust\n0,1,2\n1,2,3\n2,5,1\n3,4,4\n",
    );
    assert!(refusal(&["fit", "tf", &short, "--orders", "2:1"])
        .contains("orders above what the data supports"));
    let three = write(&dir, "three.csv", "rpm,thrust\n1000,1\n2000,4\n3000,9\n");
    let err = refusal(&["fit", "thrust", &three]);
    assert!(
        err.contains("too few points: 3 rows for 2 coefficients (need at least 4)"),
        "{err}"
    );
    let missing = write(&dir, "missing.csv", "speed,thrust\n1,2\n");
    assert!(refusal(&["fit", "thrust", &missing]).contains("no column 'rpm'"));
}

#[test]
fn the_shipped_examples_are_what_the_simulator_makes() {
    let dir = tmp("fit-examples");
    coaxsim_ok(["fit", "example-data", dir.to_str().unwrap()]);
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/fit_data");
    for name in ["thrust_stand.csv", "tf_estimation.csv", "tf_validation.csv"] {
        let made = std::fs::read_to_string(dir.join(name)).unwrap();
        let kept = std::fs::read_to_string(shipped.join(name)).unwrap();
        assert!(kept.starts_with("# Made by coaxsim"), "{name}");
        assert!(
            made == kept,
            "scripts/fit_data/{name} differs from `coaxsim fit example-data`"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// No text makes the thrust fit panic: it fits or refuses.
    #[test]
    fn any_csv_text_fits_or_is_refused(text in "(#[^\n]{0,8}\n)?(rpm|thrust|torque|t|x|,| ){0,6}\n([-0-9.eEnaNif, #]{0,12}\n){0,12}") {
        if let Ok(t) = Table::parse(&text) {
            if let Ok(d) = ThrustData::from_table(&t) {
                let _ = fit(&d, &Params::default(), true);
            }
            if let (Ok(u), Ok(y)) = (t.column("rpm"), t.column("thrust")) {
                for o in ["1:0", "2:1"] {
                    let _ = coaxsim::fit::tfest::estimate(&u.values, &y.values, 0.01, coaxsim::fit::Order::parse(o).unwrap());
                }
            }
        }
    }

    /// Well-formed recordings with random values: the fit never panics and what it returns is
    /// finite or refused.
    #[test]
    fn random_recordings(rows in proptest::collection::vec((0.0f64..1e5, -1e3f64..1e3), 0..40)) {
        let mut text = String::from("rpm,thrust\n");
        for (w, f) in &rows {
            text.push_str(&format!("{w},{f}\n"));
        }
        let t = Table::parse(&text).unwrap();
        if let Ok(d) = ThrustData::from_table(&t) {
            if let Ok(f) = fit(&d, &Params::default(), false) {
                prop_assert!(f.correction.value.is_finite() && f.linear_term.value.is_finite());
            }
        }
    }
}

#[test]
fn the_four_command_walkthrough_runs_as_written() {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/fit.md")).unwrap();
    let block = doc
        .split("```sh\n")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    let lines: Vec<&str> = block.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 4, "{block}");
    let dir = tmp("fit-walkthrough");
    std::os::unix::fs::symlink(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts"),
        dir.join("scripts"),
    )
    .unwrap();
    for line in &lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[0], "coaxsim", "{line}");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_coaxsim"))
            .args(&words[1..])
            .current_dir(&*dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{line}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let fitted = std::fs::read_to_string(dir.join("out/fit/my_vehicle.toml")).unwrap();
    let p = Params::from_toml(&fitted).unwrap();
    assert!(
        (p.rotor.thrust_correction - 0.35).abs() < 0.01,
        "{}",
        p.rotor.thrust_correction
    );
    for png in ["thrust.png", "tf.png", "fig4_1/state_response.png"] {
        assert!(
            std::fs::metadata(dir.join("out/fit").join(png))
                .unwrap()
                .len()
                > 10_000,
            "{png}"
        );
    }
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("out/fit/fig4_1/summary.json")).unwrap(),
    )
    .unwrap();
    let settle = summary["metrics"]["north"]["settling_time_s"]
        .as_f64()
        .unwrap();
    assert!((4.0..6.0).contains(&settle), "north settles in {settle} s");
}

#[test]
fn fit_tf_reports_table_4_1_and_eq_4_4_form_on_the_shipped_data() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/fit_data");
    let (est, val) = (
        data.join("tf_estimation.csv"),
        data.join("tf_validation.csv"),
    );
    let out = coaxsim_ok([
        "fit",
        "tf",
        est.to_str().unwrap(),
        "--validate",
        val.to_str().unwrap(),
        "--orders",
        "1:0,5:4",
        "--json",
    ]);
    let v = json(&out);
    let models = v["models"].as_array().unwrap();
    assert_eq!(v["chosen"], 1, "{v}");
    let best = &models[1];
    assert!(best["validation_fit"].as_f64().unwrap() > 95.0, "{best}");
    assert!(models[0]["validation_fit"].as_f64().unwrap() < 50.0);
    // eq 4.4's right-half-plane pair is found and reported, not hidden.
    assert_eq!(best["stable"], false);
    assert_eq!(best["minimum_phase"], false);
    let text = String::from_utf8(
        coaxsim_ok([
            "fit",
            "tf",
            est.to_str().unwrap(),
            "--split",
            "0.5",
            "--orders",
            "5:4",
        ])
        .stdout,
    )
    .unwrap();
    assert!(
        text.contains("H(s) = ---")
            && text.contains("UNSTABLE")
            && text.contains("validated on samples 7502 to 15001"),
        "{text}"
    );
}
