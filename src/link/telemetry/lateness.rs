//! How late telemetry went out, µs, kept in constant memory for the exit report's percentiles:
//! a histogram exact to 2 µs below 2 ms and within 1.6 % above (64 buckets an octave), 19 KB
//! however long the daemon runs. (A list of samples grew by 240 bytes a second, to 4 MB after
//! five hours, which a soak saw as resident memory growing by 1 MB an hour.)

/// Buckets of 2 µs below this, µs.
const FINE_US: u32 = 2048;

/// Buckets an octave above [`FINE_US`].
const PER_OCTAVE: u32 = 64;

/// Octaves from 2¹¹ to 2³² µs.
const OCTAVES: u32 = 21;

/// All buckets.
const BUCKETS: usize = (FINE_US / 2 + OCTAVES * PER_OCTAVE) as usize;

/// The histogram of lateness samples.
#[derive(Debug, Clone)]
pub struct Lateness {
    counts: Box<[u64; BUCKETS]>,
    samples: u64,
}

impl Default for Lateness {
    fn default() -> Self {
        Lateness {
            counts: Box::new([0; BUCKETS]),
            samples: 0,
        }
    }
}

/// The bucket of `us`.
fn bucket(us: u32) -> usize {
    if us < FINE_US {
        return (us / 2) as usize;
    }
    let octave = 31 - us.leading_zeros(); // 11..=31
    let sub = (us >> (octave - 6)) & (PER_OCTAVE - 1);
    (FINE_US / 2 + (octave - 11) * PER_OCTAVE + sub) as usize
}

/// The smallest value of bucket `b`, µs.
fn floor_of(b: usize) -> u32 {
    let b = b as u32;
    if b < FINE_US / 2 {
        return b * 2;
    }
    let (octave, sub) = (
        (b - FINE_US / 2) / PER_OCTAVE + 11,
        (b - FINE_US / 2) % PER_OCTAVE,
    );
    (1 << octave) | (sub << (octave - 6))
}

impl Lateness {
    /// Counts one emission `us` µs late.
    pub fn record(&mut self, us: u32) {
        self.counts[bucket(us)] += 1;
        self.samples += 1;
    }

    /// Emissions counted.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The `q`-quantile (0..1), µs: the smallest value of the bucket holding the sample of
    /// rank `round((n − 1)·q)`, as [`crate::daemon::quantile`] ranks a sorted list; 0 with no
    /// samples.
    pub fn quantile(&self, q: f64) -> u32 {
        if self.samples == 0 {
            return 0;
        }
        let rank = ((self.samples - 1) as f64 * q.clamp(0.0, 1.0)).round() as u64;
        let mut seen = 0;
        for (b, &n) in self.counts.iter().enumerate() {
            seen += n;
            if seen > rank {
                return floor_of(b);
            }
        }
        floor_of(BUCKETS - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_are_ordered_and_their_floors_fall_in_them() {
        let mut last = 0;
        for us in (0..5000).chain([65_535, 1 << 20, 123_456_789, u32::MAX]) {
            let b = bucket(us);
            assert!(b >= last && b < BUCKETS, "{us} µs in bucket {b}");
            assert!(floor_of(b) <= us && bucket(floor_of(b)) == b, "{us} µs");
            last = b;
        }
        for us in [2048, 3000, 100_000, 4_000_000_000] {
            let f = floor_of(bucket(us));
            assert!(
                f64::from(us - f) <= f64::from(us) / 64.0,
                "{us} µs: floor {f}"
            );
        }
    }

    #[test]
    fn quantiles_match_the_sorted_samples_within_a_bucket_in_constant_memory() {
        let mut h = Lateness::default();
        let mut v: Vec<u32> = (0..20_000u32).map(|i| (i * 7919) % 9000 + i % 3).collect();
        for &x in &v {
            h.record(x);
        }
        for q in [0.0, 0.5, 0.9, 0.99, 1.0] {
            let exact = crate::daemon::quantile(&mut v, q);
            let got = h.quantile(q);
            assert!(
                got <= exact && f64::from(exact - got) <= 2.0f64.max(f64::from(exact) / 64.0),
                "q {q}: {got} vs {exact}"
            );
        }
        assert_eq!(Lateness::default().quantile(0.5), 0);
        let size = std::mem::size_of_val(&*h.counts);
        for _ in 0..1_000_000 {
            h.record(5000);
        }
        assert_eq!(std::mem::size_of_val(&*h.counts), size);
        assert_eq!(h.samples(), 1_020_000);
    }
}
