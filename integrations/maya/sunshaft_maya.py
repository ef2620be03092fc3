"""sunshaft for Maya: export a shot (camera and directional light per frame, the ocean mesh as
an OBJ sequence, resolution and frame range from the render settings) as a sunshaft scene
file, which `sunshaft render SHOT.toml` renders. Written with the Blender add-on's scene-file
writer (integrations/blender/sunshaft_blender/scene_file.py, which imports nothing of
Blender), so both write the same format.

UNTESTED: Maya cannot run in this project's CI (see README.md beside this file).

    import sunshaft_maya
    sunshaft_maya.export_shot("oceanShape", "renderCam", "sunLight", "/shows/reef/sunshaft", asset="reef")
"""

import importlib.util
import os

from maya import cmds

_here = os.path.dirname(os.path.abspath(__file__))
_spec = importlib.util.spec_from_file_location(
    "sunshaft_scene_file", os.path.join(_here, "..", "blender", "sunshaft_blender", "scene_file.py"))
scene_file = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scene_file)

# Maya's linear units in metres (sunshaft's `units`).
_METRES = {"mm": 0.001, "cm": 0.01, "m": 1.0, "km": 1000.0, "in": 0.0254, "ft": 0.3048, "yd": 0.9144}


# Maya's named time units in frames per second; others are written "24fps", "23.976fps".
_FPS = {"game": 15.0, "film": 24.0, "pal": 25.0, "ntsc": 30.0, "show": 48.0, "palf": 50.0, "ntscf": 60.0}


def _fps(unit):
    return _FPS[unit] if unit in _FPS else float(unit.removesuffix("fps"))


def _axes(node):
    """World position, -Z (view) and +Y (up) axes of a transform (Maya is Y-up, as sunshaft)."""
    m = cmds.xform(node, q=True, worldSpace=True, matrix=True)
    x, y, z, t = m[0:3], m[4:7], m[8:11], m[12:15]
    return tuple(t), tuple(-c for c in z), tuple(y)


def export_shot(ocean, camera, light, folder, asset="shafts", version=None, first=None, last=None):
    """Writes FOLDER/ASSET.toml and FOLDER/ocean/ASSET.####.obj; returns the scene file's path."""
    first = int(first if first is not None else cmds.playbackOptions(q=True, minTime=True))
    last = int(last if last is not None else cmds.playbackOptions(q=True, maxTime=True))
    os.makedirs(os.path.join(folder, "ocean"), exist_ok=True)
    cmds.loadPlugin("objExport", quiet=True)
    shot = scene_file.Shot()
    shot.units = _METRES[cmds.currentUnit(q=True, linear=True)]
    shot.frames = (first, last)
    shot.fps = _fps(cmds.currentUnit(q=True, time=True))
    shot.asset, shot.version = asset, version
    shot.width = cmds.getAttr("defaultResolution.width")
    shot.height = cmds.getAttr("defaultResolution.height")
    shot.surface_obj = f"ocean/{asset}.####.obj"
    keep = cmds.currentTime(q=True)
    try:
        _keys(shot, ocean, camera, light, folder, asset, first, last)
    finally:
        cmds.currentTime(keep)
    scene = os.path.join(folder, f"{asset}.toml")
    tmp = f"{scene}.tmp-{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(shot.to_toml())
    os.replace(tmp, scene)
    return scene


def _keys(shot, ocean, camera, light, folder, asset, first, last):
    """The camera and sun keys of every frame, and the ocean's OBJ of each."""
    for frame in range(first, last + 1):
        cmds.currentTime(frame)
        position, view, up = _axes(camera)
        # (Maya's vertical angle of the film back; a film fit other than the render's aspect
        # is not taken into account.)
        fov = cmds.camera(camera, q=True, verticalFieldOfView=True)
        look_at = tuple(p + v for p, v in zip(position, view))
        shot.camera_keys.append((frame, position, look_at, up, fov))
        _, direction, _ = _axes(light)
        shape = (cmds.listRelatives(light, shapes=True) or [light])[0]
        colour = cmds.getAttr(shape + ".color")[0]
        intensity = cmds.getAttr(shape + ".intensity")
        shot.sun_keys.append((frame, direction, tuple(c * intensity for c in colour)))
        cmds.select(ocean, replace=True)
        path = os.path.join(folder, "ocean", f"{asset}.{frame:04d}.obj")
        cmds.file(path, force=True, exportSelected=True, type="OBJexport",
                  options="groups=0;ptgroups=0;materials=0;smoothing=0;normals=1")
