//! MAVLink 2 message signing (<https://mavlink.io/en/guide/message_signing.html>), built on the
//! `mavlink` crate's `SigningData` (HMAC: the first 48 bits of SHA-256 over key, frame and
//! 48-bit timestamp in 10 µs units since 2015-01-01).
//!
//! With a key, every frame we send is signed, and an inbound frame is admitted only if its
//! signature is right and its timestamp is newer than the last one of its stream (link id,
//! system, component); a new stream may not start more than a minute in the past. Unsigned
//! frames are refused, except, with `allow_unsigned_read`, the read-only requests of
//! [`is_read_only`]. Signing authenticates; it does not encrypt: anyone on the network can still
//! read the (signed) telemetry.

use std::path::Path;

use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MAVLinkV2MessageRaw, MavHeader, SigningConfig, SigningData};
use sha2::{Digest, Sha256};
use thiserror::Error;

/// Signing flag in the MAVLink 2 incompatibility flags.
const IFLAG_SIGNED: u8 = 0x01;

/// A bad key.
#[derive(Debug, Error)]
pub enum SigningError {
    /// Not 64 hexadecimal digits.
    #[error("signing key must be 64 hexadecimal digits (32 bytes), got {0} characters")]
    Length(usize),
    /// A character that is not a hex digit.
    #[error("signing key has a non-hexadecimal character {0:?}")]
    NotHex(char),
    /// The key file could not be read.
    #[error("cannot read signing key file {path}: {source}")]
    File {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// A 32-byte secret key. `Debug` does not print it.
#[derive(Clone, PartialEq, Eq)]
pub struct SigningKey([u8; 32]);

impl std::fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SigningKey(..)")
    }
}

impl SigningKey {
    /// The key from 64 hexadecimal digits (surrounding whitespace ignored).
    pub fn from_hex(s: &str) -> Result<Self, SigningError> {
        let s = s.trim();
        if let Some(c) = s.chars().find(|c| !c.is_ascii_hexdigit()) {
            return Err(SigningError::NotHex(c));
        }
        if s.len() != 64 {
            return Err(SigningError::Length(s.len()));
        }
        let mut k = [0u8; 32];
        for (i, b) in k.iter_mut().enumerate() {
            // Checked above: two ASCII hex digits.
            *b = u8::from_str_radix(&s[2 * i..2 * i + 2], 16).unwrap_or(0);
        }
        Ok(SigningKey(k))
    }

    /// The key MAVProxy derives from a passphrase (`signing setup PASSPHRASE`,
    /// `signing key PASSPHRASE`): SHA-256 of its bytes.
    pub fn from_passphrase(p: &str) -> Self {
        SigningKey(Sha256::digest(p.as_bytes()).into())
    }

    /// The key from a file holding 64 hexadecimal digits.
    pub fn from_file(path: &Path) -> Result<Self, SigningError> {
        let text = std::fs::read_to_string(path).map_err(|source| SigningError::File {
            path: path.display().to_string(),
            source,
        })?;
        SigningKey::from_hex(&text)
    }

    /// The key bytes.
    pub fn bytes(&self) -> [u8; 32] {
        self.0
    }

    /// The key as 64 lowercase hexadecimal digits.
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// What the signature check found for an inbound frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Auth {
    /// Signed with our key, timestamp fresh.
    Signed,
    /// Not signed (or a MAVLink 1 frame), or not checked (no key).
    Unsigned,
    /// Signed, but not with our key (or altered).
    BadSignature,
    /// Correctly signed, but not newer than its stream's last frame (a replay), or a new stream
    /// more than a minute old.
    Replayed,
    /// Correctly signed, but stamped more than [`MAX_AHEAD`] ahead of our clock (a wrong clock,
    /// or an attempt to push the signing clock past the 48-bit range and lock everyone out).
    Future,
}

/// How far ahead of our clock an inbound signature timestamp may be: one minute, in the
/// signature's 10 µs units.
pub const MAX_AHEAD: u64 = 60 * 100_000;

/// Now as a signature timestamp: 10 µs units since 2015-01-01 00:00 UTC.
pub fn now_timestamp() -> u64 {
    const EPOCH_2015: u64 = 1_420_070_400;
    let since = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    (since.as_micros() as u64 / 10).saturating_sub(EPOCH_2015 * 100_000)
}

/// Whether `msg` is one of the read-only requests admitted unsigned with `allow_unsigned_read`:
/// parameter reads, mission downloads and time sync; they change nothing on the vehicle.
pub fn is_read_only(msg: &MavMessage) -> bool {
    matches!(
        msg,
        MavMessage::PARAM_REQUEST_READ(_)
            | MavMessage::PARAM_REQUEST_LIST(_)
            | MavMessage::MISSION_REQUEST_LIST(_)
            | MavMessage::MISSION_REQUEST_INT(_)
            | MavMessage::MISSION_REQUEST(_)
            | MavMessage::MISSION_ACK(_)
            | MavMessage::TIMESYNC(_)
    )
}

