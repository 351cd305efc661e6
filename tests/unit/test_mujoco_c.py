"""vmpc_envs.mujoco_c: MuJoCo's C functions called from numba-compiled code give what the bindings give."""

from __future__ import annotations

import mujoco
import numba
import numpy as np
from vmpc_envs import mujoco_c as mjc

ARM = """<mujoco><option timestep="0.004"/><worldbody><geom type="plane" size="1 1 .1"/>
  <body pos="0 0 .5"><joint name="a" type="hinge" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 .3 0 0" size=".03"/>
    <body pos=".3 0 0"><joint name="b" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 .3 0 0" size=".03"/>
      <site name="tip" pos=".3 0 0"/></body></body>
  <body pos=".2 0 .1"><freejoint/><geom type="box" size=".05 .05 .05"/></body></worldbody>
  <actuator><motor joint="a"/><motor joint="b"/></actuator></mujoco>"""


@numba.njit(cache=True)
def _steps(model, data, ctrl_address, count, torque):
    ctrl = numba.carray(mjc.doubles(ctrl_address), (2,))
    for _ in range(count):
        mjc.step1(mjc.pointer(model), mjc.pointer(data))
        ctrl[0], ctrl[1] = torque, -torque
        mjc.step2(mjc.pointer(model), mjc.pointer(data))


@numba.njit(cache=True)
def _queries(model, data, site, jacp, jacr, qm_address, full):
    mjc.jac_site(mjc.pointer(model), mjc.pointer(data), mjc.doubles(jacp.ctypes.data),
                 mjc.doubles(jacr.ctypes.data), site)
    mjc.full_m(mjc.pointer(model), mjc.doubles(full.ctypes.data), mjc.doubles(qm_address))


def test_jitted_steps_and_queries_are_the_bindings():
    model = mujoco.MjModel.from_xml_string(ARM)
    jitted, bound = mujoco.MjData(model), mujoco.MjData(model)
    _steps(model._address, jitted._address, jitted.ctrl.ctypes.data, 300, 0.4)
    for _ in range(300):
        mujoco.mj_step1(model, bound)
        bound.ctrl[:] = 0.4, -0.4
        mujoco.mj_step2(model, bound)
    assert bound.qpos[0] != 0.0 and bound.ncon > 0  # the arm moved and the box rests on the floor
    for name in ("qpos", "qvel", "qacc_warmstart", "xpos", "qM"):
        np.testing.assert_array_equal(getattr(jitted, name), getattr(bound, name))

    site = model.site("tip").id
    jacp, jacr, full = np.zeros((3, model.nv)), np.zeros((3, model.nv)), np.zeros((model.nv, model.nv))
    _queries(model._address, jitted._address, np.int32(site), jacp, jacr, jitted.qM.ctypes.data, full)
    ref_jacp, ref_jacr, ref_full = np.zeros_like(jacp), np.zeros_like(jacr), np.zeros_like(full)
    mujoco.mj_jacSite(model, bound, ref_jacp, ref_jacr, site)
    mujoco.mj_fullM(model, ref_full, bound.qM)
    assert np.abs(ref_jacp).max() > 0 and np.abs(ref_full).max() > 0
    np.testing.assert_array_equal(jacp, ref_jacp)
    np.testing.assert_array_equal(jacr, ref_jacr)
    np.testing.assert_array_equal(full, ref_full)
