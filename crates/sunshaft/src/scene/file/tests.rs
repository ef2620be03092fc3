use super::*;
use std::path::PathBuf;

const OBJ: &str = "[surface]\nobj = \"sea.obj\"\n";

fn parse(text: &str) -> Result<SceneDesc> {
    parse_scene(text, "scene.toml", Path::new("/scenes"), &[])
}

fn parse_with(text: &str, overrides: &[&str]) -> Result<SceneDesc> {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    parse_scene(text, "scene.toml", Path::new("/scenes"), &overrides)
}

/// The error message of parsing `text`, which must fail.
fn error(text: &str) -> String {
    match parse(text) {
        Ok(d) => panic!("expected an error for {text:?}, got {d:?}"),
        Err(e) => e.to_string(),
    }
}

/// The error of `text` with `key = value` added to `[section]` of a minimal scene.
fn error_at(section: &str, kv: &str) -> String {
    error(&format!("{OBJ}[{section}]\n{kv}\n"))
}

fn assert_close(a: DVec3, b: DVec3) {
    assert!((a - b).length() < 1e-12, "{a} != {b}");
}

#[test]
fn example_scene_is_the_default_scene() {
    let example = parse_scene(EXAMPLE_SCENE, "example.toml", Path::new(""), &[]).unwrap();
    let default = default_scene(&[]).unwrap();
    assert_eq!(example, default);
    assert!(matches!(default.surface, SurfaceDesc::Ocean(_)));
}

#[test]
fn example_scene_documents_every_key() {
    for (path, keys) in ALL_KEYS {
        for key in *keys {
            let documented = EXAMPLE_SCENE.lines().any(|l| {
                let l = l.trim_start_matches(['#', ' ']);
                l.starts_with(&format!("{key} ="))
                    || [format!("[{path}.{key}]"), format!("[{key}]"), format!("[[{path}.{key}]]")]
                        .iter()
                        .any(|h| l == h)
            });
            assert!(documented, "{path}.{key} is not in EXAMPLE_SCENE");
        }
    }
}

#[test]
fn surface_keys_are_the_variants() {
    let variants: Vec<&str> = SURFACE_VARIANTS.iter().map(|v| v.0).collect();
    assert_eq!(variants, SURFACE_KEYS);
}

#[test]
fn minimal_file_gets_all_defaults() {
    let d = parse(OBJ).unwrap();
    let c = &d.camera;
    assert_eq!(c.position, DVec3::new(0.0, -5.0, 8.0));
    assert_eq!(c.look_at, DVec3::new(0.0, 2.0, -2.0));
    assert_eq!(c.up, DVec3::Y);
    assert_eq!((c.vertical_fov_deg, c.width, c.height, c.near, c.spp), (50.0, 960, 540, 0.0, 1));
    let e = 60f64.to_radians();
    assert_close(d.sun.direction, DVec3::new(0.0, -e.sin(), e.cos()));
    assert_eq!(d.sun.irradiance, DVec3::ONE);
    let w = &d.water;
    assert_eq!((w.ior, w.phase_g, w.floor_depth, w.model), (1.33, 0.8, None, Model::Physical));
    assert_eq!(w.sigma_a, DVec3::new(0.35, 0.07, 0.03));
    assert_eq!(w.sigma_s, DVec3::new(0.04, 0.05, 0.06));
    assert_eq!(w.attenuation, DVec3::new(0.0758, 0.02197, 0.0025));
    assert_eq!(d.surface, SurfaceDesc::Obj(PathBuf::from("/scenes/sea.obj")));
    let r = &d.render;
    assert_eq!((r.intersection, r.max_iterations, r.accel, r.threads), (Intersection::Exact, 32, AccelKind::Bvh, 0));
}

#[test]
fn default_waves() {
    // The waves' own defaults, when a scene asks for `[surface.waves]`.
    let d = parse("[surface.waves]\n").unwrap();
    let w = WavesDesc { resolution: 80, size: 40.0, amplitude: 0.15, wavelength: 3.0, seed: 1 };
    assert_eq!(d.surface, SurfaceDesc::Waves(w));
}

