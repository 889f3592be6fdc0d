//! Writes the golden vectors `protocol/vectors/{host_to_mcu,mcu_to_host}.json`
//! from `ankle_protocol::samples`, and those of the PIL plant link,
//! `protocol/vectors/{mcu_to_plant,plant_to_mcu}.json`, from
//! `ankle_protocol::plant_link::samples`.
//!
//! `cargo run -p ankle-protocol --example gen_vectors --features std`
//!
//! Each entry: `name`, `kind`, `seq`, `frame_hex` (the complete frame on the
//! wire, COBS and the trailing 0x00 included), `payload_hex` (postcard bytes
//! of the envelope), `crc32_hex` (CRC-32/ISO-HDLC of the payload, as the u32
//! value), `frame_len`, and `message` (the decoded message as serde JSON).

use std::path::Path;

use ankle_protocol::{Envelope, plant_link, samples};
use anyhow::Context;
use serde::Serialize;

/// One golden vector (field order = order in the file).
#[derive(Serialize)]
struct Vector<M> {
    name: &'static str,
    kind: &'static str,
    seq: u32,
    frame_hex: String,
    payload_hex: String,
    crc32_hex: String,
    frame_len: usize,
    /// Serialised directly (not through `serde_json::Value`) so that f32
    /// fields print as the shortest f32 text.
    message: M,
}

fn vector<M: Serialize>(
    name: &'static str,
    kind: &'static str,
    seq: u32,
    msg: M,
) -> anyhow::Result<Vector<M>> {
    let envelope = Envelope { seq, msg };
    let frame = ankle_protocol::encode_frame_vec(&envelope)?;
    let payload = postcard::to_stdvec(&envelope)?;
    let crc = ankle_protocol::CRC32.checksum(&payload);
    Ok(Vector {
        name,
        kind,
        seq,
        frame_hex: hex::encode(&frame),
        payload_hex: hex::encode(&payload),
        crc32_hex: format!("{crc:08x}"),
        frame_len: frame.len(),
        message: envelope.msg,
    })
}

/// Sequence number of the i-th vector: spreads over 1-, 2- and 3-byte varints.
fn seq_of(i: usize) -> u32 {
    (i as u32) * 4_099
}

fn write<M: Serialize>(path: &Path, vectors: &[Vector<M>]) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(vectors)? + "\n";
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    println!("wrote {} ({} vectors)", path.display(), vectors.len());
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("vectors");
    std::fs::create_dir_all(&dir)?;
    let host = samples::host_to_mcu_samples()
        .into_iter()
        .enumerate()
        .map(|(i, (name, msg))| vector(name, msg.kind().name(), seq_of(i), msg))
        .collect::<anyhow::Result<Vec<_>>>()?;
    write(&dir.join("host_to_mcu.json"), &host)?;
    let mcu = samples::mcu_to_host_samples()
        .into_iter()
        .enumerate()
        .map(|(i, (name, msg))| vector(name, msg.kind(), seq_of(i), msg))
        .collect::<anyhow::Result<Vec<_>>>()?;
    write(&dir.join("mcu_to_host.json"), &mcu)?;
    let to_plant = plant_link::samples::mcu_to_plant_samples()
        .into_iter()
        .enumerate()
        .map(|(i, (name, msg))| vector(name, msg.kind(), seq_of(i), msg))
        .collect::<anyhow::Result<Vec<_>>>()?;
    write(&dir.join("mcu_to_plant.json"), &to_plant)?;
    let to_mcu = plant_link::samples::plant_to_mcu_samples()
        .into_iter()
        .enumerate()
        .map(|(i, (name, msg))| vector(name, msg.kind(), seq_of(i), msg))
        .collect::<anyhow::Result<Vec<_>>>()?;
    write(&dir.join("plant_to_mcu.json"), &to_mcu)?;
    Ok(())
}
