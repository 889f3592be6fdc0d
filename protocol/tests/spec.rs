//! protocol/SPEC.md against the code: every generated block (between
//! `<!-- NAME:begin -->` and `<!-- NAME:end -->`) holds exactly what the code
//! produces — the state table and the reply table
//! (`ankle_protocol::contract`), the worked examples' bytes, every type's
//! schema shape, both links' fingerprints — every worked example decodes to
//! the message it names, and the fingerprint recipe as the SPEC states it
//! (its tag bytes read from the SPEC) gives both fingerprints.
//!
//! After a deliberate change, `UPDATE_SPEC=1 cargo test -p ankle-protocol
//! --test spec` rewrites the blocks in place.

use std::fmt::Write as _;

use ankle_protocol::contract::{render_reply_table, render_state_machine};
use ankle_protocol::plant_link::{PLANT_LINK_FINGERPRINT, PLANT_LINK_SALT};
use ankle_protocol::{
    Envelope, FINGERPRINT_SALT, HostDecoder, HostToMcu, McuDecoder, McuToHost, McuToPlant,
    PROTOCOL_VERSION, PlantToMcu, SCHEMA_FINGERPRINT, encode_frame, samples,
};
use postcard_schema::Schema;
use postcard_schema::schema::{DataModelType, DataModelVariant, NamedType};
use serde::Serialize;

const SPEC_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/SPEC.md");

fn spec() -> String {
    std::fs::read_to_string(SPEC_PATH).expect("SPEC.md")
}

fn markers(name: &str) -> (String, String) {
    (
        format!("<!-- {name}:begin -->\n"),
        format!("<!-- {name}:end -->"),
    )
}

fn block(spec: &str, name: &str) -> String {
    let (begin, end) = markers(name);
    let start = spec
        .find(&begin)
        .unwrap_or_else(|| panic!("SPEC.md has no {begin:?}"))
        + begin.len();
    let stop = spec[start..]
        .find(&end)
        .unwrap_or_else(|| panic!("SPEC.md has no {end:?}"))
        + start;
    spec[start..stop].to_owned()
}

/// The SPEC's block `name` must be `generated` (or is rewritten to it with
/// `UPDATE_SPEC` set).
fn check_block(name: &str, generated: &str) {
    let text = spec();
    let held = block(&text, name);
    if held == generated {
        return;
    }
    if std::env::var_os("UPDATE_SPEC").is_some() {
        let (begin, _) = markers(name);
        let start = text.find(&begin).expect("begin marker") + begin.len();
        let updated = format!(
            "{}{generated}{}",
            &text[..start],
            &text[start + held.len()..]
        );
        std::fs::write(SPEC_PATH, updated).expect("write SPEC.md");
        return;
    }
    panic!(
        "protocol/SPEC.md block {name} is stale (UPDATE_SPEC=1 rewrites it); it must read:\n{generated}"
    );
}