/// Signing as configured: the key, and whether unsigned read-only requests are answered.
#[derive(Debug, Clone)]
pub struct SigningSetup {
    /// The shared secret.
    pub key: SigningKey,
    /// Admit the unsigned requests of [`is_read_only`] (telemetry-only observers).
    pub allow_unsigned_read: bool,
}

/// Signs outgoing frames and checks incoming ones with one key.
pub struct Signer {
    key: [u8; 32],
    data: SigningData,
    allow_unsigned_read: bool,
}

impl std::fmt::Debug for Signer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Signer")
            .field("allow_unsigned_read", &self.allow_unsigned_read)
            .finish()
    }
}

impl Signer {
    /// A signer with `key`, signing as `link_id`.
    pub fn new(key: &SigningKey, link_id: u8, allow_unsigned_read: bool) -> Self {
        Signer {
            key: key.0,
            data: SigningData::from_config(SigningConfig::new(key.0, link_id, true, false)),
            allow_unsigned_read,
        }
    }

    /// Checks one complete frame (magic byte first). A correctly signed, fresh frame advances
    /// its stream's timestamp, so the same bytes a second time are [`Auth::Replayed`].
    pub fn check(&self, frame: &[u8]) -> Auth {
        if frame.first() != Some(&0xFD) || frame.get(2).is_none_or(|f| f & IFLAG_SIGNED == 0) {
            return Auth::Unsigned;
        }
        let mut raw = MAVLinkV2MessageRaw::new();
        match raw.as_mut_slice().get_mut(..frame.len()) {
            Some(dst) => dst.copy_from_slice(frame),
            None => return Auth::BadSignature,
        }
        let mut sig = [0u8; 6];
        raw.calculate_signature(&self.key, &mut sig);
        if sig != raw.signature_value() {
            Auth::BadSignature
        } else if raw.signature_timestamp() > now_timestamp() + MAX_AHEAD {
            // Checked before the crate sees it: accepting it would raise the signing clock,
            // which every later frame we send then carries.
            Auth::Future
        } else if self.data.verify_signature(&raw) {
            Auth::Signed
        } else {
            Auth::Replayed
        }
    }

    /// Whether a frame found `auth` carrying `msg` may be acted on.
    pub fn admits(&self, auth: Auth, msg: &MavMessage) -> bool {
        match auth {
            Auth::Signed => true,
            Auth::Unsigned => self.allow_unsigned_read && is_read_only(msg),
            Auth::BadSignature | Auth::Replayed | Auth::Future => false,
        }
    }

    /// Signs a MAVLink 2 frame built with the signed flag and room for the signature
    /// ([`super::codec::encode_raw`] with `incompat` 1).
    pub fn sign_raw(&self, frame: &[u8]) -> Vec<u8> {
        let mut raw = MAVLinkV2MessageRaw::new();
        let n = frame.len().min(raw.as_mut_slice().len());
        raw.as_mut_slice()[..n].copy_from_slice(&frame[..n]);
        self.data.sign_message(&mut raw);
        raw.raw_bytes().to_vec()
    }

