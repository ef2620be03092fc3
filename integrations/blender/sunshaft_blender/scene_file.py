"""Writing sunshaft scene files (TOML) from a DCC: plain Python, no bpy, so that the Blender
add-on and the Maya script write the same format.

A scene file is what the renderer reads (`sunshaft scene --example` prints every key); a shot
set up in a DCC renders the same from the command line: `sunshaft render shot.toml`.
Coordinates given here are already sunshaft's: y up, lengths in the scene's `units`.
"""

import math


def z_up_to_y_up(v):
    """A point or direction from a Z-up DCC (Blender: x right, y forward, z up) to sunshaft's
    Y-up frame: (x, y, z) -> (x, z, -y), a rotation of -90 degrees about x."""
    x, y, z = v
    return (x, z, -y)


def vertical_fov_deg(lens_mm, sensor_width_mm, sensor_height_mm, sensor_fit, width, height):
    """The vertical field of view (degrees, full angle) of a pinhole camera as Blender frames it:
    with fit AUTO the sensor width spans the image's larger side, with HORIZONTAL its width,
    with VERTICAL the sensor height spans the image's height."""
    if sensor_fit == "AUTO":
        sensor_fit = "HORIZONTAL" if width >= height else "VERTICAL_WIDTH"
    if sensor_fit == "HORIZONTAL":
        half_h = math.atan(sensor_width_mm / (2.0 * lens_mm))
        return math.degrees(2.0 * math.atan(math.tan(half_h) * height / width))
    sensor = sensor_width_mm if sensor_fit == "VERTICAL_WIDTH" else sensor_height_mm
    return math.degrees(2.0 * math.atan(sensor / (2.0 * lens_mm)))


def _number(x):
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"not a finite number: {x}")
    return repr(x)


def _vec(v):
    return "[" + ", ".join(_number(c) for c in v) + "]"


def _string(s):
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"') + '"'


class Shot:
    """Everything a scene file of a shot says, filled by the DCC side, then written by
    `to_toml()`. Lengths in metres (`units` converts), directions unit or any length."""

    def __init__(self):
        self.units = 1.0  # metres per scene unit
        self.frames = (1, 1)  # first, last (inclusive)
        self.fps = 24.0
        self.asset = "shafts"
        self.version = None  # None: "next"
        self.output = "renders/{asset}/v{version:03}/{asset}_v{version:03}.{frame:04}.exr"
        self.deep_output = None
        self.preview = True
        self.width, self.height = 960, 540
        self.spp = 1
        self.camera_keys = []  # (frame, position, look_at, up, vertical_fov_deg)
        self.sun_keys = []  # (frame, direction, irradiance)
        self.surface_obj = None  # an OBJ path or pattern with ####, relative to the scene file
        self.ocean = None  # dict of [surface.ocean] keys, instead of an OBJ
        self.water = {}  # [water] keys: ior, sigma_a, sigma_s, phase_g, model, attenuation, floor_depth
        self.render = {}  # [render] keys: intersection, max_iterations

    def to_toml(self):
        if not self.camera_keys:
            raise ValueError("no camera keys")
        if not self.sun_keys:
            raise ValueError("no sun keys")
        if (self.surface_obj is None) == (self.ocean is None):
            raise ValueError("give exactly one surface: an OBJ sequence or the FFT ocean")
        first, last = self.frames
        lines = ["# Written by the sunshaft DCC integration; `sunshaft render THIS.toml` renders it.",
                 f"units = {_number(self.units)}", "", "[shot]",
                 f'frames = "{first}-{last}"' if last > first else f'frames = "{first}"',
                 f"fps = {_number(self.fps)}", f"asset = {_string(self.asset)}",
                 f"version = {self.version}" if self.version else 'version = "next"',
                 f"output = {_string(self.output)}", f"preview = {'true' if self.preview else 'false'}"]
        if self.deep_output:
            lines.append(f"deep_output = {_string(self.deep_output)}")
        # The camera of the first key is the rest pose; the keys animate it.
        _, pos, look, up, fov = self.camera_keys[0]
        lines += ["", "[camera]", f"width = {int(self.width)}", f"height = {int(self.height)}",
                  f"spp = {int(self.spp)}", f"position = {_vec(pos)}", f"look_at = {_vec(look)}",
                  f"up = {_vec(up)}", f"vertical_fov_deg = {_number(fov)}"]
        for frame, pos, look, up, fov in self.camera_keys:
            lines += ["", "[[camera.keys]]", f"frame = {int(frame)}", f"position = {_vec(pos)}",
                      f"look_at = {_vec(look)}", f"up = {_vec(up)}", f"vertical_fov_deg = {_number(fov)}"]
        _, direction, irradiance = self.sun_keys[0]
        lines += ["", "[sun]", f"direction = {_vec(direction)}", f"irradiance = {_vec(irradiance)}"]
        for frame, direction, irradiance in self.sun_keys:
            lines += ["", "[[sun.keys]]", f"frame = {int(frame)}", f"direction = {_vec(direction)}",
                      f"irradiance = {_vec(irradiance)}"]
        lines += ["", "[water]"]
        for key in ("ior", "phase_g", "floor_depth"):
            if self.water.get(key) is not None:
                lines.append(f"{key} = {_number(self.water[key])}")
        for key in ("sigma_a", "sigma_s", "attenuation"):
            if self.water.get(key) is not None:
                lines.append(f"{key} = {_vec(self.water[key])}")
        if self.water.get("model"):
            lines.append(f"model = {_string(self.water['model'])}")
        lines += ["", "[render]"]
        if self.render.get("intersection"):
            lines.append(f"intersection = {_string(self.render['intersection'])}")
        if self.render.get("max_iterations"):
            lines.append(f"max_iterations = {int(self.render['max_iterations'])}")
        if self.surface_obj is not None:
            lines += ["", "[surface]", f"obj = {_string(self.surface_obj)}"]
        else:
            lines += ["", "[surface.ocean]"]
            for key, value in self.ocean.items():
                if isinstance(value, str):
                    lines.append(f"{key} = {_string(value)}")
                elif isinstance(value, int):
                    lines.append(f"{key} = {value}")
                elif isinstance(value, (tuple, list)):
                    lines.append(f"{key} = [{', '.join(str(int(v)) for v in value)}]")
                else:
                    lines.append(f"{key} = {_number(value)}")
        return "\n".join(lines) + "\n"


def write_obj(path, vertices, triangles):
    """An OBJ file of `vertices` (sunshaft coordinates) and `triangles` (0-based index
    triples), written under a temporary name and renamed (never a half-written file)."""
    import os

    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="ascii") as f:
        f.write("# sunshaft ocean frame\n")
        for v in vertices:
            f.write("v %r %r %r\n" % (float(v[0]), float(v[1]), float(v[2])))
        for a, b, c in triangles:
            f.write("f %d %d %d\n" % (a + 1, b + 1, c + 1))
    os.replace(tmp, path)