fn hex(bytes: &[u8]) -> String {
    bytes
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn postcard<T: Serialize>(v: &T) -> Vec<u8> {
    postcard::to_allocvec(v).expect("serialise")
}

fn frame<M: Serialize>(env: &Envelope<M>) -> Vec<u8> {
    let mut buf = [0u8; ankle_protocol::MAX_FRAME_LEN];
    encode_frame(env, &mut buf).expect("frame").to_vec()
}

/// A worked example: the message, its fields' bytes in wire order, CRC,
/// frame. `fields` are (label, value) pairs whose bytes are each value's
/// postcard encoding.
fn example(title: &str, payload: &[u8], lines: &[(String, Vec<u8>)], frame_bytes: &[u8]) -> String {
    let mut out = String::new();
    writeln!(out, "{title}\n\n```text").unwrap();
    let mut at = 0;
    for (label, bytes) in lines {
        assert_eq!(&payload[at..at + bytes.len()], &bytes[..], "{label}");
        at += bytes.len();
        writeln!(out, "{:<30}  {}", hex(bytes), label).unwrap();
    }
    assert_eq!(at, payload.len(), "every payload byte is explained");
    let crc = u32::from_le_bytes(frame_crc(frame_bytes));
    writeln!(
        out,
        "{:<30}  CRC-32/ISO-HDLC of the payload, 0x{crc:08x}, little-endian",
        hex(&crc.to_le_bytes())
    )
    .unwrap();
    writeln!(out, "frame ({} bytes):", frame_bytes.len()).unwrap();
    for chunk in frame_bytes.chunks(20) {
        writeln!(out, "  {}", hex(chunk)).unwrap();
    }
    out.push_str("```\n");
    out
}

fn frame_crc(frame: &[u8]) -> [u8; 4] {
    let body = &frame[..frame.len() - 1];
    let decoded = cobs::decode_vec(body).expect("COBS");
    let n = decoded.len();
    decoded[n - 4..].try_into().expect("4 bytes")
}

fn hello_example() -> String {
    let env = Envelope {
        seq: 0,
        msg: HostToMcu::hello(),
    };
    let HostToMcu::Hello {
        protocol_version,
        schema_fingerprint,
    } = env.msg
    else {
        unreachable!()
    };
    let payload = postcard(&env);
    let lines = vec![
        ("seq = 0".to_owned(), postcard(&0u32)),
        ("HostToMcu variant 0 = Hello".to_owned(), vec![0]),
        (
            format!("protocol_version = {protocol_version} (varint)"),
            postcard(&protocol_version),
        ),
        (
            format!("schema_fingerprint = 0x{schema_fingerprint:016x} (varint)"),
            postcard(&schema_fingerprint),
        ),
    ];
    example(
        "Worked example (vector `hello`, seq 0): the host's `Hello` of this protocol version.",
        &payload,
        &lines,
        &frame(&env),
    )
}

fn telemetry_example() -> String {
    let t = samples::running_telemetry();
    let env = Envelope {
        seq: 4099,
        msg: McuToHost::Telemetry(t),
    };
    let payload = postcard(&env);
    let field = |name: &str, bytes: Vec<u8>, value: String| (format!("{name} = {value}"), bytes);
    let lines = vec![
        field("seq", postcard(&env.seq), env.seq.to_string()),
        ("McuToHost variant 1 = Telemetry".to_owned(), vec![1]),
        field(
            "mcu_time_us",
            postcard(&t.mcu_time_us),
            t.mcu_time_us.to_string(),
        ),
        field(
            "sample_seq",
            postcard(&t.sample_seq),
            t.sample_seq.to_string(),
        ),
        field(
            "encoder_counts",
            postcard(&t.encoder_counts),
            format!("{} (zigzag)", t.encoder_counts),
        ),
        field(
            "desired_angle_mdeg",
            postcard(&t.desired_angle_mdeg),
            format!("{} (zigzag)", t.desired_angle_mdeg),
        ),
        field(
            "force_cn",
            postcard(&t.force_cn),
            format!("{} (zigzag)", t.force_cn),
        ),
        field(
            "pressure_a_kpa",
            postcard(&t.pressure_a_kpa),
            t.pressure_a_kpa.to_string(),
        ),
        field(
            "pressure_b_kpa",
            postcard(&t.pressure_b_kpa),
            t.pressure_b_kpa.to_string(),
        ),
        field(
            "valve_mask",
            postcard(&t.valve_mask),
            format!("{:#04x}", t.valve_mask),
        ),
        field(
            "recruited_a",
            postcard(&t.recruited_a),
            t.recruited_a.to_string(),
        ),
        field(
            "recruited_b",
            postcard(&t.recruited_b),
            t.recruited_b.to_string(),
        ),
        field(
            "duty_a_permille",
            postcard(&t.duty_a_permille),
            t.duty_a_permille.to_string(),
        ),
        field(
            "duty_b_permille",
            postcard(&t.duty_b_permille),
            t.duty_b_permille.to_string(),
        ),
        field("flags", postcard(&t.flags), format!("{:#04x}", t.flags)),
    ];
    example(
        "Worked example (vector `telemetry_running`, seq 4099):",
        &payload,
        &lines,
        &frame(&env),
    )
}

/// The window-reopen rule's two vectors: the poll and its answer.
fn window_poll_example() -> String {
    let host = samples::host_to_mcu_samples();
    let (_, poll) = host
        .iter()
        .enumerate()
        .find(|(_, (name, _))| *name == "points_chunk_poll")
        .map(|(i, (_, m))| (i, m.clone()))
        .expect("the poll vector");
    let poll_seq = 28 * 4_099;
    let mcu = samples::mcu_to_host_samples();
    let answer = mcu
        .iter()
        .find(|(name, _)| *name == "chunk_ack_window_reopened")
        .map(|(_, m)| m.clone())
        .expect("the answer vector");
    let HostToMcu::PointsChunk { offset, .. } = &poll else {
        unreachable!()
    };
    let McuToHost::ChunkAck {
        seq,
        next_offset,
        window,
    } = answer
    else {
        unreachable!()
    };
    assert_eq!(seq, poll_seq, "the answer carries the poll's seq");
    let poll_env = Envelope {
        seq: poll_seq,
        msg: poll.clone(),
    };
    // The vector's envelope seq (27th MCU → host vector).
    let answer_seq = 27 * 4_099;
    let answer_env = Envelope {
        seq: answer_seq,
        msg: answer.clone(),
    };
    let mut out = example(
        "Worked example (vector `points_chunk_poll`): the poll.",
        &postcard(&poll_env),
        &[
            (format!("seq = {poll_seq}"), postcard(&poll_seq)),
            ("HostToMcu variant 4 = PointsChunk".to_owned(), vec![4]),
            (
                format!("offset = {offset} (the last next_offset)"),
                postcard(offset),
            ),
            ("points: length 0".to_owned(), vec![0]),
        ],
        &frame(&poll_env),
    );
    out.push('\n');
    out.push_str(&example(
        "Its answer (vector `chunk_ack_window_reopened`):",
        &postcard(&answer_env),
        &[
            (format!("seq = {answer_seq}"), postcard(&answer_seq)),
            ("McuToHost variant 6 = ChunkAck".to_owned(), vec![6]),
            (format!("seq = {seq} (the poll's)"), postcard(&seq)),
            (
                format!("next_offset = {next_offset}"),
                postcard(&next_offset),
            ),
            (format!("window = {window} (reopened)"), postcard(&window)),
        ],
        &frame(&answer_env),
    ));
    out
}

#[test]
fn spec_holds_the_generated_state_machine_and_reply_table() {
    let mut table = String::new();
    render_state_machine(&mut table).expect("render");
    check_block("state-machine", &table);
    let mut replies = String::new();
    render_reply_table(&mut replies).expect("render");
    check_block("replies", &replies);
}

#[test]
fn spec_worked_examples_are_the_codes_bytes() {
    check_block("example-hello", &hello_example());
    check_block("example-telemetry", &telemetry_example());
    check_block("example-window-poll", &window_poll_example());
}

/// The `frame` bytes of every worked example in the SPEC.
fn spec_frames(block_text: &str) -> Vec<Vec<u8>> {
    let mut frames = Vec::new();
    let mut lines = block_text.lines().peekable();
    while let Some(line) = lines.next() {
        if line.starts_with("frame (") {
            let mut bytes = Vec::new();
            while let Some(l) = lines.peek().filter(|l| l.starts_with("  ")) {
                bytes.extend(
                    l.split_whitespace()
                        .map(|h| u8::from_str_radix(h, 16).expect("hex")),
                );
                lines.next();
            }
            frames.push(bytes);
        }
    }
    frames
}

fn decode_host(bytes: &[u8]) -> Envelope<HostToMcu> {
    let mut d = McuDecoder::new();
    let mut got = Vec::new();
    d.push(bytes, |e| got.push(e));
    assert_eq!(got.len(), 1, "one frame");
    got.remove(0)
}

fn decode_mcu(bytes: &[u8]) -> Envelope<McuToHost> {
    let mut d = HostDecoder::new();
    let mut got = Vec::new();
    d.push(bytes, |e| got.push(e));
    assert_eq!(got.len(), 1, "one frame");
    got.remove(0)
}

/// The `frame_hex` of the golden vector `name` (either direction).
fn vector_frame(name: &str) -> Vec<u8> {
    for text in [
        include_str!("../vectors/host_to_mcu.json"),
        include_str!("../vectors/mcu_to_host.json"),
    ] {
        let vectors: Vec<serde_json::Value> = serde_json::from_str(text).expect("JSON");
        if let Some(v) = vectors.iter().find(|v| v["name"] == name) {
            return hex::decode(v["frame_hex"].as_str().expect("frame_hex")).expect("hex");
        }
    }
    panic!("no vector {name}");
}

#[test]
fn every_spec_worked_example_decodes_to_what_the_spec_says_it_is() {
    let text = spec();
    // Each example's frame is its golden vector's.
    let examples = [
        ("example-hello", vec!["hello"]),
        ("example-telemetry", vec!["telemetry_running"]),
        (
            "example-window-poll",
            vec!["points_chunk_poll", "chunk_ack_window_reopened"],
        ),
    ];
    for (block_name, vectors) in examples {
        let frames = spec_frames(&block(&text, block_name));
        let expected: Vec<Vec<u8>> = vectors.iter().map(|v| vector_frame(v)).collect();
        assert_eq!(frames, expected, "{block_name}");
    }
    let hello = spec_frames(&block(&text, "example-hello"));
    assert_eq!(hello.len(), 1);
    let env = decode_host(&hello[0]);
    assert_eq!((env.seq, env.msg), (0, HostToMcu::hello()));
    // The fingerprint it carries is the one the SPEC's head states.
    assert!(text.contains(&format!(
        "schema fingerprint **`0x{SCHEMA_FINGERPRINT:016x}`**"
    )));

    let telemetry = spec_frames(&block(&text, "example-telemetry"));
    let env = decode_mcu(&telemetry[0]);
    assert_eq!(env.seq, 4099);
    assert_eq!(env.msg, McuToHost::Telemetry(samples::running_telemetry()));

    let poll = spec_frames(&block(&text, "example-window-poll"));
    assert_eq!(poll.len(), 2);
    let env = decode_host(&poll[0]);
    assert_eq!(
        env.msg,
        HostToMcu::PointsChunk {
            offset: 256,
            points: heapless::Vec::new()
        }
    );
    let answer = decode_mcu(&poll[1]);
    assert_eq!(
        answer.msg,
        McuToHost::ChunkAck {
            seq: env.seq,
            next_offset: 256,
            window: 16
        }
    );
}

// ------------------------------------------------------------ fingerprint

/// Every named type reachable from `root`, once (by name and shape), with
/// its shape, in first-seen order.
fn shapes(root: &'static NamedType, out: &mut Vec<(String, String)>) {
    fn reference(nt: &'static NamedType, queue: &mut Vec<&'static NamedType>) -> String {
        match nt.ty {
            DataModelType::Struct(_) | DataModelType::Enum(_) => {
                queue.push(nt);
                format!("`{}`", nt.name)
            }
            DataModelType::Seq(inner) => format!("seq of {}", reference(inner, queue)),
            DataModelType::Tuple(items) => {
                let inner: Vec<String> = items.iter().map(|i| reference(i, queue)).collect();
                format!("tuple ({})", inner.join(", "))
            }
            DataModelType::Option(inner) => format!("option of {}", reference(inner, queue)),
            DataModelType::NewtypeStruct(inner) => {
                format!("newtype struct of {}", reference(inner, queue))
            }
            other => kind_name(other).to_owned(),
        }
    }
    let mut queue = vec![root];
    let mut i = 0;
    while i < queue.len() {
        let nt = queue[i];
        i += 1;
        let mut more = Vec::new();
        let shape = match nt.ty {
            DataModelType::Struct(fields) => {
                let f: Vec<String> = fields
                    .iter()
                    .map(|v| format!("`{}`: {}", v.name, reference(v.ty, &mut more)))
                    .collect();
                format!("struct {{ {} }}", f.join(", "))
            }
            DataModelType::Enum(variants) => {
                let v: Vec<String> = variants
                    .iter()
                    .map(|v| match v.ty {
                        DataModelVariant::UnitVariant => format!("`{}` (unit)", v.name),
                        DataModelVariant::NewtypeVariant(t) => {
                            format!("`{}` (newtype of {})", v.name, reference(t, &mut more))
                        }
                        DataModelVariant::TupleVariant(ts) => {
                            let inner: Vec<String> =
                                ts.iter().map(|t| reference(t, &mut more)).collect();
                            format!("`{}` (tuple: {})", v.name, inner.join(", "))
                        }
                        DataModelVariant::StructVariant(fs) => {
                            let inner: Vec<String> = fs
                                .iter()
                                .map(|f| format!("`{}`: {}", f.name, reference(f.ty, &mut more)))
                                .collect();
                            format!("`{}` (struct: {})", v.name, inner.join(", "))
                        }
                    })
                    .collect();
                format!("enum {{ {} }}", v.join(" · "))
            }
            _ => reference(nt, &mut more),
        };
        let entry = (nt.name.to_owned(), shape);
        if !out.contains(&entry) {
            out.push(entry);
        }
        queue.extend(more);
    }
}

fn kind_name(t: &DataModelType) -> &'static str {
    match t {
        DataModelType::Bool => "bool",
        DataModelType::I8 => "i8",
        DataModelType::U8 => "u8",
        DataModelType::I16 => "i16",
        DataModelType::I32 => "i32",
        DataModelType::I64 => "i64",
        DataModelType::I128 => "i128",
        DataModelType::U16 => "u16",
        DataModelType::U32 => "u32",
        DataModelType::U64 => "u64",
        DataModelType::U128 => "u128",
        DataModelType::Usize => "usize",
        DataModelType::Isize => "isize",
        DataModelType::F32 => "f32",
        DataModelType::F64 => "f64",
        DataModelType::Char => "char",
        DataModelType::String => "string",
        DataModelType::ByteArray => "bytes",
        DataModelType::Option(_) => "option",
        DataModelType::Unit => "unit",
        DataModelType::UnitStruct => "unit struct",
        DataModelType::NewtypeStruct(_) => "newtype struct",
        DataModelType::Seq(_) => "seq",
        DataModelType::Tuple(_) => "tuple",
        DataModelType::TupleStruct(_) => "tuple struct",
        DataModelType::Map { .. } => "map",
        DataModelType::Struct(_) => "struct",
        DataModelType::Enum(_) => "enum",
        DataModelType::Schema => "schema",
    }
}