#[test]
fn default_scene_is_an_fft_ocean() {
    use crate::surface::ocean::{OceanDesc, Spectrum};
    let d = default_scene(&[]).unwrap();
    let want = OceanDesc {
        resolution: 128,
        size: 32.0,
        spectrum: Spectrum::Phillips,
        wind_speed: 8.0,
        wind_direction_deg: 0.0,
        fetch_km: 100.0,
        gamma: 3.3,
        depth: None,
        choppiness: 0.8,
        small_wave_cutoff: 0.0,
        seed: 1,
        time: 0.0,
        loop_seconds: None,
        tiles: [2, 2],
        amplitude_scale: 1.0,
    };
    assert_eq!(d.surface, SurfaceDesc::Ocean(want.clone()));
    // In a scene file, `[surface.ocean]` alone is one patch: `resolution = 256` means 256².
    let d = parse("[surface.ocean]\nresolution = 256\n").unwrap();
    assert_eq!(d.surface, SurfaceDesc::Ocean(OceanDesc { tiles: [1, 1], resolution: 256, ..want }));
}

#[test]
fn ocean_keys_are_validated_by_name() {
    let cases = [
        ("resolution = 100", "surface.ocean.resolution", "power of two"),
        ("wind_speed = -1.0", "surface.ocean.wind_speed", ""),
        ("size = 0.0", "surface.ocean.size", ""),
        ("gamma = 0.5", "surface.ocean.gamma", ""),
        ("tiles = [0, 2]", "surface.ocean.tiles", ""),
        ("tiles = [2]", "surface.ocean.tiles", "two positive integers"),
        ("spectrum = \"jonswapp\"", "surface.ocean.spectrum", "jonswap"),
        ("wind_sped = 3.0", "surface.ocean.wind_sped", "wind_speed"),
    ];
    for (line, key, words) in cases {
        let text = format!("[surface.ocean]\n{line}\n");
        let msg = parse(&text).expect_err(line).to_string();
        assert!(msg.contains(key) && msg.contains(words), "{line}: {msg}");
    }
    let ok =
        parse("[surface.ocean]\nspectrum = \"jonswap\"\ndepth = 12.0\nloop_seconds = 8.0\ntiles = [3, 1]\n").unwrap();
    let SurfaceDesc::Ocean(o) = ok.surface else { panic!("not an ocean") };
    assert_eq!(
        (o.spectrum, o.depth, o.loop_seconds, o.tiles),
        (crate::surface::ocean::Spectrum::Jonswap, Some(12.0), Some(8.0), [3, 1])
    );
}

#[test]
fn absolute_obj_path_stays() {
    let abs = std::env::temp_dir().join("sea.obj");
    let text = format!("[surface]\nobj = {:?}\n", abs.to_str().unwrap());
    assert_eq!(parse(&text).unwrap().surface, SurfaceDesc::Obj(abs));
}

#[test]
fn load_scene_resolves_against_the_file_folder() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.toml");
    std::fs::write(&path, "[surface]\nobj = \"mesh/sea.obj\"\n[camera]\nwidth = \"wide\"\n").unwrap();
    let e = load_scene(&path, &[]).unwrap_err().to_string();
    assert!(e.starts_with(&format!("{}:4:1: camera.width:", path.display())), "{e}");
    std::fs::write(&path, OBJ).unwrap();
    let d = load_scene(&path, &["surface.obj=other.obj".to_string()]).unwrap();
    assert_eq!(d.surface, SurfaceDesc::Obj(dir.path().join("other.obj")));
    let missing = dir.path().join("missing.toml");
    let e = load_scene(&missing, &[]).unwrap_err();
    assert!(matches!(&e, Error::Io { path, .. } if *path == missing), "{e}");
}

#[test]
fn unknown_keys_suggest_the_closest() {
    let e = error_at("camera", "fovv = 3");
    assert!(e.contains("camera.fovv: unknown key") && e.contains("`vertical_fov_deg`"), "{e}");
    let e = error_at("camera", "fov = 3");
    assert!(e.contains("camera.fov: unknown key") && e.contains("`vertical_fov_deg`"), "{e}");
    let e = error(&format!("{OBJ}[camra]\nwidth = 3\n"));
    assert!(e.contains("scene.toml:3:2: camra: unknown key (did you mean `camera`?)"), "{e}");
    let e = error_at("sun", "elevation = 30");
    assert!(e.contains("sun.elevation: unknown key (did you mean `elevation_deg`?)"), "{e}");
    let e = error("[surface.waves]\nresolutoin = 3\n");
    assert!(e.contains("surface.waves.resolutoin") && e.contains("`resolution`"), "{e}");
    // Nothing close: the valid keys are listed.
    let e = error_at("render", "zzz = 1");
    assert!(e.contains("render.zzz: unknown key") && e.contains("intersection, max_iterations"), "{e}");
    // The right key in the wrong table.
    let e = error_at("camera", "ior = 1.2");
    assert!(e.contains("camera.ior") && e.contains("`water.ior`"), "{e}");
}

