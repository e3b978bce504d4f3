"""Meta-World door/drawer: one Sawyer scene with a door and a drawer, four tasks.

The multi-task Meta-World domain of CDS (Yu et al., 2021) and of UDS/CUDS ("How to leverage
unlabeled data in offline reinforcement learning", data-sharing paper, Sec. 5): a single table
holding Meta-World's door (``doorlockB``) and drawer, and four tasks

    0 door-open, 1 door-close, 2 drawer-open, 3 drawer-close   (`DOORDRAWER_TASKS`)

The scene is composed at construction from Meta-World's own asset XMLs in
``site-packages/metaworld/assets`` (scene, robot, door and drawer includes), so meshes, materials,
contacts and actuators are Meta-World's. The step dynamics replicate ``SawyerXYZEnv``: mocap
position control (action * 0.01 m, clipped to the hand box), gripper actuators ``[a3, -a3]``,
frame skip 5 at a 2.5 ms timestep.

Tasks (from the CDS door/drawer scene, see FACTS.md):
    door-close starts with the door joint at -1.5708 (open), drawer-close with the drawer joint at
    -0.15 (open); the other two start with both closed. Goals are Meta-World's offsets from the
    object base positions: door-open ``door + (-0.3, -0.45, 0)``, door-close
    ``door + (0.2, -0.2, 0)``, drawer-open ``drawer + (0, -0.36, 0.09)``, drawer-close
    ``drawer + (0, -0.16, 0.09)``. Success is ``xy-distance(door handle, goal) <= 0.08`` for the
    door (about 81-106 degrees open for door-open, under 11 degrees open for door-close) and
    ``|handle_y - goal_y| <= 0.08`` for the drawer (at least 11 of its 16 cm open for
    drawer-open, at most 7 cm open for drawer-close). Reward is ``float(success)`` of the current
    task. Episodes last 200 steps and are never terminated (``terminated`` is always False,
    ``truncated`` is True at step 200).

Observation (float32, 43-d), Meta-World's layout with two objects:
    ``[hand xyz (3), gripper opening (1), door handle xyz (3), door handle quat wxyz (4),
    drawer handle xyz (3), drawer quat wxyz (4)]`` for the current frame (18), the same 18 for the
    previous frame, the goal (3, always zero: hidden as in Meta-World's partially observable
    mode), and the one-hot task id (4). Quaternions use MuJoCo's (w, x, y, z) order.

Initial-state randomization, drawn ONLY from the generator seeded by ``reset(seed=...)`` (unlike
Meta-World, which draws from numpy's global RNG and ignores the reset seed): door base position
uniform in ``(-0.1..0.0, 0.85..0.95)`` (Meta-World's 0.1 m ranges, shifted left to make room for
the drawer), drawer base x uniform in ``0.3..0.4`` (y 0.9), hand start ``(-0.1, 0.6, 0.2)`` for
the door tasks and ``(0.35, 0.6, 0.2)`` for the drawer tasks (Meta-World's ``(0, 0.6, 0.2)``
shifted with the objects, which keeps the hand-object offsets Meta-World's scripted experts were
written for; from one common start the door-open expert lands behind the handle and the
drawer-close expert hits the drawer's side) plus uniform noise of +-0.02 m per axis (Meta-World
starts the hand at a fixed point; the noise is our addition). The MuJoCo state is rebuilt from
``mj_resetData`` at every reset, so no solver state leaks from one episode into the next: the same
seed gives the same episode on any env instance.

Privileged access for scripted experts: `DoorDrawerEnv.expert_observation` returns the 39-d
observation that Meta-World's ``Sawyer<Task>V3Policy`` expects for a task (its object, its goal).
"""

from __future__ import annotations

import atexit
import os
import weakref
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from benchmark.envs.doordrawer import EPISODE_STEPS
from benchmark.envs.doordrawer import TASKS as DOORDRAWER_TASKS

"""Fixed episode length (data-sharing paper, Sec. 5: 200 steps, no termination at success)."""

SUCCESS_THRESHOLD = 0.08
"""Handle-to-goal distance (m) at or below which a task counts as solved."""

DOOR_OPEN_ANGLE = -1.5708
"""Door joint angle at the start of door-close (rad)."""

DRAWER_OPEN_POS = -0.15
"""Drawer slide position at the start of drawer-close (m)."""

FRAME_SKIP = 5
"""MuJoCo steps per env step (Meta-World's frame_skip)."""

ACTION_SCALE = 0.01
"""Mocap displacement (m) per unit action (Meta-World's action_scale)."""

HAND_LOW = np.array([-0.5, 0.40, 0.05])
HAND_HIGH = np.array([0.5, 1.0, 0.5])
"""Mocap (hand target) bounds, Meta-World's door/drawer ``hand_low``/``hand_high``."""

