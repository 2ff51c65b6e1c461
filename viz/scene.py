"""A MuJoCo model's scene in rerun: every geom with its colour, Z up, bodies moving per step.

`log_model` logs each geom once (static) under ``<root>/<body>/<geom>`` in its body's
frame, as the matching rerun primitive (plane -> a thin box, sphere and ellipsoid ->
`Ellipsoids3D`, capsule -> `Capsules3D`, cylinder -> `Cylinders3D`, box -> `Boxes3D`,
mesh -> `Mesh3D`), coloured by its material or its own rgba. `log_body_poses` then sends
every body's world pose per step as one column each, so the bodies move with the time
cursor. A small logger of our own rather than the `rerun-loader-mjcf` package: the
recording needs the poses of a simulated episode in the same stream as its series, and
this reads exactly the compiled model the episode ran (no file loader, no dependency).
"""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

_PLANE_HALF = 50.0  # m: half-width drawn for an infinite (size 0) plane
# m: at most this half-width drawn for a finite plane. The viewer frames the whole scene
# at first, so the suite walker's 500 m floor strip left its 1.3 m body unseen.
_MAX_PLANE_HALF = 5.0


def _colour(model, geom: int) -> np.ndarray:
    material = model.geom_matid[geom]
    rgba = model.mat_rgba[material] if material >= 0 else model.geom_rgba[geom]
    return (np.clip(rgba, 0.0, 1.0) * 255).astype(np.uint8)


def _primitive(model, geom: int, colour: np.ndarray):
    kind = mujoco.mjtGeom(model.geom_type[geom])
    size = model.geom_size[geom]
    solid = rr.components.FillMode.Solid
    if kind == mujoco.mjtGeom.mjGEOM_PLANE:
        half = np.array([min(size[0], _MAX_PLANE_HALF) or _PLANE_HALF,
                         min(size[1], _MAX_PLANE_HALF) or _PLANE_HALF])
        # A long plane is drawn as its piece nearest the world origin, where the bodies
        # start (the suite walker's floor is a 500 m strip centred 248 m down the x axis).
        rotation = np.empty(9)
        mujoco.mju_quat2Mat(rotation, model.geom_quat[geom])
        origin = rotation.reshape(3, 3).T @ -model.geom_pos[geom]  # in the plane's frame
        room = np.where(size[:2] > 0, np.maximum(size[:2] - half, 0.0), np.inf)
        centre = np.clip(origin[:2], -room, room)
        return rr.Boxes3D(half_sizes=[[*half, 0.001]], centers=[[*centre, -0.001]],
                          colors=[colour], fill_mode=solid)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[colour], fill_mode=solid)
    if kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size[:3]], colors=[colour], fill_mode=solid)
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:  # MuJoCo's is centred, rerun's starts at 0
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]],
                             translations=[[0, 0, -size[1]]], colors=[colour])
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[colour],
                              fill_mode=solid)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size[:3]], colors=[colour], fill_mode=solid)
    if kind == mujoco.mjtGeom.mjGEOM_MESH:
        mesh = model.geom_dataid[geom]
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        face, faces = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
        return rr.Mesh3D(vertex_positions=model.mesh_vert[start:start + count],
                         triangle_indices=model.mesh_face[face:face + faces],
                         albedo_factor=colour)
    return None  # height fields and SDFs are not drawn


def time_indexes(n: int, dt: float) -> list:
    """The two timelines of every per-step column: ``step`` (control steps 0 .. n - 1)
    and ``sim_time`` (``step * dt`` simulated seconds)."""
    steps = np.arange(n)
    return [rr.TimeColumn("step", sequence=steps),
            rr.TimeColumn("sim_time", duration=steps * dt)]


def body_path(model, body: int, root: str = "world") -> str:
    """The entity path of `body` (the world body is `root` itself)."""
    return root if body == 0 else f"{root}/{model.body(body).name or f'body_{body}'}"


def log_model(recording: rr.RecordingStream, model, root: str = "world") -> list[str]:
    """Logs every geom of `model` (an `MjModel`) statically; returns the geom paths."""
    recording.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    paths = []
    for geom in range(model.ngeom):
        primitive = _primitive(model, geom, _colour(model, geom))
        if primitive is None:
            continue
        name = model.geom(geom).name or f"geom_{geom}"
        path = f"{body_path(model, model.geom_bodyid[geom], root)}/{name}"
        w, x, y, z = model.geom_quat[geom]
        recording.log(path, rr.Transform3D(translation=model.geom_pos[geom],
                                           quaternion=rr.Quaternion(xyzw=[x, y, z, w])),
                      static=True)
        recording.log(path, primitive, static=True)
        paths.append("/" + path)
    return paths


def log_body_poses(recording: rr.RecordingStream, model, positions: np.ndarray,
                   quaternions: np.ndarray, dt: float, root: str = "world") -> None:
    """Sends the world pose of every body per step: `positions` ``(T, nbody, 3)`` and
    `quaternions` ``(T, nbody, 4)`` (MuJoCo's w, x, y, z), as `data.xpos`/`xquat` hold
    them; the world body (index 0) is skipped."""
    indexes = time_indexes(len(positions), dt)
    for body in range(1, model.nbody):
        xyzw = np.concatenate([quaternions[:, body, 1:], quaternions[:, body, :1]], axis=1)
        recording.send_columns(
            body_path(model, body, root), indexes=indexes,
            columns=rr.Transform3D.columns(translation=positions[:, body], quaternion=xyzw))