#[test]
fn wrong_types_name_the_key() {
    let e = error_at("camera", "width = \"wide\"");
    assert!(e.contains("camera.width: expected a positive integer, found string \"wide\""), "{e}");
    let e = error_at("camera", "width = 9.5");
    assert!(e.contains("camera.width: expected a positive integer"), "{e}");
    let e = error_at("sun", "irradiance = [1, 2]");
    assert!(e.contains("sun.irradiance: ") && e.contains("3 numbers"), "{e}");
    let e = error_at("camera", "position = [1, \"a\", 2]");
    assert!(e.contains("camera.position: expected an array of 3 numbers, found string \"a\" at index 1"), "{e}");
    let e = error_at("water", "model = 3");
    assert!(e.contains("water.model: expected \"physical\" or \"thesis\", found integer 3"), "{e}");
    let e = error(&format!("camera = 3\n{OBJ}"));
    assert!(e.contains("camera: expected a table"), "{e}");
    let e = error("[surface]\nobj = 3\n");
    assert!(e.contains("surface.obj: expected a string"), "{e}");
    let e = error_at("water", "ior = nan");
    assert!(e.contains("water.ior: expected a finite number"), "{e}");
}

#[test]
fn integers_are_accepted_as_floats_and_scalars_as_grey() {
    let text = format!(
        "{OBJ}[camera]\nposition = [1, -2, 3]\nvertical_fov_deg = 40\n\
         [water]\nsigma_s = 0.05\nior = 2\n"
    );
    let d = parse(&text).unwrap();
    assert_eq!(d.camera.position, DVec3::new(1.0, -2.0, 3.0));
    assert_eq!(d.camera.vertical_fov_deg, 40.0);
    assert_eq!(d.water.sigma_s, DVec3::splat(0.05));
    assert_eq!(d.water.ior, 2.0);
}

#[test]
fn out_of_range_values() {
    let cases = [
        ("water", "ior = 0.9", "water.ior: must be >= 1.0 (found 0.9)"),
        ("water", "sigma_a = [0.1, -0.1, 0]", "water.sigma_a: must be >= 0.0 in every channel (found -0.1 in green)"),
        ("water", "sigma_s = -1", "water.sigma_s: must be >= 0.0"),
        ("water", "phase_g = 1", "water.phase_g: must be in (-1.0, 1.0) (found 1.0)"),
        ("water", "phase_g = -1.0", "water.phase_g: must be in (-1.0, 1.0)"),
        ("water", "floor_depth = 0", "water.floor_depth: must be > 0.0"),
        ("sun", "direction = [0, 1, 0]", "sun.direction: must point down (y < 0)"),
        ("sun", "direction = [1, 0, 0]", "sun.direction: must point down (y < 0)"),
        ("sun", "direction = [0, 0, 0]", "sun.direction: must not be zero"),
        ("sun", "elevation_deg = 0", "sun.elevation_deg: must be in (0.0, 90.0]"),
        ("sun", "elevation_deg = 91", "sun.elevation_deg: must be in (0.0, 90.0]"),
        ("sun", "irradiance = [1, 1, -1]", "sun.irradiance: must be >= 0.0 in every channel (found -1.0 in blue)"),
        ("camera", "vertical_fov_deg = 0", "camera.vertical_fov_deg: must be in (0.0, 180.0) (found 0.0)"),
        ("camera", "vertical_fov_deg = 180", "camera.vertical_fov_deg: must be in (0.0, 180.0) (found 180.0)"),
        ("camera", "width = 0", "camera.width: must be in [1, 65536] (found 0)"),
        ("camera", "height = 65537", "camera.height: must be in [1, 65536] (found 65537)"),
        ("camera", "spp = 0", "camera.spp: must be >= 1 (found 0)"),
        ("camera", "spp = -3", "camera.spp: must be >= 1 (found -3)"),
        ("camera", "near = -1", "camera.near: must be >= 0.0"),
        ("camera", "look_at = [0, -5, 8]", "camera.look_at: must differ from `camera.position`"),
        ("camera", "up = [0, 0, -2]\nlook_at = [0, -5, -1]", "camera.up: must not be parallel"),
        ("camera", "up = [0, 0, 0]", "camera.up: must not be zero"),
        ("surface.waves", "resolution = 1", "surface.waves.resolution: must be in [2, 8193] (found 1)"),
        ("surface.waves", "size = 0", "surface.waves.size: must be > 0.0"),
        ("surface.waves", "seed = -1", "surface.waves.seed: must be >= 0 (found -1)"),
        ("render", "max_iterations = 0", "render.max_iterations: must be in [1, 1000] (found 0)"),
        ("render", "threads = -1", "render.threads: must be in [0, 4096] (found -1)"),
    ];
    for (section, kv, want) in cases {
        // `surface.waves` cases replace the obj surface.
        let e = if section == "surface.waves" { error(&format!("[{section}]\n{kv}\n")) } else { error_at(section, kv) };
        assert!(e.contains(want), "{kv}: got {e:?}, want {want:?}");
    }
}