HAND_INITS = np.array([[-0.1, 0.6, 0.2], [-0.1, 0.6, 0.2], [0.35, 0.6, 0.2], [0.35, 0.6, 0.2]])
"""Hand start per task (before noise): Meta-World's (0, 0.6, 0.2) moved with each object, so the
hand meets the door / drawer from the side Meta-World's scripted experts were written for."""
HAND_NOISE = np.array([0.02, 0.02, 0.02])
DOOR_LOW = np.array([-0.1, 0.85, 0.15])
DOOR_HIGH = np.array([0.0, 0.95, 0.15])
DRAWER_LOW = np.array([0.3, 0.9, 0.0])
DRAWER_HIGH = np.array([0.4, 0.9, 0.0])

# Goal offsets from the door / drawer base positions (Meta-World's reset_model of each task).
_GOAL_OFFSETS = np.array(
    [[-0.3, -0.45, 0.0], [0.2, -0.2, 0.0], [0.0, -0.36, 0.09], [0.0, -0.16, 0.09]]
)
# Meta-World's drawer "object position": the drawer_link frame (gymnasium's get_body_com is xpos)
# shifted to the handle.
_DRAWER_HANDLE_OFFSET = np.array([0.0, -0.16, 0.0])
_STATE_DIM = 18
OBS_DIM = 2 * _STATE_DIM + 3 + len(DOORDRAWER_TASKS)


def _scene_xml() -> str:
    """The door+drawer scene as MJCF that includes Meta-World's asset files by absolute path."""
    import metaworld

    assets = os.path.join(os.path.dirname(os.path.abspath(metaworld.__file__)), "assets")
    sawyer = os.path.join(assets, "sawyer_xyz")
    objects = os.path.join(assets, "objects", "assets")
    # Mesh/texture paths inside the includes are relative to sawyer_xyz/ (Meta-World's model dir).
    return f"""<mujoco model="rewardless_doordrawer">
  <compiler meshdir="{sawyer}" texturedir="{sawyer}"/>
  <include file="{assets}/scene/basic_scene.xml"/>
  <include file="{objects}/doorlock_dependencies.xml"/>
  <include file="{objects}/drawer_dependencies.xml"/>
  <include file="{objects}/xyz_base_dependencies.xml"/>
  <worldbody>
    <include file="{objects}/xyz_base.xml"/>
    <body name="door" pos="-0.05 0.9 0.15">
      <include file="{objects}/doorlockB.xml"/>
    </body>
    <body name="drawer" pos="0.35 0.9 0">
      <include file="{objects}/drawer.xml"/>
    </body>
  </worldbody>
  <actuator>
    <position ctrllimited="true" ctrlrange="-1 1" joint="r_close" kp="400" user="1"/>
    <position ctrllimited="true" ctrlrange="-1 1" joint="l_close" kp="400" user="1"/>
  </actuator>
  <equality>
    <weld body1="mocap" body2="hand" solref="0.02 1"/>
  </equality>
</mujoco>"""


def build_model() -> mujoco.MjModel:
    """Compile the door+drawer scene (about 0.3 s; reuse one env for many episodes)."""
    model = mujoco.MjSpec.from_string(_scene_xml()).compile()
    # Meta-World's reset_mocap_welds: weld the hand to the mocap with this relative pose.
    for i in range(model.neq):
        if model.eq_type[i] == mujoco.mjtEq.mjEQ_WELD:
            model.eq_data[i, :11] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 5.0]
    return model


