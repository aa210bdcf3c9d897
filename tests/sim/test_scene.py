"""The MuJoCo scene: description from the installed package, contact only tip-table, marker, sensor."""

from __future__ import annotations

import mujoco
import numpy as np

from coadapt_study.sim import scene as sc


def test_scene_settings_come_from_the_protocol(loop, protocol):
    m = loop.plant.model
    assert m.opt.timestep == protocol.scene.timestep_s == 0.001
    table = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, sc.TABLE_GEOM)
    assert tuple(m.geom_solref[table]) == (-protocol.scene.surface.stiffness, -protocol.scene.surface.damping)
    assert m.nu == 0 and m.nv == 7  # torque-controlled through qfrc_applied, fingers removed


def test_only_the_tool_tip_and_the_table_can_collide(loop):
    m = loop.plant.model
    colliding = [m.geom(i).name for i in range(m.ngeom) if m.geom_contype[i] or m.geom_conaffinity[i]]
    assert sorted(colliding) == sorted([sc.TIP_GEOM, sc.TABLE_GEOM])


def test_marker_hidden_in_the_air_and_at_the_contact_point_in_contact(protocol):
    from coadapt_study.loop import ControlLoop

    loop = ControlLoop(protocol)
    loop.reset(1, z_offset_m=0.25, in_air=True)  # in free space, reachable
    loop.substeps(100)
    st = loop.plant.state()
    g = loop.plant.marker_geom
    assert not st.contact and loop.plant.model.geom_rgba[g][3] == 0.0
    loop.reset(1)
    F = np.zeros(6)
    F[2] = -250.0  # the untrained mean press (150 N) plus the human's full 100 N: contact
    loop.set_command(F)
    loop.substeps(800)
    st = loop.plant.state()
    assert st.contact and loop.plant.model.geom_rgba[g][3] == 1.0
    marker = loop.plant.data.mocap_pos[loop.plant.marker_mocap]
    assert np.allclose(marker, st.contact_point)
    assert abs(marker[2] - protocol.scene.surface.height_m) < 2e-3  # on the surface
    assert np.linalg.norm(marker[:2] - st.tip_pos[:2]) < 2e-3  # under the tip


def test_reset_puts_the_tip_on_the_surface_at_the_task_start(loop, protocol):
    loop.reset(2)
    st = loop.plant.state()
    expected = np.array([*protocol.tasks.task2.start_xy_m, loop.plant.touch_height_m])
    assert np.allclose(st.tip_pos, expected, atol=1e-5)
    assert np.allclose(st.tip_rot[:, 2], [0, 0, -1], atol=1e-6)  # tool axis points down
    assert np.allclose(st.qd, 0.0) and st.time_s == 0.0