#[test]
fn enum_values() {
    let e = error_at("water", "model = \"phsyical\"");
    assert!(e.contains("water.model: expected \"physical\" or \"thesis\", found string \"phsyical\""), "{e}");
    assert!(e.contains("did you mean \"physical\""), "{e}");
    let e = error_at("render", "accel = \"bhv\"");
    let want = "render.accel: expected \"bvh\" or \"none\", found string \"bhv\"";
    assert!(e.contains(want) && e.ends_with("(did you mean \"bvh\"?)"), "{e}");
    let text = format!("{OBJ}[water]\nmodel = \"thesis\"\n[render]\nintersection = \"secant\"\naccel = \"none\"\n");
    let d = parse(&text).unwrap();
    assert_eq!(
        (d.water.model, d.render.intersection, d.render.accel),
        (Model::Thesis, Intersection::Secant, AccelKind::None)
    );
}

#[test]
fn sun_angles_give_the_documented_direction() {
    let dir = |kv: &str| parse(&format!("{OBJ}[sun]\n{kv}\n")).unwrap().sun.direction;
    assert_close(dir("elevation_deg = 90"), DVec3::new(0.0, -1.0, 0.0));
    let s60 = 60f64.to_radians();
    assert_close(dir("elevation_deg = 60\nazimuth_deg = 0"), DVec3::new(0.0, -s60.sin(), s60.cos()));
    // Azimuth 90: the sun toward +x, so the light travels toward -x.
    let s30 = 30f64.to_radians();
    assert_close(dir("elevation_deg = 30\nazimuth_deg = 90"), DVec3::new(-s30.cos(), -s30.sin(), 0.0));
    assert_close(dir("elevation_deg = 30\nazimuth_deg = 450"), DVec3::new(-s30.cos(), -s30.sin(), 0.0));
    // `direction` is normalised.
    assert_close(dir("direction = [0, -2, 0]"), DVec3::new(0.0, -1.0, 0.0));
    let e = error_at("sun", "direction = [0, -1, 0]\nelevation_deg = 30");
    assert!(e.contains("sun.direction: give either"), "{e}");
    let e = error_at("sun", "direction = [0, -1, 0]\nazimuth_deg = 30");
    assert!(e.contains("sun.direction: give either"), "{e}");
}

#[test]
fn exactly_one_surface() {
    let e = error("[camera]\nwidth = 3\n");
    assert!(e.contains("scene.toml: surface: no surface") && e.contains("[surface.waves]"), "{e}");
    let e = error("[surface]\n");
    assert!(e.contains("surface: no surface"), "{e}");
    let e = error(&format!("{OBJ}[surface.waves]\n"));
    assert!(e.contains("surface: give exactly one surface"), "{e}");
    let e = error("[surface]\nobj = \"\"\n");
    assert!(e.contains("surface.obj: must not be empty"), "{e}");
    let e = error("[surface]\nmesh = \"a.obj\"\n");
    assert!(e.contains("surface.mesh: unknown key"), "{e}");
}

#[test]
fn overrides() {
    let sets = [
        "camera.width=320",
        "water.model=thesis",
        "sun.irradiance=[1,0.9,0.8]",
        "render.accel=none",
        " camera.near = 0.5 ",
        "water.sigma_s=0.1",
    ];
    let d = parse_with(OBJ, &sets).unwrap();
    assert_eq!(d.camera.width, 320);
    assert_eq!(d.camera.near, 0.5);
    assert_eq!(d.water.model, Model::Thesis);
    assert_eq!(d.water.sigma_s, DVec3::splat(0.1));
    assert_eq!(d.sun.irradiance, DVec3::new(1.0, 0.9, 0.8));
    assert_eq!(d.render.accel, AccelKind::None);
    // Quoted strings work too; later overrides win.
    let d = parse_with(OBJ, &["water.model=\"thesis\"", "camera.width=1", "camera.width=2"]).unwrap();
    assert_eq!((d.water.model, d.camera.width), (Model::Thesis, 2));
    // Overrides create tables: the default scene's waves, and a fresh file's.
    let d = default_scene(&["surface.waves.resolution=64".to_string()]).unwrap();
    assert!(matches!(d.surface, SurfaceDesc::Waves(WavesDesc { resolution: 64, .. })));
    let d = parse_with("", &["surface.waves.resolution=64"]).unwrap();
    assert!(matches!(d.surface, SurfaceDesc::Waves(WavesDesc { resolution: 64, .. })));
    // On the default scene, another surface variant replaces the default waves.
    let d = default_scene(&["surface.obj=sea.obj".to_string()]).unwrap();
    assert_eq!(d.surface, SurfaceDesc::Obj(PathBuf::from("sea.obj")));
    let sets = ["surface.obj=sea.obj".to_string(), "surface.objj=1".to_string()];
    let e = default_scene(&sets).unwrap_err().to_string();
    assert!(e.starts_with("--set surface.objj=1: surface.objj: unknown key"), "{e}");
    // A bare-string obj path resolves against the base dir.
    let d = parse_with("", &["surface.obj=waves/sea.obj"]).unwrap();
    assert_eq!(d.surface, SurfaceDesc::Obj(PathBuf::from("/scenes/waves/sea.obj")));
}

