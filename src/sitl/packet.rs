//! ArduPilot SITL's JSON-backend servo packet (`libraries/SITL/SIM_JSON.h`): little-endian
//! `u16 magic, u16 frame_rate, u32 frame_count, u16 pwm[16]` (40 bytes, magic 18458) or with
//! `pwm[32]` (72 bytes, magic 29569).

/// Magic of the 16-channel packet.
pub const MAGIC_16: u16 = 18458;
/// Magic of the 32-channel packet.
pub const MAGIC_32: u16 = 29569;

/// A decoded servo packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServoPacket {
    /// SITL's physics rate, Hz.
    pub frame_rate: u16,
    /// Lockstep counter.
    pub frame_count: u32,
    /// PWM per channel, µs (channel n at index n−1; unused channels 0). Always 32 long.
    pub pwm: [u16; 32],
    /// 16 or 32.
    pub channels: usize,
}

/// Why a datagram is not a servo packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum PacketError {
    /// Neither 40 nor 72 bytes.
    #[error("servo packet of {0} bytes (expected 40 or 72)")]
    Size(usize),
    /// Size and magic disagree.
    #[error("bad magic {magic} for a {size}-byte servo packet")]
    Magic {
        /// Received magic.
        magic: u16,
        /// Datagram size.
        size: usize,
    },
}

impl ServoPacket {
    /// Parses a datagram.
    pub fn parse(b: &[u8]) -> Result<ServoPacket, PacketError> {
        let (channels, magic) = match b.len() {
            40 => (16, MAGIC_16),
            72 => (32, MAGIC_32),
            n => return Err(PacketError::Size(n)),
        };
        let u16_at = |i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
        let got = u16_at(0);
        if got != magic {
            return Err(PacketError::Magic {
                magic: got,
                size: b.len(),
            });
        }
        let mut pwm = [0u16; 32];
        for (k, p) in pwm.iter_mut().take(channels).enumerate() {
            *p = u16_at(8 + 2 * k);
        }
        Ok(ServoPacket {
            frame_rate: u16_at(2),
            frame_count: u32::from_le_bytes([b[4], b[5], b[6], b[7]]),
            pwm,
            channels,
        })
    }

    /// Encodes a 16- or 32-channel packet (for tests and fakes).
    pub fn encode(&self) -> Vec<u8> {
        let magic = if self.channels == 32 {
            MAGIC_32
        } else {
            MAGIC_16
        };
        let mut out = Vec::with_capacity(72);
        out.extend(magic.to_le_bytes());
        out.extend(self.frame_rate.to_le_bytes());
        out.extend(self.frame_count.to_le_bytes());
        for p in self
            .pwm
            .iter()
            .take(if self.channels == 32 { 32 } else { 16 })
        {
            out.extend(p.to_le_bytes());
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_observed_boot_packet() {
        let mut b = vec![0x1a, 0x48, 0xb0, 0x04, 0, 0, 0, 0];
        for _ in 0..16 {
            b.extend([0xe8, 0x03]);
        }
        let p = ServoPacket::parse(&b).unwrap();
        assert_eq!(
            (p.frame_rate, p.frame_count, p.pwm[0], p.pwm[15], p.channels),
            (1200, 0, 1000, 1000, 16)
        );
        assert_eq!(p.encode(), b);
        assert_eq!(ServoPacket::parse(&b[..39]), Err(PacketError::Size(39)));
        let mut bad = b.clone();
        bad[0] = 0;
        assert!(matches!(
            ServoPacket::parse(&bad),
            Err(PacketError::Magic { .. })
        ));
    }
}
