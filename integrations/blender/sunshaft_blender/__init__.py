"""sunshaft for Blender: set up, preview, render and submit underwater god rays.

A panel in Properties > Render > sunshaft. Everything goes through a scene file (the shot,
the camera and the sun keyed per frame, the ocean as an OBJ sequence or sunshaft's FFT ocean)
and the `sunshaft` binary (its path in the add-on's preferences), so a shot set up here renders
the same from the command line: `sunshaft render <folder>/<asset>.toml`.
"""

bl_info = {
    "name": "sunshaft",
    "author": "the sunshaft developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Render > sunshaft",
    "description": "Underwater god rays by beam tracing: preview, render, submit to a farm",
    "category": "Render",
}

import os
import queue
import shutil
import subprocess
import threading
import time

import bpy
from bpy.props import (BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, IntProperty,
                       PointerProperty, StringProperty)

from . import scene_file


class SetupError(Exception):
    """Something the artist must fix; shown as an operator report, never a traceback."""


def _prefs(context):
    addon = context.preferences.addons.get(__package__)
    return addon.preferences if addon else None


def binary(context):
    """The sunshaft executable: the preference, or `sunshaft` on PATH."""
    prefs = _prefs(context)
    path = bpy.path.abspath(prefs.binary) if prefs and prefs.binary else "sunshaft"
    found = shutil.which(path)
    if not found:
        raise SetupError(f"the sunshaft binary '{path}' is not found: set its path in the add-on's preferences")
    return found


def _camera(context):
    s = context.scene.sunshaft
    cam = s.camera or context.scene.camera
    if cam is None or cam.type != "CAMERA":
        raise SetupError("no camera: set the scene's camera or pick one in the sunshaft panel")
    if cam.data.type != "PERSP":
        raise SetupError(f"camera '{cam.name}' is not a perspective camera (sunshaft renders a pinhole)")
    return cam


def _sun(context):
    s = context.scene.sunshaft
    sun = s.sun
    if sun is None:
        suns = [o for o in context.scene.objects if o.type == "LIGHT" and o.data.type == "SUN"]
        sun = suns[0] if suns else None
    if sun is None or sun.type != "LIGHT" or sun.data.type != "SUN":
        raise SetupError("no sun: add a Sun light or pick one in the sunshaft panel")
    return sun


def folder(context):
    s = context.scene.sunshaft
    if not s.folder:
        raise SetupError("no output folder: set one in the sunshaft panel")
    if s.folder.startswith("//") and not bpy.data.filepath:
        raise SetupError(f"the output folder '{s.folder}' is relative to the .blend file: save the file first, or give an absolute folder")
    return bpy.path.abspath(s.folder)


def camera_key(cam, frame, width, height):
    """(frame, position, look_at, up, vertical fov) of `cam` at the current frame, Y-up."""
    m = cam.matrix_world
    position = m.translation
    view = m.to_3x3() @ bpy_vector((0.0, 0.0, -1.0))
    up = m.to_3x3() @ bpy_vector((0.0, 1.0, 0.0))
    d = cam.data
    fov = scene_file.vertical_fov_deg(d.lens, d.sensor_width, d.sensor_height, d.sensor_fit, width, height)
    to_y = scene_file.z_up_to_y_up
    return (frame, to_y(position), to_y(position + view), to_y(up), fov)


def sun_key(sun, frame):
    """(frame, direction the light travels, irradiance) of `sun` at the current frame, Y-up."""
    direction = (sun.matrix_world.to_3x3() @ bpy_vector((0.0, 0.0, -1.0))).normalized()
    if direction.z >= 0.0:
        raise SetupError(f"at frame {frame} the sun '{sun.name}' does not shine down (its -Z axis points up)")
    energy = sun.data.energy
    irradiance = tuple(c * energy for c in sun.data.color)
    return (frame, scene_file.z_up_to_y_up(direction), irradiance)


def bpy_vector(v):
    from mathutils import Vector

    return Vector(v)


def export(context, frames=None, name=None, deep=True):
    """Writes the shot's scene file (and the ocean's OBJ sequence) into the output folder;
    returns the scene file's path. `frames`: (first, last), default the scene's range;
    `name`: the scene file's name (default `<asset>.toml`); `deep`: whether it writes deep
    images (when the panel asks for them)."""
    try:
        return _export(context, frames, name, deep)
    except (OSError, ValueError) as e:
        raise SetupError(f"exporting the shot: {e}") from None


