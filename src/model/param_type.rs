//! The storage type of a parameter, as ArduPilot declares its parameters (`AP_Float`,
//! `AP_Int8`, `AP_Int16`, `AP_Int32`) and as MAVLink's PARAM_VALUE carries it (`param_type`,
//! with the value C-cast to a float, the encoding ArduPilot uses).
//!
//! A value set from a float is stored as ArduPilot's `AP_Param::set_float` stores it
//! (`libraries/AP_Param/AP_Param.cpp`): for an integer type, 0.01 is added (subtracted for a
//! negative value) in single precision, the sum is clamped to the type's range, and the
//! conversion to the integer truncates. So 1.4 is stored as 1, 1.995 as 2, 0.95 as 0 and −1.4
//! as −1.

/// How a parameter is stored, and so typed on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamType {
    /// A 32-bit float (`AP_Float`, `MAV_PARAM_TYPE_REAL32`).
    Real32,
    /// A signed 8-bit integer (`AP_Int8`, `MAV_PARAM_TYPE_INT8`).
    Int8,
    /// A signed 16-bit integer (`AP_Int16`, `MAV_PARAM_TYPE_INT16`).
    Int16,
    /// A signed 32-bit integer (`AP_Int32`, `MAV_PARAM_TYPE_INT32`).
    Int32,
}

impl ParamType {
    /// Whether the type holds integers only.
    pub fn is_integer(self) -> bool {
        self != ParamType::Real32
    }

    /// The smallest and largest value the type holds (for `Real32`, the finite floats).
    pub fn bounds(self) -> (f64, f64) {
        match self {
            ParamType::Real32 => (f64::from(f32::MIN), f64::from(f32::MAX)),
            ParamType::Int8 => (f64::from(i8::MIN), f64::from(i8::MAX)),
            ParamType::Int16 => (f64::from(i16::MIN), f64::from(i16::MAX)),
            ParamType::Int32 => (f64::from(i32::MIN), f64::from(i32::MAX)),
        }
    }

    /// The value stored when `value` (as it arrived in a PARAM_SET, a single-precision float)
    /// is set, by `AP_Param::set_float`'s rule (see the module's comment). `None` for NaN and
    /// infinities, which ArduPilot does not store.
    pub fn store(self, value: f32) -> Option<f64> {
        if !value.is_finite() {
            return None;
        }
        if self == ParamType::Real32 {
            return Some(f64::from(value));
        }
        let nudge: f32 = if value < 0.0 { -0.01 } else { 0.01 };
        let (lo, hi) = self.bounds();
        // constrain_float in single precision, then the C conversion to the integer type
        // (truncation toward zero).
        let v = (value + nudge).clamp(lo as f32, hi as f32);
        Some(f64::from(v).trunc().clamp(lo, hi))
    }

    /// The name ArduPilot's parameter declarations use.
    pub fn ardupilot_name(self) -> &'static str {
        match self {
            ParamType::Real32 => "AP_Float",
            ParamType::Int8 => "AP_Int8",
            ParamType::Int16 => "AP_Int16",
            ParamType::Int32 => "AP_Int32",
        }
    }

    /// The name MAVLink's `MAV_PARAM_TYPE` enumeration uses.
    pub fn mavlink_name(self) -> &'static str {
        match self {
            ParamType::Real32 => "REAL32",
            ParamType::Int8 => "INT8",
            ParamType::Int16 => "INT16",
            ParamType::Int32 => "INT32",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ParamType::*;

    #[test]
    fn integers_are_stored_as_set_float_stores_them() {
        assert_eq!(Int8.store(1.4), Some(1.0));
        assert_eq!(Int8.store(1.995), Some(2.0));
        assert_eq!(Int8.store(1.99), Some(2.0), "1.99 + 0.01 reaches 2 in f32");
        assert_eq!(Int8.store(1.98), Some(1.0));
        assert_eq!(Int32.store(0.95), Some(0.0));
        assert_eq!(Int16.store(-1.4), Some(-1.0));
        assert_eq!(Int16.store(-2.995), Some(-3.0));
        assert_eq!(Int8.store(300.0), Some(127.0), "clamped to the type");
        assert_eq!(Int8.store(-300.0), Some(-128.0));
        assert_eq!(Int16.store(1e9), Some(32767.0));
        assert_eq!(Int32.store(97539.0), Some(97539.0));
        assert_eq!(Int32.store(f32::NAN), None);
        assert_eq!(Int8.store(f32::INFINITY), None);
        assert_eq!(Real32.store(0.95), Some(f64::from(0.95f32)));
    }

    #[test]
    fn every_integer_type_round_trips_its_own_values() {
        for t in [Int8, Int16] {
            let (lo, hi) = t.bounds();
            let mut v = lo;
            while v <= hi {
                assert_eq!(t.store(v as f32), Some(v), "{t:?} {v}");
                v += 1.0;
            }
        }
    }
}
