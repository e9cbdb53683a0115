//! The harnesses of coaxsim's fuzz targets (`fuzz_targets/`, one per input surface), each
//! driving the code path the daemon or the CLI uses with the fuzzer's bytes and checking what
//! can be checked beyond "no panic". The targets are one line each; the corpus under
//! `corpus/` replays through the same functions (`cargo +nightly fuzz run TARGET
//! corpus/TARGET -- -runs=0`).

pub mod files;
pub mod mav;
pub mod sitl;
pub mod web;

/// The fuzzer's bytes, read front to back; reads past the end give zeros.
pub struct Bytes<'a>(pub &'a [u8]);

impl<'a> Bytes<'a> {
    /// Whether everything has been read.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        match self.0.split_first() {
            Some((b, rest)) => {
                self.0 = rest;
                *b
            }
            None => 0,
        }
    }

    /// The next two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    /// The next `n` bytes (fewer at the end).
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let (a, b) = self.0.split_at(n.min(self.0.len()));
        self.0 = b;
        a
    }
}

/// A text file as the CLI reads one (`read_to_string`: UTF-8 or refused before parsing).
pub fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// Runs `f` on `data` if it is a text file the CLI would read.
pub fn on_text(data: &[u8], f: impl FnOnce(&str)) {
    if let Some(t) = text(data) {
        f(t)
    }
}
