"""Run by tests/blender_addon.rs in Debian's Blender, headless:
    blender -b --factory-startup --python tests/blender/addon_test.py -- REPO OUT SUNSHAFT
Installs the add-on from a zip, builds a scene (an Ocean-modifier mesh, an animated camera and
sun), exports 3 frames and checks the scene file against Blender's own matrices, runs Preview
and Render through the real binary, and checks that bad setups are reported, not raised.
Writes OUT/result.json; any failed check raises (Blender then exits non-zero)."""

import json
import math
import os
import sys
import tomllib
import zipfile

import bpy
from mathutils import Vector

repo, out, sunshaft = sys.argv[sys.argv.index("--") + 1:]
result = {"checks": []}


def check(ok, what):
    if not ok:
        raise AssertionError(what)
    result["checks"].append(what)


def y_up(v):
    return (v[0], v[2], -v[1])


def close(a, b, tol=1e-6):
    return all(abs(x - y) <= tol * max(1.0, abs(y)) for x, y in zip(a, b))


# Install the add-on as a user would: from its zip.
archive = os.path.join(out, "sunshaft_blender.zip")
source = os.path.join(repo, "integrations", "blender", "sunshaft_blender")
with zipfile.ZipFile(archive, "w") as z:
    for name in sorted(os.listdir(source)):
        if name.endswith(".py"):
            z.write(os.path.join(source, name), f"sunshaft_blender/{name}")
bpy.ops.preferences.addon_install(filepath=archive)
bpy.ops.preferences.addon_enable(module="sunshaft_blender")
prefs = bpy.context.preferences.addons["sunshaft_blender"].preferences
prefs.binary = sunshaft
check(hasattr(bpy.ops.sunshaft, "preview") and hasattr(bpy.types, "SUNSHAFT_PT_render"), "add-on registered")

# The scene: nothing of the factory scene, an ocean, a camera 5 m down looking up, a sun.
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 3
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 96, 54, 100
bpy.ops.mesh.primitive_plane_add(size=2.0, location=(0.0, 0.0, 0.0))
ocean = bpy.context.active_object
mod = ocean.modifiers.new("Ocean", "OCEAN")
mod.resolution = 6
mod.spatial_size = 24
mod.wave_scale = 0.5
mod.time = 1.0
mod.keyframe_insert("time", frame=1)
mod.time = 1.5
mod.keyframe_insert("time", frame=3)
cam_data = bpy.data.cameras.new("cam")
cam = bpy.data.objects.new("cam", cam_data)
scene.collection.objects.link(cam)
scene.camera = cam
for frame, location in ((1, (0.0, -8.0, -5.0)), (3, (1.0, -7.0, -4.5))):
    cam.location = location
    view = Vector((0.0, 2.0, 2.0)) - Vector(location)
    cam.rotation_euler = view.to_track_quat("-Z", "Y").to_euler()
    cam.keyframe_insert("location", frame=frame)
    cam.keyframe_insert("rotation_euler", frame=frame)
sun_data = bpy.data.lights.new("sun", "SUN")
sun_data.energy = 2.0
sun = bpy.data.objects.new("sun", sun_data)
scene.collection.objects.link(sun)
for frame, direction in ((1, (0.0, -0.5, -0.866)), (3, (0.2, -0.4, -0.9))):
    sun.rotation_euler = Vector(direction).to_track_quat("-Z", "Y").to_euler()
    sun.keyframe_insert("rotation_euler", frame=frame)
s = scene.sunshaft
s.ocean_object = ocean
s.folder = os.path.join(out, "shot") + os.sep
s.asset = "reef"
s.version = 1

# Export: the scene file says what Blender's matrices say, in Y-up.
check(bpy.ops.sunshaft.export() == {"FINISHED"}, "export finished")
path = os.path.join(out, "shot", "reef.toml")
with open(path, "rb") as f:
    toml = tomllib.load(f)