fn shape_table(title: &str, root: &'static NamedType) -> String {
    let mut rows = Vec::new();
    shapes(root, &mut rows);
    let mut out = format!("{title}\n\n| type | shape (wire order) |\n|---|---|\n");
    for (name, shape) in rows {
        writeln!(out, "| `{name}` | {shape} |").unwrap();
    }
    out
}

#[test]
fn spec_holds_every_types_schema_shape_and_both_fingerprints() {
    let mut text = shape_table(
        "Host ↔ MCU, the root `(Envelope<HostToMcu>, Envelope<McuToHost>)`:",
        <(Envelope<HostToMcu>, Envelope<McuToHost>)>::SCHEMA,
    );
    text.push('\n');
    text.push_str(&shape_table(
        "Plant link (§10), the root `(Envelope<McuToPlant>, Envelope<PlantToMcu>)`:",
        <(Envelope<McuToPlant>, Envelope<PlantToMcu>)>::SCHEMA,
    ));
    check_block("schema-shapes", &text);
    let fingerprints = format!(
        "| link | salt | fingerprint |\n|---|---|---|\n\
         | host ↔ MCU (`SCHEMA_FINGERPRINT`, protocol version {PROTOCOL_VERSION}) | `{FINGERPRINT_SALT}` | `0x{SCHEMA_FINGERPRINT:016x}` |\n\
         | firmware ↔ plant (`PLANT_LINK_FINGERPRINT`, §10) | `{PLANT_LINK_SALT}` | `0x{PLANT_LINK_FINGERPRINT:016x}` |\n"
    );
    check_block("fingerprints", &fingerprints);
}

