"""Build the MuJoCo model: the Panda from the prepared URDF, the tool, the F/T sensor, the table, the marker.

Contact is given only to the tool's spherical tip and the table top (the Panda's link meshes would
otherwise collide with each other); the table is thick so the tip cannot tunnel through it.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from coadapt_study.description import PandaDescription, ToolSpec, build_panda_description
from coadapt_study.protocol.control import RobotConfig, SceneConfig

FT_SITE = "ft_site"
TIP_SITE = "tip_site"
TIP_GEOM = "tool_tip_geom"
TABLE_GEOM = "table_top"
MARKER_BODY = "contact_marker"
MARKER_GEOM = "contact_marker_geom"
FORCE_SENSOR = "ft_force"
TORQUE_SENSOR = "ft_torque"
CAMERA = "study_view"

_RED = (0.9, 0.05, 0.05, 1.0)
_ROBOT_RGBA = (0.92, 0.92, 0.94, 1.0)
_TOOL_RGBA = (0.25, 0.35, 0.55, 1.0)
_TABLE_RGBA = (0.55, 0.42, 0.30, 1.0)


@dataclass(frozen=True, slots=True)
class Scene:
    """A compiled scene and the description it came from."""

    model: mujoco.MjModel
    description: PandaDescription


def tool_spec(robot: RobotConfig) -> ToolSpec:
    """The description's tool from the protocol's robot section."""
    t = robot.tool
    return ToolSpec(t.mass_kg, t.length_m, t.shaft_radius_m, t.tip_radius_m)


def build_scene(robot: RobotConfig, scene: SceneConfig) -> Scene:
    """Compile the contact scene from the protocol's robot and scene sections."""
    desc = build_panda_description(tool_spec(robot))
    spec = mujoco.MjSpec.from_string(desc.urdf_text)
    spec.compiler.fusestatic = False
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.discardvisual = False
    spec.option.timestep = scene.timestep_s
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{scene.integrator.upper()}")
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960

    # The Panda's own geoms (STL collision meshes) are shown but never collide.
    for geom in spec.geoms:
        geom.contype = 0
        geom.conaffinity = 0
        geom.rgba = _ROBOT_RGBA

    tool = robot.tool
    tool_body = spec.body(desc.tool_link)
    shaft_len = tool.length_m - tool.tip_radius_m
    tool_body.add_geom(
        name="tool_shaft",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[tool.shaft_radius_m, shaft_len / 2.0, 0],
        pos=[0, 0, shaft_len / 2.0],
        rgba=_TOOL_RGBA,
        contype=0,
        conaffinity=0,
        mass=0,
    )
    tool_body.add_site(name=FT_SITE, pos=[0, 0, 0], size=[0.005, 0, 0])
    tip_body = spec.body(desc.tip_link)
    tip_body.add_geom(
        name=TIP_GEOM,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[tool.tip_radius_m, 0, 0],
        rgba=(0.15, 0.15, 0.15, 1.0),
        contype=1,
        conaffinity=1,
        condim=3,
        friction=[scene.surface.friction, 0.005, 0.0001],
        mass=0,
    )
    tip_body.add_site(name=TIP_SITE, pos=[0, 0, 0], size=[0.004, 0, 0])

    spec.add_sensor(
        name=FORCE_SENSOR,
        type=mujoco.mjtSensor.mjSENS_FORCE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=FT_SITE,
    )
    spec.add_sensor(
        name=TORQUE_SENSOR,
        type=mujoco.mjtSensor.mjSENS_TORQUE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname=FT_SITE,
    )

    surf = scene.surface
    world = spec.worldbody
    hx, hy, hz = surf.half_size_m
    world.add_geom(
        name=TABLE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, hz],
        pos=[surf.center_xy_m[0], surf.center_xy_m[1], surf.height_m - hz],
        rgba=_TABLE_RGBA,
        contype=1,
        conaffinity=1,
        condim=3,
        friction=[surf.friction, 0.005, 0.0001],
        solref=[-surf.stiffness, -surf.damping],
        solimp=[surf.solimp[0], surf.solimp[1], surf.solimp[2], 0.5, 2.0],
    )
    # Table legs and the floor are scenery only.
    leg_h = max(surf.height_m - 2 * hz, 0.01) / 2.0
    for sx in (-1, 1):
        for sy in (-1, 1):
            world.add_geom(
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.02, 0.02, leg_h],
                pos=[surf.center_xy_m[0] + sx * (hx - 0.03), surf.center_xy_m[1] + sy * (hy - 0.03), leg_h],
                rgba=_TABLE_RGBA,
                contype=0,
                conaffinity=0,
            )
    world.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[2, 2, 0.1],
        rgba=(0.82, 0.84, 0.86, 1),
        contype=0,
        conaffinity=0,
    )
    marker = world.add_body(name=MARKER_BODY, mocap=True, pos=[0, 0, -1])
    marker.add_geom(
        name=MARKER_GEOM,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[scene.marker_radius_m, 0, 0],
        rgba=(_RED[0], _RED[1], _RED[2], 0.0),
        contype=0,
        conaffinity=0,
    )
    world.add_light(pos=[0.4, -0.6, 2.0], dir=[0, 0.3, -1], diffuse=[0.8, 0.8, 0.8], castshadow=True)
    world.add_light(pos=[-0.5, 0.5, 2.0], dir=[0.3, -0.2, -1], diffuse=[0.4, 0.4, 0.4], castshadow=False)
    cam_target = np.array([surf.center_xy_m[0], surf.center_xy_m[1], surf.height_m + 0.15])
    cam_pos = cam_target + np.array([0.9, -1.0, 0.55])
    world.add_camera(name=CAMERA, pos=cam_pos.tolist())
    model = spec.compile()
    cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, CAMERA)
    # Aim the camera at the work point (fixed camera, orientation from a look-at frame).
    fwd = cam_target - cam_pos
    fwd /= np.linalg.norm(fwd)
    right = np.cross(fwd, [0, 0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    rot = np.column_stack([right, up, -fwd])
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rot.flatten())
    model.cam_mode[cam_id] = mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    model.cam_quat[cam_id] = quat
    return Scene(model=model, description=desc)
