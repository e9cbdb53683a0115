//! The ArduCopter parameter file for flying coaxsim's vehicle through SITL's JSON backend
//! (`params/ardupilot_coax.parm`), written from a [`Tune`] with every value explained.

use std::fmt::Write;

use super::tune::{Tune, LOOP_HZ, YAW_FLTE_HZ, YAW_PHASE_MARGIN_DEG};
use crate::model::Params;

/// The parameter file for vehicle `p` tuned as `t`; `source` names the vehicle file.
pub fn parm_file(p: &Params, t: &Tune, source: &str) -> String {
    let mut s = String::new();
    let v = &p.vehicle;
    let m = &t.motors;
    let (wc, pm, gm) = t.yaw_margins;
    let range_deg = p.limits.gimbal_max_deg;
    let hover_n = v.mass * v.gravity;
    // Writing to a String cannot fail.
    let mut line = |text: String| {
        let _ = writeln!(s, "{text}");
    };
    line("# ArduCopter parameters for flying coaxsim's vehicle through ArduPilot SITL's JSON backend".into());
    line("# (load with --defaults, or --add-param-file with sim_vehicle.py -f coaxcopter).".into());
    line("# Written by `coaxsim ardupilot-params` from".into());
    line(format!("#   {source};"));
    line(
        "# change the vehicle and run it again: every value below is derived from its parameters."
            .into(),
    );
    line(String::new());
    line("# Frame: CoaxCopter (AP_MotorsCoax): ch1 roll servo, ch2 pitch servo, ch3/4 mirrors, ch5 upper".into());
    line("# (CCW) motor, ch6 lower (CW) motor.".into());
    line("FRAME_CLASS     9".into());
    line("FRAME_TYPE      0".into());
    line(String::new());
    line(format!(
        "# Gimbal servos: 1100-1900 us about 1500 maps to -/+{range_deg} deg in coaxsim (its"
    ));
    line("# --sitl-reverse-* flags or SERVOn_REVERSED flip a channel).".into());
    for n in 1..=4 {
        line(format!("SERVO{n}_MIN      1100"));
        line(format!("SERVO{n}_TRIM     1500"));
        line(format!("SERVO{n}_MAX      1900"));
        if n <= 2 {
            line(format!("SERVO{n}_REVERSED 0"));
        }
    }
    line(String::new());
    line(format!(
        "# Motors: 1000-2000 us is 0-{:.0} rpm in coaxsim; thrust grows about as rpm^2, so expo 1.",
        p.limits.rotor_rpm_max
    ));
    line("MOT_PWM_MIN     1000".into());
    line("MOT_PWM_MAX     2000".into());
    line("MOT_SPIN_ARM    0.10".into());
    line(format!("MOT_SPIN_MIN    {:.2}", m.spin_min));
    line(format!("MOT_SPIN_MAX    {:.2}", m.spin_max));
    line(format!("MOT_THST_EXPO   {:.1}", m.expo));
    line(
        "# Hover: the thrust fraction whose rotor speeds (through MOT_SPIN_*, MOT_THST_EXPO) carry"
            .into(),
    );
    line(format!(
        "# m g = {hover_n:.2} N in the thrust model. ArduCopter keeps learning it."
    ));
    line(format!("MOT_THST_HOVER  {:.3}", t.hover_throttle));
    line("MOT_HOVER_LEARN 2".into());
    line("MOT_YAW_HEADROOM 200".into());
    line(String::new());
    line(format!(
        "# Roll/pitch: one unit of output tilts the gimbal by {range_deg} deg / hover throttle (AP_MotorsCoax"
    ));
    line(format!(
        "# divides by the thrust), about {:.0} / {:.0} rad/s^2 at hover with I = {} / {} kg m^2 and",
        t.roll_authority, t.pitch_authority, v.inertia_xx, v.inertia_yy
    ));
    line(format!(
        "# d = {} m. Gains: those flown with ArduCopter on the default vehicle, scaled by its",
        v.thrust_arm
    ));
    line("# authority over this one's (the loop keeps its crossover).".into());
    for (axis, g) in [("RLL", t.roll), ("PIT", t.pitch)] {
        line(format!("ATC_RAT_{axis}_P   {}", fmt(g.p)));
        line(format!("ATC_RAT_{axis}_I   {}", fmt(g.i)));
        line(format!("ATC_RAT_{axis}_D   {}", fmt(g.d)));
        line(format!("ATC_RAT_{axis}_IMAX 0.5"));
    }
    line(format!(
        "# Yaw: the rotor-speed difference gives {:.0} rad/s^2 per unit of yaw output at hover",
        t.yaw_authority
    ));
    line(format!(
        "# (Izz = {} kg m^2), through a {} s rotor lag. P is the largest giving the yaw rate loop",
        v.inertia_zz, p.rotor.time_constant
    ));
    line(format!(
        "# (rate-error filter {YAW_FLTE_HZ:.0} Hz, {LOOP_HZ:.0} Hz loop) a phase margin of {YAW_PHASE_MARGIN_DEG:.0} deg and a gain margin of 2:"
    ));
    line(format!(
        "# crossover {wc:.1} rad/s, phase margin {pm:.1} deg, gain margin {gm:.2}. I = P / 10."
    ));
    line(format!("ATC_RAT_YAW_P   {}", fmt(t.yaw.p)));
    line(format!("ATC_RAT_YAW_I   {}", fmt(t.yaw.i)));
    line(format!("ATC_RAT_YAW_FLTE {YAW_FLTE_HZ:.0}"));
    line("ATC_ACCEL_R_MAX 72000".into());
    line("ATC_ACCEL_P_MAX 72000".into());
    line("ATC_ACCEL_Y_MAX 18000".into());
    line("ANGLE_MAX       2500".into());
    line("PILOT_TKOFF_ALT 300".into());
    s
}

/// A gain as ArduPilot's parameter files write them: up to six decimals, no trailing zeros.
fn fmt(x: f64) -> String {
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0');
    s.trim_end_matches('.').to_string()
}