/// The tag bytes of the SPEC's recipe, as the SPEC states them.
fn spec_tags() -> std::collections::HashMap<String, u8> {
    let text = spec();
    block(&text, "fingerprint-tags")
        .lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let tag = cells.get(2)?.strip_prefix("`0x")?.strip_suffix('`')?;
            let byte = u8::from_str_radix(tag, 16).ok()?;
            Some((cells[1].trim_matches('`').to_owned(), byte))
        })
        .collect()
}

/// The recipe as the SPEC states it, implemented here from its words.
struct Recipe {
    tags: std::collections::HashMap<String, u8>,
}

impl Recipe {
    fn bytes(state: u64, bytes: &[u8]) -> u64 {
        bytes.iter().fold(state, |s, b| {
            (s ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
        })
    }

    fn tag(&self, state: u64, kind: &str) -> u64 {
        let t = *self
            .tags
            .get(kind)
            .unwrap_or_else(|| panic!("the SPEC's tag table lacks {kind}"));
        Self::bytes(state, &[t])
    }

    fn ty(&self, s: u64, nt: &NamedType) -> u64 {
        match nt.ty {
            DataModelType::Struct(fields) => fields.iter().fold(self.tag(s, "struct"), |s, f| {
                self.ty(Self::bytes(s, f.name.as_bytes()), f.ty)
            }),
            DataModelType::Enum(variants) => variants.iter().fold(self.tag(s, "enum"), |s, v| {
                let s = Self::bytes(s, v.name.as_bytes());
                match v.ty {
                    DataModelVariant::UnitVariant => self.tag(s, "unit variant"),
                    DataModelVariant::NewtypeVariant(t) => {
                        self.ty(self.tag(s, "newtype variant"), t)
                    }
                    DataModelVariant::TupleVariant(ts) => ts
                        .iter()
                        .fold(self.tag(s, "tuple variant"), |s, t| self.ty(s, t)),
                    DataModelVariant::StructVariant(fs) => {
                        fs.iter().fold(self.tag(s, "struct variant"), |s, f| {
                            self.ty(Self::bytes(s, f.name.as_bytes()), f.ty)
                        })
                    }
                }
            }),
            DataModelType::Seq(inner) => self.ty(self.tag(s, "seq"), inner),
            DataModelType::Option(inner) => self.ty(self.tag(s, "option"), inner),
            DataModelType::NewtypeStruct(inner) => self.ty(self.tag(s, "newtype struct"), inner),
            DataModelType::Tuple(items) => items
                .iter()
                .fold(self.tag(s, "tuple"), |s, t| self.ty(s, t)),
            other => self.tag(s, kind_name(other)),
        }
    }

    fn fingerprint(&self, salt: &str, root: &NamedType) -> u64 {
        let s = Self::bytes(0xcbf2_9ce4_8422_2325, salt.as_bytes());
        self.ty(s, root)
    }
}

#[test]
fn the_spec_recipe_computes_both_fingerprints() {
    let recipe = Recipe { tags: spec_tags() };
    assert_eq!(
        recipe.fingerprint(
            FINGERPRINT_SALT,
            <(Envelope<HostToMcu>, Envelope<McuToHost>)>::SCHEMA
        ),
        SCHEMA_FINGERPRINT
    );
    assert_eq!(
        recipe.fingerprint(
            PLANT_LINK_SALT,
            <(Envelope<McuToPlant>, Envelope<PlantToMcu>)>::SCHEMA
        ),
        PLANT_LINK_FINGERPRINT
    );
}

#[test]
fn spec_states_the_stop_ramp_rate_of_the_code() {
    let rate = ankle_protocol::contract::STOP_RAMP_RATE_DEG_S;
    assert!(
        spec().contains(&format!("at **{rate} °/s** (`STOP_RAMP_RATE_DEG_S`)")),
        "SPEC §6.1 must state the stop ramp rate {rate} °/s"
    );
}
