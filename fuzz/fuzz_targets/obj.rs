//! OBJ text: a mesh or an error naming the line.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sunshaft::surface::obj::parse_obj(&String::from_utf8_lossy(data), std::path::Path::new("fuzz.obj"));
});