    /// Encodes `msg` as a signed MAVLink 2 frame from (`sysid`, `compid`) with sequence `seq`.
    pub fn encode(&self, sysid: u8, compid: u8, seq: u8, msg: &MavMessage) -> Vec<u8> {
        let header = MavHeader {
            system_id: sysid as u32,
            component_id: compid,
            sequence: seq,
        };
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message_for_signing(header, msg);
        self.data.sign_message(&mut raw);
        raw.raw_bytes().to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::ardupilotmega::{PARAM_REQUEST_LIST_DATA, PARAM_SET_DATA};

    fn key(b: u8) -> SigningKey {
        SigningKey([b; 32])
    }

    fn set() -> MavMessage {
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 1.0,
            target_system: 1,
            target_component: 1,
            param_id: mavlink::types::CharArray::new([0; 16]),
            param_type: mavlink::dialects::ardupilotmega::MavParamType::MAV_PARAM_TYPE_REAL32,
        })
    }

    #[test]
    fn hex_and_passphrase_keys() {
        let k = SigningKey::from_hex(&"0a".repeat(32)).unwrap();
        assert_eq!(k.bytes(), [10; 32]);
        assert_eq!(SigningKey::from_hex(&k.to_hex()).unwrap(), k);
        assert!(matches!(
            SigningKey::from_hex("abc"),
            Err(SigningError::Length(3))
        ));
        assert!(matches!(
            SigningKey::from_hex(&"zz".repeat(32)),
            Err(SigningError::NotHex('z'))
        ));
        // SHA-256("abc"), the FIPS 180-2 test vector.
        assert_eq!(
            SigningKey::from_passphrase("abc").to_hex(),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(format!("{k:?}"), "SigningKey(..)");
    }

    #[test]
    fn signed_frames_verify_once_and_only_with_their_key() {
        let ours = Signer::new(&key(1), 0, false);
        let peer = Signer::new(&key(1), 7, false);
        let stranger = Signer::new(&key(2), 7, false);
        let f = peer.encode(255, 190, 0, &set());
        assert_eq!(f[2] & IFLAG_SIGNED, IFLAG_SIGNED);
        assert_eq!(ours.check(&f), Auth::Signed);
        assert_eq!(ours.check(&f), Auth::Replayed);
        let g = peer.encode(255, 190, 1, &set());
        assert_eq!(ours.check(&g), Auth::Signed);
        assert_eq!(
            ours.check(&stranger.encode(255, 190, 2, &set())),
            Auth::BadSignature
        );
        let mut h = peer.encode(255, 190, 3, &set());
        h[12] ^= 1; // payload altered after signing
        assert_eq!(ours.check(&h), Auth::BadSignature);
        let plain = crate::link::wire::codec::encode(255, 190, 4, &set());
        assert_eq!(ours.check(&plain), Auth::Unsigned);
        // Signed frames still decode (CRC and payload) with the ordinary decoder.
        assert!(crate::link::wire::codec::decode_frame(&g).is_some());
    }

    /// A frame signed with `key` on link `link` whose signature timestamp is `ts` (10 µs units
    /// since 2015).
    fn signed_at(key: &SigningKey, link: u8, ts: u64) -> Vec<u8> {
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.serialize_message_for_signing(
            MavHeader {
                system_id: 255,
                component_id: 190,
                sequence: 0,
            },
            &set(),
        );
        raw.signature_timestamp_bytes_mut()
            .copy_from_slice(&ts.to_le_bytes()[..6]);
        *raw.signature_link_id_mut() = link;
        let mut sig = [0u8; 6];
        raw.calculate_signature(&key.0, &mut sig);
        raw.signature_value_mut().copy_from_slice(&sig);
        raw.raw_bytes().to_vec()
    }

    #[test]
    fn a_timestamp_far_ahead_is_refused_and_leaves_our_clock_alone() {
        let ours = Signer::new(&key(1), 0, false);
        let far = signed_at(&key(1), 3, (1u64 << 48) - 1);
        assert_eq!(ours.check(&far), Auth::Future);
        let soon = signed_at(&key(1), 3, now_timestamp() + MAX_AHEAD / 2);
        assert_eq!(
            ours.check(&soon),
            Auth::Signed,
            "half a minute ahead is a clock skew"
        );
        // What we send next is stamped near now, not past the 48-bit range or wrapped.
        let out = ours.encode(1, 1, 0, &set());
        let mut raw = MAVLinkV2MessageRaw::new();
        raw.as_mut_slice()[..out.len()].copy_from_slice(&out);
        let ts = raw.signature_timestamp();
        let now = now_timestamp();
        assert!(ts >= now && ts <= now + MAX_AHEAD, "{ts} vs now {now}");
        // Another client (its own stream) with the right clock is still admitted.
        assert_eq!(ours.check(&signed_at(&key(1), 4, now + 1)), Auth::Signed);
        assert!(!ours.admits(Auth::Future, &set()));
    }

    proptest::proptest! {
        /// Arbitrary bytes claiming to be a signed MAVLink 2 frame never panic the check and
        /// never pass it.
        #[test]
        fn arbitrary_signed_looking_frames_are_refused(
            body in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300),
        ) {
            let ours = Signer::new(&key(1), 0, false);
            let mut f = vec![0xFD, body.first().copied().unwrap_or(0), 0x01];
            f.extend(&body);
            f.truncate(crate::link::wire::codec::MAX_FRAME);
            proptest::prop_assert_ne!(ours.check(&f), Auth::Signed);
        }
    }

    #[test]
    fn unsigned_reads_only_when_allowed() {
        let list = MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
        });
        let strict = Signer::new(&key(1), 0, false);
        let lenient = Signer::new(&key(1), 0, true);
        assert!(!strict.admits(Auth::Unsigned, &list));
        assert!(lenient.admits(Auth::Unsigned, &list));
        assert!(!lenient.admits(Auth::Unsigned, &set()));
        assert!(lenient.admits(Auth::Signed, &set()));
        assert!(!lenient.admits(Auth::Replayed, &list));
        assert!(!lenient.admits(Auth::BadSignature, &list));
    }
}
