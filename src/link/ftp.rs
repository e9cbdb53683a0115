//! MAVLink FTP, refused: every request is answered with a NAK (FileNotFound for opens and
//! reads, UnknownCommand otherwise), so clients fall back to the parameter and mission
//! protocols at once instead of timing out.

use mavlink::dialects::ardupilotmega::*;

/// The NAK answering `f` from `peer` (system, component).
pub fn nak(f: &FILE_TRANSFER_PROTOCOL_DATA, peer: (u8, u8)) -> MavMessage {
    let p = &f.payload;
    let seq = u16::from_le_bytes([p[0], p[1]]).wrapping_add(1);
    let opcode = p[3];
    let err = if matches!(opcode, 3..=5 | 15) { 10 } else { 7 };
    let mut payload = [0u8; 251];
    payload[..2].copy_from_slice(&seq.to_le_bytes());
    payload[2] = p[2];
    payload[3] = 129; // NAK
    payload[4] = 1; // size
    payload[5] = opcode;
    payload[12] = err;
    MavMessage::FILE_TRANSFER_PROTOCOL(FILE_TRANSFER_PROTOCOL_DATA {
        target_network: 0,
        target_system: peer.0,
        target_component: peer.1,
        payload,
    })
}
