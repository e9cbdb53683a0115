//! The files the CLI and the daemon read: the parameter file, scenario files, QGroundControl
//! `.plan` and `QGC WPL 110` missions, and `coaxsim fit` recordings. Each is parsed by the
//! library function the CLI calls; what is accepted must be usable (finite, valid, and the
//! same again when written back), and what is refused gets a one-line reason naming where.

use coaxsim::fit::tfest::estimate;
use coaxsim::fit::thrust::{fit, ThrustData};
use coaxsim::fit::{Order, Table};
use coaxsim::link::mission::mission_file;
use coaxsim::link::vehicle::modes::AutopilotKind;
use coaxsim::model::{ParamError, Params};
use coaxsim::scenario::Scenario;
use coaxsim::sim::geo::Home;

/// A parameter file (`--params FILE.toml`).
pub fn params(text: &str) {
    match Params::from_toml(text) {
        Ok(p) => {
            if let Err(e) = p.validate() {
                panic!("accepted parameters do not validate: {e}");
            }
            let back = match toml::to_string(&p) {
                Ok(t) => t,
                Err(e) => panic!("accepted parameters do not write back: {e}"),
            };
            match Params::from_toml(&back) {
                Ok(q) => assert!(q == p, "parameters written back read differently"),
                Err(e) => panic!("parameters written back are refused: {e}\n{back}"),
            }
        }
        Err(e) => {
            let msg = e.to_string();
            one_line(&msg);
            if let ParamError::Syntax(s) = &e {
                assert!(s.contains("line "), "a syntax error names no line: {s}");
            }
        }
    }
}

/// A scenario file: parsed as `coaxsim replay FILE.toml` parses it; an accepted one is flown
/// for its first 50 ms.
pub fn scenario(text: &str) {
    match Scenario::parse(text, "fuzz.toml", None) {
        Ok(mut sc) => {
            sc.end_time = sc.end_time.min(0.05);
            let mut finite = true;
            coaxsim::scenario::run::run(&sc, |r| {
                finite &= r
                    .snap
                    .pos_n
                    .iter()
                    .chain(&r.snap.euler)
                    .all(|v| v.is_finite());
            });
            assert!(
                finite,
                "an accepted scenario flies to a state that is not finite"
            );
        }
        Err(e) => {
            let msg = e.to_string();
            one_line(&msg);
            assert!(
                msg.starts_with("fuzz.toml"),
                "the error names no file: {msg}"
            );
        }
    }
}

/// A mission file (`--mission FILE`, `.plan` or WPL), for both autopilot personalities.
pub fn mission(text: &str) {
    let home = Home::of(&Params::default());
    for kind in [AutopilotKind::ArduPilot, AutopilotKind::Generic] {
        match mission_file::parse(text, "fuzz.plan", &home, kind) {
            Ok(items) => {
                for (i, it) in items.iter().enumerate() {
                    assert_eq!(it.seq as usize, i, "items are numbered in order");
                    assert!(it.z.is_finite(), "item {i} has altitude {}", it.z);
                }
            }
            Err(e) => {
                let msg = e.to_string();
                one_line(&msg);
                let lines = text.lines().count().max(1);
                assert!(
                    e.line >= 1 && e.line <= lines + 1,
                    "error at line {} of {lines}: {msg}",
                    e.line
                );
            }
        }
    }
}

/// A `coaxsim fit` recording: the thrust fit (with and without the linear term) and, where it
/// has a time column, one transfer function from rotor speed to thrust.
pub fn fit_csv(text: &str) {
    let table = match Table::parse(text) {
        Ok(t) => t,
        Err(e) => return one_line(&e.to_string()),
    };
    let p = Params::default();
    if let Ok(data) = ThrustData::from_table(&table) {
        for linear in [false, true] {
            match fit(&data, &p, linear) {
                Ok(f) => assert!(
                    f.correction.value.is_finite() && f.model_residuals.rms.is_finite(),
                    "a fit with values that are not finite was accepted"
                ),
                Err(e) => one_line(&e.to_string()),
            }
        }
    }
    let series = || -> Result<_, coaxsim::fit::FitError> {
        let dt = table.column("t")?.sample_time()?;
        let u = table.column("rpm")?.values;
        let y = table.column("thrust")?.values;
        Ok((dt, u, y))
    };
    if let Ok((dt, u, y)) = series() {
        if u.len() <= 400 {
            match estimate(&u, &y, dt, Order { poles: 1, zeros: 0 }) {
                Ok(e) => assert!(
                    !e.estimation_fit.is_infinite(),
                    "an estimate with an infinite fit"
                ),
                Err(e) => one_line(&e.to_string()),
            }
        }
    }
}

fn one_line(msg: &str) {
    assert!(!msg.is_empty(), "an empty error");
    assert!(!msg.contains('\n'), "an error of more than one line: {msg}");
}