class DoorDrawerEnv(gym.Env):
    """Meta-World door/drawer with four tasks; see the module docstring for the full definition.

    Args:
        task: The task at construction; ``reset(options={"task": name})`` switches it.
        render_mode: ``None`` or ``"rgb_array"`` (64x64 frames unless `width`/`height` are set).
        images: Accepted for the suite-wide ``gym.make(..., images=...)`` signature; True implies
            ``render_mode="rgb_array"``. Observations stay state vectors either way.
        width: Rendered frame width in pixels.
        height: Rendered frame height in pixels.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 80}

    def __init__(
        self,
        task: str = "door-open",
        render_mode: str | None = None,
        images: bool = False,
        width: int = 64,
        height: int = 64,
    ) -> None:
        if images and render_mode is None:
            render_mode = "rgb_array"
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.task_id = self._task_index(task)
        self.width, self.height = width, height

        self.model = build_model()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._mocap = int(m.body_mocapid[m.body("mocap").id])
        self._hand = m.body("hand").id
        self._claws = (m.body("rightclaw").id, m.body("leftclaw").id)
        self._door_body = m.body("door").id
        self._drawer_body = m.body("drawer").id
        self._drawer_link = m.body("drawer_link").id
        self._handle = m.geom("handle").id
        self._door_qpos = int(m.jnt_qposadr[m.joint("doorjoint").id])
        self._door_qvel = int(m.jnt_dofadr[m.joint("doorjoint").id])
        self._drawer_qpos = int(m.jnt_qposadr[m.joint("goal_slidey").id])
        self._drawer_qvel = int(m.jnt_dofadr[m.joint("goal_slidey").id])

        self.action_space = spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        low = np.full(OBS_DIM, -np.inf, dtype=np.float32)
        high = np.full(OBS_DIM, np.inf, dtype=np.float32)
        for start in (0, _STATE_DIM):
            low[start + 3], high[start + 3] = 0.0, 1.0  # gripper opening, normalised
        goal = slice(2 * _STATE_DIM, 2 * _STATE_DIM + 3)
        low[goal], high[goal] = 0.0, 0.0  # hidden goal
        low[-len(DOORDRAWER_TASKS) :], high[-len(DOORDRAWER_TASKS) :] = 0.0, 1.0
        self.observation_space = spaces.Box(low, high, dtype=np.float32)

        self._goals = np.zeros((len(DOORDRAWER_TASKS), 3))
        self._prev = np.zeros(_STATE_DIM)
        self._steps = 0
        self._needs_reset = True
        self._renderer: mujoco.Renderer | None = None
        self._camera: mujoco.MjvCamera | None = None

    @staticmethod
    def _task_index(task: str) -> int:
        if task not in DOORDRAWER_TASKS:
            raise ValueError(f"unknown door/drawer task {task!r}; expected {DOORDRAWER_TASKS}")
        return DOORDRAWER_TASKS.index(task)

    @property
    def task(self) -> str:
        """Name of the current task."""
        return DOORDRAWER_TASKS[self.task_id]

    @property
    def hand_position(self) -> np.ndarray:
        """Current hand (end-effector body) position; privileged, for behaviour policies."""
        return self.data.xpos[self._hand].copy()

    # ----------------------------------------------------------------------------------- state
    def _door_handle(self) -> np.ndarray:
        return self.data.geom_xpos[self._handle].copy()

    def _drawer_handle(self) -> np.ndarray:
        return self.data.xpos[self._drawer_link] + _DRAWER_HANDLE_OFFSET

    def _frame(self) -> np.ndarray:
        """The 18-d current frame: hand, gripper, door handle pos+quat, drawer handle pos+quat."""
        d = self.data
        right, left = d.xpos[self._claws[0]], d.xpos[self._claws[1]]
        gripper = np.clip(np.linalg.norm(right - left) / 0.1, 0.0, 1.0)
        handle_quat = np.empty(4)
        mujoco.mju_mat2Quat(handle_quat, d.geom_xmat[self._handle])
        return np.concatenate(
            [
                d.xpos[self._hand],
                [gripper],
                self._door_handle(),
                handle_quat,
                self._drawer_handle(),
                d.xquat[self._drawer_link],
            ]
        )

    def _observation(self) -> np.ndarray:
        frame = self._frame()
        one_hot = np.zeros(len(DOORDRAWER_TASKS))
        one_hot[self.task_id] = 1.0
        obs = np.concatenate([frame, self._prev, np.zeros(3), one_hot]).astype(np.float32)
        self._prev = frame
        return obs

    @property
    def goals(self) -> np.ndarray:
        """(4, 3) goal of every task in this episode; privileged (hidden from observations)."""
        return self._goals.copy()

    def successes(self) -> np.ndarray:
        """(4,) bool: whether each task's success condition holds in the current state."""
        door = self._door_handle()
        drawer_y = self._drawer_handle()[1]
        return np.array(
            [
                np.linalg.norm(door[:2] - self._goals[0, :2]) <= SUCCESS_THRESHOLD,
                np.linalg.norm(door[:2] - self._goals[1, :2]) <= SUCCESS_THRESHOLD,
                abs(drawer_y - self._goals[2, 1]) <= SUCCESS_THRESHOLD,
                abs(drawer_y - self._goals[3, 1]) <= SUCCESS_THRESHOLD,
            ]
        )

    def _info(self) -> dict[str, Any]:
        successes = self.successes()
        return {"success": bool(successes[self.task_id]), "successes": successes}

    def set_joint_positions(self, door: float | None = None, drawer: float | None = None) -> None:
        """Teleport the door hinge (rad) and/or the drawer slide (m), with zero velocity.

        Used by resets and by tests that place an object at a known position.
        """
        if door is not None:
            self.data.qpos[self._door_qpos] = door
            self.data.qvel[self._door_qvel] = 0.0
        if drawer is not None:
            self.data.qpos[self._drawer_qpos] = drawer
            self.data.qvel[self._drawer_qvel] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def expert_observation(self, task: str | None = None) -> np.ndarray:
        """The 39-d Meta-World observation a scripted ``Sawyer<Task>V3Policy`` expects.

        Layout ``[hand, gripper, object pos, object quat, zero padding, previous 18, goal]`` with
        the task's own object (door handle or drawer handle) and its unhidden goal. Privileged:
        for behaviour policies only, never for agents.

        Args:
            task: Task whose expert is asked; the current task when None.
        """
        tid = self.task_id if task is None else self._task_index(task)
        frame = self._frame()
        obj = frame[4:11] if tid < 2 else frame[11:18]
        current = np.zeros(_STATE_DIM)
        current[:4] = frame[:4]
        current[4:11] = obj
        return np.concatenate([current, current, self._goals[tid]])

    # ------------------------------------------------------------------------------ gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset to a randomized start of the task.

        ``options={"task": name}`` switches the task (one-hot, reward). ``options={"start": name}``
        starts this one episode from another task's start configuration (its hand start, door
        angle and drawer position) while the task stays: how a dataset puts one task's behaviour
        data at another task's start states (multitask-v2). The random draws are the same either
        way, so a seed gives the same object placement whatever the start.
        """
        super().reset(seed=seed)
        options = options or {}
        if "task" in options:
            self.task_id = self._task_index(options["task"])
        start = self._task_index(options["start"]) if "start" in options else self.task_id
        rng = self.np_random
        hand = HAND_INITS[start] + rng.uniform(-HAND_NOISE, HAND_NOISE)
        door_pos = rng.uniform(DOOR_LOW, DOOR_HIGH)
        drawer_pos = rng.uniform(DRAWER_LOW, DRAWER_HIGH)

        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.body_pos[self._door_body] = door_pos
        m.body_pos[self._drawer_body] = drawer_pos
        self._goals = np.stack([door_pos, door_pos, drawer_pos, drawer_pos]) + _GOAL_OFFSETS
        # Meta-World's _reset_hand: hold the mocap at the start for 50 env steps, gripper open.
        d.mocap_pos[self._mocap] = hand
        d.mocap_quat[self._mocap] = [1.0, 0.0, 1.0, 0.0]
        d.ctrl[:] = [-1.0, 1.0]
        mujoco.mj_step(m, d, nstep=50 * FRAME_SKIP)
        # Then place the objects (as Meta-World does after the hand reset).
        self.set_joint_positions(
            door=DOOR_OPEN_ANGLE if DOORDRAWER_TASKS[start] == "door-close" else 0.0,
            drawer=DRAWER_OPEN_POS if DOORDRAWER_TASKS[start] == "drawer-close" else 0.0,
        )
        self._prev = self._frame()
        self._steps = 0
        self._needs_reset = False
        return self._observation(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply a (4,) action: xyz hand displacement in [-1, 1] * 1 cm, and gripper effort."""
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (episodes end after 200 steps)")
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        m, d = self.model, self.data
        d.mocap_pos[self._mocap] = np.clip(
            d.mocap_pos[self._mocap] + a[:3] * ACTION_SCALE, HAND_LOW, HAND_HIGH
        )
        d.mocap_quat[self._mocap] = [1.0, 0.0, 1.0, 0.0]
        d.ctrl[:] = [a[3], -a[3]]
        mujoco.mj_step(m, d, nstep=FRAME_SKIP)
        mujoco.mj_forward(m, d)
        self._steps += 1
        obs = self._observation()
        info = self._info()
        truncated = self._steps >= EPISODE_STEPS
        self._needs_reset = truncated
        return obs, float(info["success"]), False, truncated, info

    def render(self) -> np.ndarray | None:
        """Return an RGB frame (height, width, 3) uint8 when ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            # Cheap offscreen settings (FACTS.md): no shadows, no multisampling, no reflections.
            self.model.vis.quality.shadowsize = 0
            self.model.vis.quality.offsamples = 0
            self.model.mat_reflectance[:] = 0.0
            self._renderer = mujoco.Renderer(self.model, self.height, self.width)
            # Free the GL context before interpreter teardown unloads EGL (else __del__ errors).
            ref = weakref.ref(self)
            atexit.register(lambda: (env := ref()) is not None and env.close())
            self._camera = mujoco.MjvCamera()
            self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
            self._camera.lookat[:] = [0.1, 0.7, 0.15]
            self._camera.distance = 1.45
            self._camera.azimuth = 120.0
            self._camera.elevation = -40.0
        self._renderer.update_scene(self.data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        """Free the offscreen renderer, if one was made."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
