//! Deep OpenEXR files: an image or an error, and never an allocation the file cannot back.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sunshaft::output::deep::parse_deep(data);
});
