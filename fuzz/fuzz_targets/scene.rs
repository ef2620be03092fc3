//! Scene files (and a `--set` override made of the input's first line): `Ok` or a typed error.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let _ = sunshaft::scene::file::parse_scene(&text, "fuzz.toml", std::path::Path::new("/fuzz"), &[]);
    if let Some(line) = text.lines().next() {
        let _ = sunshaft::scene::file::default_scene(&[line.to_string()]);
    }
});