#[test]
fn override_errors() {
    let err = |sets: &[&str]| parse_with(OBJ, sets).unwrap_err().to_string();
    let e = err(&["camera.width"]);
    assert!(e.starts_with("--set camera.width: no `=`"), "{e}");
    let e = err(&["=3"]);
    assert!(e.starts_with("--set =3: empty key"), "{e}");
    let e = err(&["camera..width=3"]);
    assert!(e.starts_with("--set camera..width=3: empty key component"), "{e}");
    let e = parse_with(&format!("{OBJ}[camera]\nwidth = 960\n"), &["camera.width.x=3"]);
    let e = e.unwrap_err().to_string();
    let want = "cannot set `camera.width.x`: `camera.width` is integer 960, not a table";
    assert!(e.starts_with(&format!("--set camera.width.x=3: {want}")), "{e}");
    // An override that makes a table where the file had nothing: reported at --set.
    let e = err(&["camera.width.x=3"]);
    assert!(e.starts_with("--set camera.width.x=3: camera.width: expected a positive integer, found a table"), "{e}");
    // Keys written by --set are validated like the file's, and reported as from --set.
    let e = err(&["camera.fovv=3"]);
    assert!(e.starts_with("--set camera.fovv=3: camera.fovv: unknown key (did you mean `vertical_fov_deg`?)"), "{e}");
    let e = err(&["camera.width=wide"]);
    let want = "--set camera.width=wide: camera.width: expected a positive integer, found string \"wide\"";
    assert!(e.starts_with(want), "{e}");
    let e = err(&["surface.waves.resolution=64"]);
    assert!(e.starts_with("--set surface.waves.resolution=64: surface: give exactly one surface"), "{e}");
    // Of several overrides, the one that wrote the key is named.
    let e = err(&["camera.height=3", "camera.width=0", "render.threads=1"]);
    assert!(e.starts_with("--set camera.width=0: camera.width: must be in [1, 65536]"), "{e}");
    let e = err(&["camera.width=3", "camera.width=0"]);
    assert!(e.starts_with("--set camera.width=0: camera.width:"), "{e}");
    // A key from the file is still reported at the file.
    let e = parse_with(&format!("{OBJ}[camera]\nwidth = 0\n"), &["camera.height=3"]).unwrap_err().to_string();
    assert!(e.starts_with("scene.toml:4:1: camera.width:"), "{e}");
}

#[test]
fn override_values_are_toml_or_plain_strings() {
    assert_eq!(override_value("320"), Value::Integer(320));
    assert_eq!(override_value("0.5"), Value::Float(0.5));
    assert_eq!(override_value("thesis"), Value::String("thesis".into()));
    assert_eq!(override_value("\"a b\""), Value::String("a b".into()));
    assert_eq!(override_value("sea.obj"), Value::String("sea.obj".into()));
    // Text that would smuggle in another key is a plain string.
    assert_eq!(override_value("1\nw = 2"), Value::String("1\nw = 2".into()));
    assert!(matches!(override_value("[1, 2, 3]"), Value::Array(a) if a.len() == 3));
}

#[test]
fn syntax_errors_report_the_line() {
    let e = error("[camera]\nwidth = 3\nheight = = 4\n");
    assert!(e.starts_with("scene.toml:3:10: <syntax>:"), "{e}");
    let e = error("[camera]\nwidth = 3\nwidth = 4\n");
    assert!(e.starts_with("scene.toml:3:1: <syntax>:"), "{e}");
    let e = error("[camera]\n  ünï = = 1\n");
    assert!(e.starts_with("scene.toml:2:9: <syntax>:"), "{e}");
}
