//! The plant link's golden vectors (`protocol/vectors/{mcu_to_plant,
//! plant_to_mcu}.json`) against the code, both directions, every variant.

use std::collections::BTreeSet;

use ankle_protocol::plant_link::{
    McuToPlant, PLANT_LINK_MAX_FRAME_LEN, PlantToMcu, samples::mcu_to_plant_samples,
    samples::plant_to_mcu_samples,
};
use ankle_protocol::{Envelope, decode_frame, encode_frame};
use serde::{Serialize, de::DeserializeOwned};
use serde_json::Value;

const TO_PLANT: &str = include_str!("../vectors/mcu_to_plant.json");
const TO_MCU: &str = include_str!("../vectors/plant_to_mcu.json");
const HINT: &str = "regenerate: cargo run -p ankle-protocol --example gen_vectors --features std";

fn load(text: &str) -> Vec<Value> {
    serde_json::from_str(text).expect("vector file is JSON")
}

fn check<M>(vectors: &[Value], samples: &[(&str, M)], kind: impl Fn(&M) -> &'static str)
where
    M: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug,
{
    assert_eq!(vectors.len(), samples.len(), "{HINT}");
    for (v, (name, sample)) in vectors.iter().zip(samples) {
        assert_eq!(v["name"], *name, "{HINT}");
        let frame_hex = v["frame_hex"].as_str().expect("frame_hex");
        let mut frame = hex::decode(frame_hex).expect("hex");
        assert!(
            frame.len() <= PLANT_LINK_MAX_FRAME_LEN,
            "{name}: {} bytes",
            frame.len()
        );
        let seq = u32::try_from(v["seq"].as_u64().expect("seq")).expect("u32");
        let decoded: Envelope<M> = decode_frame(&mut frame).expect("decodes");
        assert_eq!(decoded.seq, seq, "{name}");
        assert_eq!(&decoded.msg, sample, "{name}: {HINT}");
        let from_json: M = serde_json::from_value(v["message"].clone()).expect("message");
        assert_eq!(&from_json, sample, "{name}");
        assert_eq!(v["kind"], kind(sample), "{name}");
        let mut buf = [0u8; PLANT_LINK_MAX_FRAME_LEN];
        let encoded = encode_frame(
            &Envelope {
                seq,
                msg: from_json,
            },
            &mut buf,
        )
        .expect("encodes");
        assert_eq!(hex::encode(encoded), frame_hex, "{name}: encoding differs");
    }
}

#[test]
fn mcu_to_plant_vectors_match_the_code() {
    check(&load(TO_PLANT), &mcu_to_plant_samples(), McuToPlant::kind);
}

#[test]
fn plant_to_mcu_vectors_match_the_code() {
    check(&load(TO_MCU), &plant_to_mcu_samples(), PlantToMcu::kind);
}

#[test]
fn every_variant_has_a_vector() {
    let kinds = |text: &str| -> BTreeSet<String> {
        load(text)
            .iter()
            .map(|v| v["kind"].as_str().expect("kind").to_owned())
            .collect()
    };
    let to_plant: BTreeSet<String> = [
        "Boot",
        "Sense",
        "Actuate",
        "RunStarted",
        "RunEnded",
        "Trace",
        "Emulator",
    ]
    .map(String::from)
    .into();
    let to_mcu: BTreeSet<String> = [
        "Booted", "Sensors", "Wait", "Advanced", "Done", "Refused", "Report",
    ]
    .map(String::from)
    .into();
    assert_eq!(kinds(TO_PLANT), to_plant);
    assert_eq!(kinds(TO_MCU), to_mcu);
}