def _export(context, frames, name, deep):
    scene = context.scene
    s = scene.sunshaft
    cam, sun = _camera(context), _sun(context)
    out = folder(context)
    os.makedirs(out, exist_ok=True)
    r = scene.render
    width = max(1, r.resolution_x * r.resolution_percentage // 100)
    height = max(1, r.resolution_y * r.resolution_percentage // 100)
    first, last = frames or (scene.frame_start, scene.frame_end)
    shot = scene_file.Shot()
    shot.units = scene.unit_settings.scale_length if scene.unit_settings.system != "NONE" else 1.0
    shot.frames = (first, last)
    shot.fps = r.fps / r.fps_base
    shot.asset = s.asset
    shot.version = s.version or None
    shot.preview = True
    if s.deep and deep:
        shot.deep_output = "renders/{asset}/v{version:03}/{asset}_deep_v{version:03}.{frame:04}.exr"
    shot.width, shot.height, shot.spp = width, height, s.samples
    shot.water = {"ior": s.ior, "phase_g": s.phase_g, "model": s.model, "sigma_a": tuple(s.sigma_a),
                  "sigma_s": tuple(s.sigma_s), "attenuation": tuple(s.attenuation),
                  "floor_depth": s.floor_depth if s.floor_depth > 0 else None}
    shot.render = {"intersection": s.intersection, "max_iterations": s.max_iterations}
    ocean = None
    if s.ocean_source == "OBJECT":
        ocean = s.ocean_object
        if ocean is None:
            raise SetupError("no ocean object: pick a mesh in the sunshaft panel")
        if ocean.type != "MESH":
            raise SetupError(f"the ocean '{ocean.name}' is not a mesh (it is of type {ocean.type})")
        os.makedirs(os.path.join(out, "ocean"), exist_ok=True)
        shot.surface_obj = f"ocean/{s.asset}.####.obj"
    elif s.ocean_source == "FILES":
        if not s.obj_pattern:
            raise SetupError("no OBJ files: give a pattern such as //ocean/sea.####.obj")
        shot.surface_obj = bpy.path.abspath(s.obj_pattern)
    else:
        shot.ocean = {"resolution": s.fft_resolution, "size": s.fft_size, "wind_speed": s.fft_wind_speed,
                      "tiles": (1, 1)}
    keep = scene.frame_current
    _busy.append(True)
    try:
        for frame in range(first, last + 1):
            scene.frame_set(frame)
            shot.camera_keys.append(camera_key(cam, frame, width, height))
            shot.sun_keys.append(sun_key(sun, frame))
            if ocean is not None:
                depsgraph = context.evaluated_depsgraph_get()
                evaluated = ocean.evaluated_get(depsgraph)
                mesh = evaluated.to_mesh()
                try:
                    mesh.calc_loop_triangles()
                    m = evaluated.matrix_world
                    vertices = [scene_file.z_up_to_y_up(m @ v.co) for v in mesh.vertices]
                    triangles = [tuple(t.vertices) for t in mesh.loop_triangles]
                finally:
                    evaluated.to_mesh_clear()
                if not triangles:
                    raise SetupError(f"the ocean '{ocean.name}' has no faces at frame {frame}")
                scene_file.write_obj(os.path.join(out, "ocean", f"{s.asset}.{frame:04d}.obj"), vertices, triangles)
    finally:
        scene.frame_set(keep)
        _busy.pop()
    path = os.path.join(out, name or f"{s.asset}.toml")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    # The scene file names its files relative to its own folder: from a subfolder (a
    # preview's, a submission's) they are one level up, in the output folder.
    up = os.path.relpath(out, os.path.dirname(path))
    if up != ".":
        shot.output = f"{up}/{shot.output}"
        if shot.deep_output:
            shot.deep_output = f"{up}/{shot.deep_output}"
        if shot.surface_obj and not os.path.isabs(shot.surface_obj):
            shot.surface_obj = f"{up}/{shot.surface_obj}"
    text = shot.to_toml()
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
    os.replace(tmp, path)
    return path


def run(args, cwd):
    """Runs sunshaft to the end; raises SetupError with its message if it fails."""
    done = subprocess.run(args, cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        err = [l for l in done.stderr.splitlines() if "error" in l] or done.stderr.splitlines()[-1:]
        raise SetupError(err[0] if err else f"sunshaft failed ({done.returncode})")
    return done.stdout


def reporting(operator, work):
    """An operator's result: `work()` returns the message to report; a SetupError becomes an
    error report (a message in Blender's UI, never a traceback)."""
    try:
        message = work()
    except SetupError as e:
        operator.report({"ERROR"}, str(e))
        return {"CANCELLED"}
    operator.report({"INFO"}, message)
    return {"FINISHED"}


class SUNSHAFT_OT_export(bpy.types.Operator):
    """Write the shot's scene file and the ocean's OBJ sequence into the output folder"""

    bl_idname = "sunshaft.export"
    bl_label = "Export Shot"

    def execute(self, context):
        return reporting(self, lambda: f"sunshaft: wrote {export(context)}")


def render_preview(context):
    """Renders the current frame at the preview scale and loads it as the image "sunshaft
    preview" (shown in any open image editor); returns what to report."""
    scene = context.scene
    s = scene.sunshaft
    exe = binary(context)
    frame = scene.frame_current
    # A scene file of its own (a farm's tasks may be reading the shot's), without deep images
    # (a preview must not replace a delivered deep frame).
    path = export(context, frames=(frame, frame), name=os.path.join("preview", f"{s.asset}.toml"), deep=False)
    r = scene.render
    w = max(16, int(r.resolution_x * r.resolution_percentage / 100 * s.preview_scale))
    h = max(16, int(r.resolution_y * r.resolution_percentage / 100 * s.preview_scale))
    out = os.path.join(folder(context), "preview", "preview.{frame:04}.exr")
    run([exe, "render", path, f"--frames={frame}", "-o", out, "--force", "-q",
         "--set", f"camera.width={w}", "--set", f"camera.height={h}", "--set", "shot.preview=true"],
        cwd=folder(context))
    png = os.path.join(folder(context), "preview", f"preview.{frame:04d}.png")
    image = bpy.data.images.get("sunshaft preview")
    if image is None:
        image = bpy.data.images.load(png)
        image.name = "sunshaft preview"
    else:
        image.filepath = png
        image.reload()
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "IMAGE_EDITOR":
                area.spaces.active.image = image
    return f"sunshaft: preview of frame {frame} at {w}×{h}"


class SUNSHAFT_OT_preview(bpy.types.Operator):
    """Render the current frame at reduced size and show it"""

    bl_idname = "sunshaft.preview"
    bl_label = "Preview"

    def execute(self, context):
        return reporting(self, lambda: render_preview(context))


# Live preview: the camera's and the sun's matrices when the preview was last rendered, per
# scene; a change re-renders it once nothing has moved for 0.3 s (a drag renders when it
# stops). The preview renders in Blender's thread: it is small (a quarter of the size).
_last_pose = {}
_pending = set()
_last_change = {}
# Set while the add-on itself changes frames (an export steps through the range): those
# updates are not the artist moving anything.
_busy = []


def _pose(context):
    try:
        cam, sun = _camera(context), _sun(context)
    except SetupError:
        return None
    return tuple(round(c, 6) for o in (cam, sun) for row in o.matrix_world for c in row)


def _live_preview(scene_name):
    quiet = time.monotonic() - _last_change.get(scene_name, 0.0)
    if not bpy.app.background and quiet < 0.3:
        return 0.3 - quiet  # still moving: look again then
    _pending.discard(scene_name)
    try:
        render_preview(bpy.context)
    except SetupError as e:
        print(f"sunshaft: live preview: {e}")
    finally:
        # The pose now (the export stepped through frames and back).
        _last_pose[scene_name] = _pose(bpy.context)
    return None


@bpy.app.handlers.persistent
def _on_depsgraph_update(scene, _depsgraph):
    if not scene.sunshaft.live_preview or _busy:
        return
    pose = _pose(bpy.context)
    if pose is None or _last_pose.get(scene.name) == pose:
        return
    _last_pose[scene.name] = pose
    _last_change[scene.name] = time.monotonic()
    if bpy.app.background:
        _live_preview(scene.name)
    elif scene.name not in _pending:
        _pending.add(scene.name)
        bpy.app.timers.register(lambda: _live_preview(scene.name), first_interval=0.3)


class SUNSHAFT_OT_render(bpy.types.Operator):
    """Render the frame range with sunshaft (Esc cancels; frames written so far are kept)"""

    bl_idname = "sunshaft.render"
    bl_label = "Render"

    _process = None
    _timer = None

    def _start(self, context):
        exe = binary(context)
        path = export(context)
        self._frames = context.scene.frame_end - context.scene.frame_start + 1
        self._done = 0
        self._process = subprocess.Popen([exe, "render", path], cwd=folder(context), stdout=subprocess.PIPE,
                                         stderr=subprocess.PIPE, text=True, bufsize=1)
        # The renderer's log lines, read on a thread of their own (a read would block Blender
        # while a frame renders); the modal handler takes them without waiting.
        self._lines = queue.Queue()
        self._out, self._err = [], []

        def pump(stream, keep):
            for line in stream:
                keep.append(line)
                self._lines.put(line)

        self._readers = [threading.Thread(target=pump, args=(self._process.stdout, self._out), daemon=True),
                         threading.Thread(target=pump, args=(self._process.stderr, self._err), daemon=True)]
        for t in self._readers:
            t.start()

    def execute(self, context):
        try:
            self._start(context)
        except SetupError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        if bpy.app.background:
            # No event loop without a UI: render to the end.
            return self._finish()
        context.window_manager.progress_begin(0, self._frames)
        self._timer = context.window_manager.event_timer_add(0.25, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        wm = context.window_manager
        if event.type == "ESC":
            self._process.terminate()
        if event.type != "TIMER" and event.type != "ESC":
            return {"PASS_THROUGH"}
        # One log line per frame on stdout (the renderer's farm log).
        while not self._lines.empty():
            line = self._lines.get_nowait()
            if ": rendered in" in line or ": skipped" in line:
                self._done += 1
                wm.progress_update(self._done)
                context.workspace.status_text_set(f"sunshaft: {self._done}/{self._frames} frames")
        if self._process.poll() is None:
            return {"PASS_THROUGH"}
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        context.workspace.status_text_set(None)
        return self._finish()

    def _finish(self):
        code = self._process.wait()
        for t in self._readers:
            t.join()
        out, err = "".join(self._out), "".join(self._err)
        if code == 0:
            self.report({"INFO"}, "sunshaft: " + (out.strip().splitlines() or ["done"])[-1].removeprefix("sunshaft: "))
            return {"FINISHED"}
        if code in (130, 143):
            again = err.strip().splitlines()[-1].removeprefix("sunshaft: interrupted: ") if err.strip() else ""
            self.report({"WARNING"}, f"sunshaft: render cancelled; the frames written are kept ({again})")
            return {"CANCELLED"}
        lines = [l for l in err.splitlines() if "error" in l] or err.splitlines()[-1:] or [f"exit {code}"]
        self.report({"ERROR"}, lines[0])
        return {"CANCELLED"}


class SUNSHAFT_OT_submit(bpy.types.Operator):
    """Write the shot and submit it to Slurm with `sunshaft farm slurm --submit`"""

    bl_idname = "sunshaft.submit"
    bl_label = "Submit to Slurm"

    def execute(self, context):
        return reporting(self, lambda: submit(context))


def submit(context):
    """Writes a scene file for this submission (its tasks read it while they run, whatever the
    panel does next) and submits it; returns what to report."""
    s = context.scene.sunshaft
    exe = binary(context)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    path = export(context, name=os.path.join("farm", f"{s.asset}_{stamp}.toml"))
    job = os.path.join(folder(context), "farm", f"{s.asset}_{stamp}.slurm.sh")
    out = run([exe, "farm", "slurm", path, "-o", job, "--submit", "--tiles", str(s.tiles)], cwd=folder(context))
    ids = [l.split()[2].rstrip(":") for l in out.splitlines() if l.startswith("slurm job ")]
    return f"sunshaft: submitted Slurm job(s) {', '.join(ids)}"


def _is_camera(_, obj):
    return obj.type == "CAMERA"


def _is_sun(_, obj):
    return obj.type == "LIGHT" and obj.data.type == "SUN"


def _is_mesh(_, obj):
    return obj.type == "MESH"


class SunshaftSettings(bpy.types.PropertyGroup):
    ocean_source: EnumProperty(name="Ocean", items=[
        ("OBJECT", "Mesh Object", "A mesh of this scene (e.g. with an Ocean modifier), exported per frame"),
        ("FILES", "OBJ Files", "Existing OBJ files, a pattern with #### for the frame"),
        ("FFT", "sunshaft Ocean", "sunshaft's own FFT ocean"),
    ], default="OBJECT")
    ocean_object: PointerProperty(name="Ocean Mesh", type=bpy.types.Object, poll=_is_mesh)
    obj_pattern: StringProperty(name="OBJ Files", subtype="FILE_PATH", default="//ocean/sea.####.obj")
    fft_resolution: IntProperty(name="Resolution", default=128, min=8, max=1024)
    fft_size: FloatProperty(name="Size", default=32.0, min=0.1, unit="LENGTH")
    fft_wind_speed: FloatProperty(name="Wind Speed", default=8.0, min=0.1)
    camera: PointerProperty(name="Camera", type=bpy.types.Object, poll=_is_camera,
                            description="Default: the scene's camera")
    sun: PointerProperty(name="Sun", type=bpy.types.Object, poll=_is_sun, description="Default: the first Sun light")
    model: EnumProperty(name="Model", items=[("physical", "Physical", "Fresnel, phase function, exact fluence"),
                                             ("thesis", "Thesis", "The thesis's eq. 3.6, literally")])
    ior: FloatProperty(name="IOR", default=1.33, min=1.0, max=3.0)
    sigma_a: FloatVectorProperty(name="Absorption", default=(0.35, 0.07, 0.03), min=0.0, size=3)
    sigma_s: FloatVectorProperty(name="Scattering", default=(0.04, 0.05, 0.06), min=0.0, size=3)
    phase_g: FloatProperty(name="Anisotropy", default=0.8, min=-0.99, max=0.99)
    attenuation: FloatVectorProperty(name="Attenuation (thesis)", default=(0.0758, 0.02197, 0.0025), min=0.0, size=3)
    floor_depth: FloatProperty(name="Floor Depth", default=0.0, min=0.0, description="0: no floor", unit="LENGTH")
    intersection: EnumProperty(name="Intersection", items=[("exact", "Exact", ""), ("secant", "Secant", "")])
    max_iterations: IntProperty(name="Max Iterations", default=32, min=1, max=1000)
    samples: IntProperty(name="Samples", default=1, min=1, max=64)
    folder: StringProperty(name="Folder", subtype="DIR_PATH", default="//sunshaft/")
    asset: StringProperty(name="Asset", default="shafts")
    version: IntProperty(name="Version", default=0, min=0, description="0: the next free version")
    deep: BoolProperty(name="Deep Images", default=False)
    preview_scale: FloatProperty(name="Preview Scale", default=0.25, min=0.05, max=1.0)
    live_preview: BoolProperty(name="Live Preview", default=False,
                               description="Render the preview again whenever the camera or the sun moves")
    tiles: IntProperty(name="Bands per Frame", default=1, min=1, max=64, description="Farm tasks per frame")


class SunshaftPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__
    binary: StringProperty(name="sunshaft binary", subtype="FILE_PATH", default="sunshaft")

    def draw(self, context):
        self.layout.prop(self, "binary")


class SUNSHAFT_PT_render(bpy.types.Panel):
    bl_label = "sunshaft"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"

    def draw(self, context):
        s = context.scene.sunshaft
        layout = self.layout
        layout.prop(s, "ocean_source")
        if s.ocean_source == "OBJECT":
            layout.prop(s, "ocean_object")
        elif s.ocean_source == "FILES":
            layout.prop(s, "obj_pattern")
        else:
            layout.prop(s, "fft_resolution")
            layout.prop(s, "fft_size")
            layout.prop(s, "fft_wind_speed")
        layout.prop(s, "camera")
        layout.prop(s, "sun")
        col = layout.column(heading="Water")
        for key in ("model", "ior", "sigma_a", "sigma_s", "phase_g", "attenuation", "floor_depth",
                    "intersection", "max_iterations", "samples"):
            col.prop(s, key)
        col = layout.column(heading="Output")
        for key in ("folder", "asset", "version", "deep", "preview_scale", "live_preview", "tiles"):
            col.prop(s, key)
        row = layout.row()
        row.operator("sunshaft.preview")
        row.operator("sunshaft.render")
        row.operator("sunshaft.submit")
        layout.operator("sunshaft.export")


CLASSES = (SunshaftSettings, SunshaftPreferences, SUNSHAFT_OT_export, SUNSHAFT_OT_preview, SUNSHAFT_OT_render,
           SUNSHAFT_OT_submit, SUNSHAFT_PT_render)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.sunshaft = PointerProperty(type=SunshaftSettings)
    bpy.app.handlers.depsgraph_update_post.append(_on_depsgraph_update)


def unregister():
    if _on_depsgraph_update in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(_on_depsgraph_update)
    del bpy.types.Scene.sunshaft
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
