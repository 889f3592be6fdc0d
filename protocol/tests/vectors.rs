//! The golden vectors in `protocol/vectors/` against the code, in both
//! directions, and against independent COBS and CRC-32 implementations.

use std::collections::BTreeSet;

use ankle_protocol::{Envelope, HostToMcu, McuToHost, decode_frame, encode_frame, samples};
use serde::{Serialize, de::DeserializeOwned};
use serde_json::Value;

const HOST_VECTORS: &str = include_str!("../vectors/host_to_mcu.json");
const MCU_VECTORS: &str = include_str!("../vectors/mcu_to_host.json");

/// Every variant of each direction; a vector of each must exist.
const HOST_KINDS: [&str; 13] = [
    "Hello",
    "Configure",
    "SetTrajectory",
    "BeginPoints",
    "PointsChunk",
    "Arm",
    "Start",
    "Stop",
    "Abort",
    "Heartbeat",
    "EStop",
    "EStopReset",
    "Emulator",
];
const MCU_KINDS: [&str; 10] = [
    "HelloReply",
    "Telemetry",
    "State",
    "Fault",
    "Ack",
    "Nack",
    "ChunkAck",
    "RunFinished",
    "Log",
    "PlantReport",
];

#[derive(Debug)]
struct Vector {
    name: String,
    kind: String,
    seq: u32,
    frame: Vec<u8>,
    payload: Vec<u8>,
    crc32: u32,
    message: Value,
}

fn load(text: &str) -> Vec<Vector> {
    let entries: Vec<Value> = serde_json::from_str(text).expect("vector file is JSON");
    entries.into_iter().map(parse_vector).collect()
}

fn parse_vector(e: Value) -> Vector {
    let field = |k: &str| e.get(k).unwrap_or_else(|| panic!("missing {k} in {e}"));
    let text = |k: &str| field(k).as_str().expect("string").to_owned();
    Vector {
        name: text("name"),
        kind: text("kind"),
        seq: u32::try_from(field("seq").as_u64().expect("seq")).expect("seq fits u32"),
        frame: hex::decode(text("frame_hex")).expect("frame_hex"),
        payload: hex::decode(text("payload_hex")).expect("payload_hex"),
        crc32: u32::from_str_radix(&text("crc32_hex"), 16).expect("crc32_hex"),
        message: field("message").clone(),
    }
}

/// Vector → code: the frame decodes to the message; message → code: encoding
/// the message gives the frame byte for byte.
fn check_both_directions<M>(vectors: &[Vector])
where
    M: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug,
{
    for v in vectors {
        let mut frame = v.frame.clone();
        let decoded: Envelope<M> = decode_frame(&mut frame)
            .unwrap_or_else(|e| panic!("{}: frame does not decode: {e}", v.name));
        assert_eq!(decoded.seq, v.seq, "{}", v.name);
        let msg: M = serde_json::from_value(v.message.clone()).expect("message JSON");
        assert_eq!(decoded.msg, msg, "{}: decoded message differs", v.name);

        let mut buf = [0u8; ankle_protocol::MAX_FRAME_LEN];
        let encoded = encode_frame(&Envelope { seq: v.seq, msg }, &mut buf).expect("encodes");
        assert_eq!(
            hex::encode(encoded),
            hex::encode(&v.frame),
            "{}: encoding differs",
            v.name
        );
    }
}

#[test]
fn host_vectors_decode_and_encode() {
    check_both_directions::<HostToMcu>(&load(HOST_VECTORS));
}

#[test]
fn mcu_vectors_decode_and_encode() {
    check_both_directions::<McuToHost>(&load(MCU_VECTORS));
}

fn check_wire_format(vectors: &[Vector]) {
    for v in vectors {
        let (last, body) = v.frame.split_last().expect("non-empty frame");
        assert_eq!(*last, 0x00, "{}: frame must end in 0x00", v.name);
        assert!(!body.contains(&0), "{}: 0x00 inside the COBS body", v.name);
        assert!(v.frame.len() <= ankle_protocol::MAX_FRAME_LEN, "{}", v.name);
        let decoded = cobs::decode_vec(body).expect("COBS-decodable");
        let (payload, trailer) = decoded.split_at(decoded.len() - 4);
        assert_eq!(payload, &v.payload[..], "{}: payload_hex", v.name);
        let trailer = u32::from_le_bytes(trailer.try_into().expect("4 bytes"));
        // zlib's CRC-32, computed by crc32fast (an implementation independent of `crc`).
        assert_eq!(trailer, crc32fast::hash(payload), "{}: CRC trailer", v.name);
        assert_eq!(trailer, v.crc32, "{}: crc32_hex", v.name);
    }
}

#[test]
fn every_vector_is_cobs_with_zlib_crc32_trailer() {
    check_wire_format(&load(HOST_VECTORS));
    check_wire_format(&load(MCU_VECTORS));
}

#[test]
fn crc_implementations_agree_on_the_check_value() {
    // The catalogue check value of CRC-32/ISO-HDLC (= zlib crc32).
    assert_eq!(ankle_protocol::CRC32.checksum(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32fast::hash(b"123456789"), 0xCBF4_3926);
}

fn kinds(vectors: &[Vector]) -> BTreeSet<&str> {
    vectors.iter().map(|v| v.kind.as_str()).collect()
}

#[test]
fn vectors_cover_every_message_kind() {
    let host = load(HOST_VECTORS);
    let mcu = load(MCU_VECTORS);
    assert_eq!(kinds(&host), HOST_KINDS.into_iter().collect());
    assert_eq!(kinds(&mcu), MCU_KINDS.into_iter().collect());
    for v in &host {
        let msg: HostToMcu = serde_json::from_value(v.message.clone()).expect("JSON");
        assert_eq!(msg.kind().name(), v.kind, "{}", v.name);
    }
    for v in &mcu {
        let msg: McuToHost = serde_json::from_value(v.message.clone()).expect("JSON");
        assert_eq!(msg.kind(), v.kind, "{}", v.name);
    }
}

#[test]
fn vectors_are_up_to_date_with_the_samples() {
    let names = |v: &[Vector]| v.iter().map(|v| v.name.clone()).collect::<Vec<_>>();
    let host: Vec<String> = samples::host_to_mcu_samples()
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    let mcu: Vec<String> = samples::mcu_to_host_samples()
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    let hint = "regenerate: cargo run -p ankle-protocol --example gen_vectors --features std";
    assert_eq!(names(&load(HOST_VECTORS)), host, "{hint}");
    assert_eq!(names(&load(MCU_VECTORS)), mcu, "{hint}");
    for (v, (_, msg)) in load(HOST_VECTORS)
        .iter()
        .zip(samples::host_to_mcu_samples())
    {
        let from_file: HostToMcu = serde_json::from_value(v.message.clone()).expect("JSON");
        assert_eq!(from_file, msg, "{}: {hint}", v.name);
    }
    for (v, (_, msg)) in load(MCU_VECTORS).iter().zip(samples::mcu_to_host_samples()) {
        let from_file: McuToHost = serde_json::from_value(v.message.clone()).expect("JSON");
        assert_eq!(from_file, msg, "{}: {hint}", v.name);
    }
}

#[test]
fn telemetry_frames_fit_the_48_byte_budget() {
    for v in load(MCU_VECTORS).iter().filter(|v| v.kind == "Telemetry") {
        assert!(v.frame.len() <= 48, "{}: {} bytes", v.name, v.frame.len());
    }
}