check(toml["shot"]["frames"] == "1-3" and toml["camera"]["width"] == 96, "frames and resolution")
keys, suns = toml["camera"]["keys"], toml["sun"]["keys"]
check(len(keys) == 3 and len(suns) == 3, "a camera key and a sun key per frame")
for frame in (1, 2, 3):
    scene.frame_set(frame)
    m = cam.matrix_world
    key = keys[frame - 1]
    check(key["frame"] == frame, f"camera key {frame}")
    check(close(key["position"], y_up(m.translation)), f"camera position at frame {frame}")
    view = [a - b for a, b in zip(key["look_at"], key["position"])]
    check(close(view, y_up(m.to_3x3() @ Vector((0, 0, -1)))), f"camera view at frame {frame}")
    check(close(key["up"], y_up(m.to_3x3() @ Vector((0, 1, 0)))), f"camera up at frame {frame}")
    fov = math.degrees(2 * math.atan(math.tan(cam_data.angle_x / 2) * 54 / 96))
    # (Blender keeps angle_x in float32.)
    check(abs(key["vertical_fov_deg"] - fov) < 1e-4, f"vertical fov at frame {frame}")
    d = (sun.matrix_world.to_3x3() @ Vector((0, 0, -1))).normalized()
    check(close(suns[frame - 1]["direction"], y_up(d)), f"sun direction at frame {frame}")
    check(close(suns[frame - 1]["irradiance"], [2.0, 2.0, 2.0]), f"sun irradiance at frame {frame}")
    obj = os.path.join(out, "shot", "ocean", f"reef.{frame:04d}.obj")
    evaluated = ocean.evaluated_get(bpy.context.evaluated_depsgraph_get())
    mesh = evaluated.to_mesh()
    first = y_up(evaluated.matrix_world @ mesh.vertices[0].co)
    count = len(mesh.vertices)
    evaluated.to_mesh_clear()
    with open(obj) as f:
        vs = [l.split()[1:] for l in f if l.startswith("v ")]
    check(len(vs) == count and close([float(c) for c in vs[0]], first), f"OBJ of frame {frame}")
check(toml["surface"]["obj"] == "ocean/reef.####.obj", "the OBJ sequence's pattern")
# sunshaft's own FFT ocean instead of the mesh: a [surface.ocean] table, then the mesh again.
s.ocean_source = "FFT"
s.fft_resolution = 32
check(bpy.ops.sunshaft.export() == {"FINISHED"}, "export with the FFT ocean")
with open(path, "rb") as f:
    fft = tomllib.load(f)["surface"]
check("obj" not in fft and fft["ocean"]["resolution"] == 32 and fft["ocean"]["tiles"] == [1, 1], "the FFT ocean")
s.ocean_source = "OBJECT"
check(bpy.ops.sunshaft.export() == {"FINISHED"}, "export with the mesh again")

# Preview (the current frame at a quarter size) and Render (the range) through the binary.
scene.frame_set(2)
check(bpy.ops.sunshaft.preview() == {"FINISHED"}, "preview finished")
png = os.path.join(out, "shot", "preview", "preview.0002.png")
with open(path, "rb") as f:
    check(len(tomllib.load(f)["camera"]["keys"]) == 3, "the preview left the shot's scene file alone")
check(os.path.getsize(png) > 0 and bpy.data.images["sunshaft preview"].size[0] == 24, "preview image")
# Live preview: moving the camera renders the preview again.
os.remove(png)
s.live_preview = True
cam.location.x += 0.5
bpy.context.view_layer.update()
check(os.path.exists(png), "live preview after the camera moved")
s.live_preview = False
cam.location.x -= 0.5
bpy.context.view_layer.update()
check(bpy.ops.sunshaft.render() == {"FINISHED"}, "render finished")
for frame in (1, 2, 3):
    exr = os.path.join(out, "shot", "renders", "reef", "v001", f"reef_v001.{frame:04d}.exr")
    check(os.path.getsize(exr) > 0, f"frame {frame} rendered")


def reported(operator, words):
    """The operator fails with a report (Blender raises it as RuntimeError to a script; in the UI
    it is a message), never an exception from inside the add-on."""
    try:
        operator()
    except RuntimeError as e:
        text = str(e)
        check("Traceback" not in text and all(w in text for w in words), f"reported: {words} in {text!r}")
        return
    raise AssertionError(f"no report for {words}")


# Submit to the real Slurm the Rust side started (SLURM_CONF set), as version 2: the farm
# renders the frames; the Rust side waits for the queue and checks them.
if os.environ.get("SLURM_CONF"):
    s.version = 2
    check(bpy.ops.sunshaft.submit() == {"FINISHED"}, "submitted to Slurm")
    s.version = 1
    result["submitted"] = True

# An output folder relative to a .blend file that was never saved.
keep_folder = s.folder
s.folder = "//sunshaft/"
reported(bpy.ops.sunshaft.export, ["save the file first"])
s.folder = keep_folder

# Submit where no Slurm is reachable: the farm command's error, reported.
path_before = os.environ["PATH"]
os.environ["PATH"] = os.path.join(out, "empty")
reported(bpy.ops.sunshaft.submit, ["scontrol"])
os.environ["PATH"] = path_before
empty = bpy.data.objects.new("not a mesh", None)
scene.collection.objects.link(empty)
s.ocean_object = empty
reported(bpy.ops.sunshaft.export, ["not a mesh"])
s.ocean_object = ocean
scene.camera = None
reported(bpy.ops.sunshaft.export, ["no camera"])
scene.camera = cam
bpy.data.objects.remove(sun)
reported(bpy.ops.sunshaft.export, ["no sun"])
prefs.binary = os.path.join(out, "no-such-sunshaft")
reported(bpy.ops.sunshaft.preview, ["not found"])

result["ok"] = True
with open(os.path.join(out, "result.json"), "w") as f:
    json.dump(result, f, indent=1)
