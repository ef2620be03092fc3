//! Nuke .chan cameras, in every rotation order and in centimetres.
#![no_main]
use libfuzzer_sys::fuzz_target;
use sunshaft::shot::chan::{RotationOrder, parse_chan};

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let order = RotationOrder::parse(RotationOrder::NAMES[data.len() % 6]).expect("a valid order");
    let _ = parse_chan(&text, std::path::Path::new("fuzz.chan"), order, 0.01);
});
