"""The MuJoCo plant: owns the model and data, applies joint torques, reports the state.

The 7 arm joints are torque-controlled through ``qfrc_applied`` (the URDF brings no actuators).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from coadapt_study.protocol.control import RobotConfig, SceneConfig
from coadapt_study.sim import scene as sc


@dataclass(frozen=True, slots=True)
class PlantState:
    """A snapshot of the plant (copies). World frame, +z up.

    ``wrench`` is the F/T sensor reading between flange and tool, compensated for the tool's own
    weight and rotated into world axes: the force (N) and torque (N m, about the sensor) that the
    environment exerts on the tool. ``contact_force_n`` is the surface's normal force on the tip (N,
    >= 0) from the contact solver; ``contact_point`` is where the tip touches (m), NaN when not in
    contact.
    """

    time_s: float
    q: np.ndarray
    qd: np.ndarray
    tip_pos: np.ndarray
    tip_rot: np.ndarray
    tip_twist: np.ndarray  # (v_x, v_y, v_z in m/s, omega in rad/s), world axes
    wrench: np.ndarray
    contact_force_n: float
    contact: bool
    contact_point: np.ndarray


class MujocoPlant:
    """The simulated Panda, tool, table and contact marker."""

    def __init__(self, robot: RobotConfig, scene: SceneConfig) -> None:
        self.scene_obj = sc.build_scene(robot, scene)
        self.model = self.scene_obj.model
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.description = self.scene_obj.description
        self.nq = 7
        self.dt = float(m.opt.timestep)
        self.tip_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, sc.TIP_SITE)
        self.ft_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, sc.FT_SITE)
        self.tip_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, sc.TIP_GEOM)
        self.table_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, sc.TABLE_GEOM)
        self.marker_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, sc.MARKER_GEOM)
        marker_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, sc.MARKER_BODY)
        self.marker_mocap = int(m.body_mocapid[marker_body])
        fsens = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, sc.FORCE_SENSOR)
        tsens = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, sc.TORQUE_SENSOR)
        self._f_adr = int(m.sensor_adr[fsens])
        self._t_adr = int(m.sensor_adr[tsens])
        tool_body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, self.description.tool_link)
        # weight of everything below the sensor (tool + tip), N
        self._tool_mass = float(m.body_subtreemass[tool_body])
        self._tool_com_local = np.array([0.0, 0.0, robot.tool.length_m / 2.0])
        # m g of the tool subtree, N (world axes)
        self._tool_weight = self._tool_mass * np.array(m.opt.gravity)
        self._tool_weight_list = self._tool_weight.tolist()
        self.surface_height_m = scene.surface.height_m
        self.tip_radius_m = robot.tool.tip_radius_m
        self._qfrc = self.data.qfrc_applied[: self.nq]
        self._cforce = np.zeros(6)

    # -- hot path ---------------------------------------------------------------------------------
    def step(self, tau: np.ndarray) -> None:
        """Apply joint torques ``tau`` (N m) for one physics step."""
        self._qfrc[:] = tau
        mujoco.mj_step(self.model, self.data)

    @property
    def q(self) -> np.ndarray:
        """Joint positions (rad), a view into the simulator's state."""
        return self.data.qpos[: self.nq]

    @property
    def qd(self) -> np.ndarray:
        """Joint velocities (rad/s), a view."""
        return self.data.qvel[: self.nq]

    # -- state read-out ---------------------------------------------------------------------------
    def reset(self, q0: np.ndarray) -> None:
        """Reset to joint positions ``q0`` (rad), at rest, time 0, marker hidden."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[: self.nq] = q0
        self.data.qvel[:] = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.update_marker()

    def contact_force(self) -> tuple[float, np.ndarray | None]:
        """Normal force (N) of the tip-table contact and its point (m), or (0, None)."""
        d = self.data
        total = 0.0
        point = None
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = c.geom[0], c.geom[1]
            if (g1 == self.tip_geom and g2 == self.table_geom) or (
                g2 == self.tip_geom and g1 == self.table_geom
            ):
                mujoco.mj_contactForce(self.model, d, i, self._cforce)
                total += float(self._cforce[0])
                point = np.array(c.pos)
        return total, point

    def sensor_wrench(self) -> np.ndarray:
        """Weight-compensated F/T reading: the environment's wrench on the tool, world axes (N, N m)."""
        d = self.data
        R = d.site_xmat[self.ft_site].reshape(3, 3)
        f_local = d.sensordata[self._f_adr : self._f_adr + 3]
        t_local = d.sensordata[self._t_adr : self._t_adr + 3]
        # the sensor reports the force the flange exerts on the tool subtree (site frame);
        # statics: f_flange + f_env + m g = 0  ->  f_env = -f_flange - m g
        mg = self._tool_weight
        f_env = -(R @ f_local) - mg
        r0, r1, r2 = (R @ self._tool_com_local).tolist()
        g0, g1, g2 = self._tool_weight_list
        # r_com x m g, written out: np.cross's own products and differences, without its ~20 us of
        # axis handling per call (a tenth of a test tick); bit-identical (tests/sim/test_plant.py)
        lever = np.array((r1 * g2 - r2 * g1, r2 * g0 - r0 * g2, r0 * g1 - r1 * g0))
        t_env = -(R @ t_local) - lever
        return np.concatenate([f_env, t_env])

    def update_marker(self) -> tuple[float, np.ndarray | None]:
        """Place the red marker at the contact point (visible) or hide it; returns the contact."""
        force, point = self.contact_force()
        rgba = self.model.geom_rgba[self.marker_geom]
        if point is not None:
            self.data.mocap_pos[self.marker_mocap] = point
            rgba[3] = 1.0
        else:
            self.data.mocap_pos[self.marker_mocap] = (0.0, 0.0, -1.0)
            rgba[3] = 0.0
        return force, point

    def state(self) -> PlantState:
        """The full state: joints, tool pose and twist, measured wrench, contact flag."""
        m, d = self.model, self.data
        jp = np.zeros((3, m.nv))
        jr = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, self.tip_site)
        twist = np.concatenate([jp @ d.qvel, jr @ d.qvel])
        force, point = self.update_marker()
        return PlantState(
            time_s=float(d.time),
            q=d.qpos[: self.nq].copy(),
            qd=d.qvel[: self.nq].copy(),
            tip_pos=d.site_xpos[self.tip_site].copy(),
            tip_rot=d.site_xmat[self.tip_site].reshape(3, 3).copy(),
            tip_twist=twist,
            wrench=self.sensor_wrench(),
            contact_force_n=force,
            contact=point is not None,
            contact_point=point if point is not None else np.full(3, np.nan),
        )

    @property
    def touch_height_m(self) -> float:
        """Tip-centre height at which the tip touches the surface (m)."""
        return self.surface_height_m + self.tip_radius_m
