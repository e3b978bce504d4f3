"""Multimodal Meta-World: five Meta-World tasks' target objects on one Sawyer table.

The environment of "Offline RL without rewards from examples" (CEBORL, Sec. 5.1 and App. B.1):
the target objects of ``sawyer-dial-turn``, ``sawyer-door-open``, ``sawyer-drawer-open``,
``sawyer-lever-pull`` and ``sawyer-plate-slide`` arranged on a single table, 64x64 RGB images,
action repeat 4, 50 agent steps (200 simulator steps) per episode. The authors' scene XML is
unpublished; this is our own composition with the same ingredients (see "Deviations").

Scene. Composed at construction with ``mujoco.MjSpec`` from Meta-World's own asset XMLs in
``site-packages/metaworld/assets``: the robot, table and the dial come from
``sawyer_xyz/sawyer_dial.xml``; the door (``doorlockB``), drawer, lever, puck and puck goal are
attached from their task XMLs (``sawyer_door_pull.xml``, ``sawyer_drawer.xml``,
``sawyer_lever_pull.xml``, ``sawyer_plate_slide.xml``) under the name prefixes ``door/``,
``drawer/``, ``lever/``, ``plate/`` and ``plategoal/``. The goal sites of the task XMLs are not
attached (they would show the goal). Layout (base positions in m; x to the robot's right, y
away from it), left to right:

    plate-slide  puck at (-0.45, 0.47), goal net at (-0.48..-0.42, 0.72..0.77)
    lever-pull   lever base at (-0.28, 0.82); its arm (at x + 0.12) points at the robot
    drawer-open  drawer case at (-0.05, 0.85), pulled towards the robot
    door-open    door safe at (0.32, 0.88, 0.15); the door swings open towards the table centre
    dial-turn    dial at (0.45, 0.45), in the front corner the open door does not sweep

The Sawyer reaches about 0.85 m from its base, so Meta-World's rows (objects at y 0.7..0.95, x
within +-0.1) do not fit side by side: objects keep Meta-World's shape and their task-relative
offsets (every goal is Meta-World's offset from its object), but sit at our positions, up to
0.13 m nearer the robot than in Meta-World (plate-slide: puck and goal both moved by -0.13 in y,
so the puck-to-goal distance is Meta-World's 0.25..0.30 m). Every object base except the puck
(fixed, as in Meta-World) is jittered uniformly by +-0.015 m in x and y at every reset, and the
plate goal is uniform in its box (Meta-World jitters by up to +-0.1 m; the shared table leaves
no room for that). With no noise, Meta-World's scripted experts solve every task in this scene.

Dynamics replicate ``SawyerXYZEnv``: mocap position control (action * 0.01 m per simulator
step, clipped to the hand box), gripper actuators ``[a3, -a3]``, frame skip 5 at a 2.5 ms
timestep. One agent step repeats the action for 4 simulator steps (12.5 ms of physics each); success
of a task in an agent step is "successful after any of the 4 simulator steps" (CEBORL's wrapper).
Episodes are truncated after 50 agent steps and never terminated.

Success (Meta-World 3.1.1's own criteria, evaluated in the shared scene):
    dial-turn    ``|dial tip - (dial + (0, 0.03, 0.03))| <= 0.07``, dial tip = dial centre +
                 0.05 * (sin q, -cos q, 0)
    door-open    ``|handle_x - (door_x - 0.3)| <= 0.08``
    drawer-open  ``|(drawer_link + (0, -0.16, 0)) - (drawer + (0, -0.36, 0.09))| <= 0.03``
    lever-pull   ``|-q_lever - pi/2| <= pi/24``
    plate-slide  ``|puck - goal| <= 0.07``
``info["success"]`` is the current task's success, ``info["successes"]`` a (5,) bool array for
all tasks (oracle). The reward is ``float(info["success"])``.

Observation. ``images=True`` (default): ``Dict(image=Box(0, 255, (64, 64, 3), uint8),
state=Box(-inf, inf, (39,), float32))``; ``images=False``: the state Box alone (the cpu profile,
no rendering at all). The state is, in this order (`STATE_LAYOUT`):
``hand xyz (3), gripper opening (1)``, then for dial-turn, door-open, drawer-open, lever-pull,
plate-slide in turn the object's Meta-World position (3) and quaternion wxyz (4): dial tip
and dial body, door handle geom, drawer handle point and drawer link, lever handle site and lever
handle geom, puck geom. Nothing in the observation tells the task: same seed, same observation,
whatever the task. Goals are hidden (as in Meta-World's partially observable mode).

Camera. A fixed free camera (`CAMERA`), elevation -78, azimuth 90, distance 1.45, lookat
(-0.02, 0.68, 0): nearly top-down from the robot's side, so the door swinging open, the drawer
sliding out, the lever rising, the puck sliding and the dial turning are all in view, and the arm
hides little (it stands at the bottom of the image). The dial is the smallest object: a turn
changes about 5-10 pixels of the 64x64 frame (its red pointer), the other objects 35-120.
CEBORL's pose (elevation -45, azimuth 160, distance 1.75, lookat (0.075, 0.75, 0.15)) looks
along the row of objects of this layout from the door's end, where the door safe hides the
others; we document ours as a deviation.
Rendering uses software-friendly settings: no shadows (``shadowsize = 0``), no multisampling
(``offsamples = 0``), no reflections, sites hidden (they include Meta-World's debug markers).
Headless machines need ``MUJOCO_GL=egl`` (or ``osmesa``) set before MuJoCo is imported (the
Makefile exports it). Cost on one core of the 2-core reference machine (``bench/bench_render.py``):
about 130 agent steps/s with images (a 64x64 frame takes ~7 ms in Mesa's llvmpipe, mostly the
arm's 77K mesh triangles), about 850 without.

Seeding. All randomness comes from ``self.np_random``, seeded by ``reset(seed=...)``
(Meta-World draws from numpy's global RNG; we never touch it). The MuJoCo state is rebuilt with
``mj_resetData`` at every reset, so the same seed gives the same episode (and the same image
bytes) on any instance.

Privileged access for scripted experts: `MultimodalEnv.expert_observation` returns the 39-d
observation that Meta-World's ``Sawyer<Task>V3Policy`` expects for one task (its object and its
goal). It is not part of the observation.

Deviations from CEBORL: our own object layout (objects nearer the robot than in Meta-World) and
camera pose (above); jitter +-0.015 m instead of Meta-World's ranges; the hand box is widened to
x in [-0.6, 0.6]; the state vector is our choice (the paper trains from images).
"""

from __future__ import annotations

import atexit
import os
import weakref
from typing import Any

import gymnasium as gym
import metaworld
import mujoco
import numpy as np
from gymnasium import spaces

from benchmark.envs.multimodal import AGENT_STEPS
from benchmark.envs.multimodal import TASKS as MULTIMODAL_TASKS

"""Agent steps per episode (CEBORL App. B.1: 200 simulator steps with action repeat 4)."""

ACTION_REPEAT = 4
"""Simulator (Meta-World) steps per agent step."""

FRAME_SKIP = 5
"""MuJoCo steps per simulator step (Meta-World's frame_skip)."""

ACTION_SCALE = 0.01
"""Mocap displacement (m) per unit action and simulator step (Meta-World's action_scale)."""

IMAGE_SIZE = 64
"""Image height and width (CEBORL App. B.1)."""

HAND_LOW = np.array([-0.6, 0.40, 0.05])
HAND_HIGH = np.array([0.6, 1.0, 0.5])
"""Mocap bounds: Meta-World's ``hand_low``/``hand_high`` widened in x to reach both table ends."""

HAND_INIT = np.array([0.0, 0.6, 0.2])
"""Hand start (Meta-World's ``hand_init_pos`` of dial, door, drawer and plate)."""

JITTER = 0.015
"""Half-width (m) of the uniform x/y jitter of every object base at reset."""

DIAL_POS = np.array([0.45, 0.45, 0.0])
DOOR_POS = np.array([0.32, 0.88, 0.15])
DRAWER_POS = np.array([-0.05, 0.85, 0.0])
LEVER_POS = np.array([-0.28, 0.82, 0.0])
PUCK_POS = np.array([-0.45, 0.47, 0.015])
PLATE_GOAL_LOW = np.array([-0.48, 0.72, 0.0])
PLATE_GOAL_HIGH = np.array([-0.42, 0.77, 0.0])
"""Nominal object base positions of our layout (see the module docstring)."""

CAMERA = {"elevation": -78.0, "azimuth": 90.0, "distance": 1.45, "lookat": (-0.02, 0.68, 0.0)}
"""Free-camera pose of the image observation."""

STATE_LAYOUT = (
    ("hand_pos", 3),
    ("gripper", 1),
    *((f"{task}/{part}", n) for task in MULTIMODAL_TASKS for part, n in (("pos", 3), ("quat", 4))),
)
"""Names and sizes of the state vector's segments, in order."""

STATE_DIM = sum(n for _, n in STATE_LAYOUT)

# Meta-World's success thresholds (metaworld 3.1.1, sawyer_<task>_v3.py).
DIAL_RADIUS = 0.05
DIAL_TARGET_RADIUS = 0.07
DOOR_THRESHOLD = 0.08
DRAWER_THRESHOLD = 0.03
DRAWER_MAX_DIST = 0.2
LEVER_THRESHOLD = np.pi / 24
PLATE_THRESHOLD = 0.07

_LIVE_ENVS: weakref.WeakSet = weakref.WeakSet()


def _close_renderers() -> None:
    # Free GL contexts before interpreter teardown; EGL raises from __del__ otherwise. Registered
    # after the first Renderer exists, so it runs before MuJoCo's own EGL atexit hook (LIFO).
    for env in list(_LIVE_ENVS):
        env.close()


_ASSETS = os.path.join(os.path.dirname(metaworld.__file__), "assets", "sawyer_xyz")


def build_spec() -> mujoco.MjSpec:
    """Compose the five-object scene from Meta-World's asset XMLs (not compiled)."""
    spec = mujoco.MjSpec.from_file(os.path.join(_ASSETS, "sawyer_dial.xml"))
    spec.site("goal").delete()
    spec.body("dial").pos = DIAL_POS
    parts = (
        ("sawyer_door_pull.xml", "door", "door/", DOOR_POS),
        ("sawyer_drawer.xml", "drawer", "drawer/", DRAWER_POS),
        ("sawyer_lever_pull.xml", "lever", "lever/", LEVER_POS),
        ("sawyer_plate_slide.xml", "puck_channel", "plate/", PUCK_POS),
        (
            "sawyer_plate_slide.xml",
            "puck_goal",
            "plategoal/",
            (PLATE_GOAL_LOW + PLATE_GOAL_HIGH) / 2,
        ),
    )
    for fname, body, prefix, pos in parts:
        child = mujoco.MjSpec.from_file(os.path.join(_ASSETS, fname))
        # The attached body keeps its own pos; the frame at the origin adds no offset.
        frame = spec.worldbody.add_frame(pos=[0.0, 0.0, 0.0])
        attached = frame.attach_body(child.body(body), prefix, "")
        attached.pos = pos
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    return spec


class MultimodalEnv(gym.Env):
    """Five Meta-World tasks on one table; the task is chosen at reset and never observed.

    Args:
        task: Initial task, one of `MULTIMODAL_TASKS`; ``reset(options={"task": name})`` switches.
        images: Observe ``Dict(image, state)`` (True) or the state vector alone as a Box (False:
            the cpu profile; nothing is rendered).
        render_mode: ``"rgb_array"`` or None; `render` returns the camera image.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}  # 50 ms per agent step

    def __init__(
        self, task: str = MULTIMODAL_TASKS[0], images: bool = True, render_mode: str | None = None
    ) -> None:
        if task not in MULTIMODAL_TASKS:
            raise ValueError(f"unknown task {task!r}, expected one of {MULTIMODAL_TASKS}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"unsupported render_mode {render_mode!r}")
        self.task = task
        self.images = images
        self.render_mode = render_mode
        self.model = build_spec().compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        # Meta-World's reset_mocap_welds: weld the hand to the mocap body with no offset.
        for i in range(m.neq):
            if m.eq_type[i] == mujoco.mjtEq.mjEQ_WELD:
                m.eq_data[i] = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 5.0])
        self._mocap = int(m.body_mocapid[m.body("mocap").id])
        self._bodies = {
            name: m.body(name).id
            for name in ("dial", "door/door", "drawer/drawer", "lever/lever", "plategoal/puck_goal")
        }
        self._qadr = {
            name: int(m.joint(name).qposadr[0])
            for name in ("knob_Joint_1", "door/doorjoint", "drawer/goal_slidey", "lever/LeverAxis")
        }
        self._puck_qadr = int(m.joint("plate/goal_slidex").qposadr[0])
        self._renderer: mujoco.Renderer | None = None
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._camera.elevation = CAMERA["elevation"]
        self._camera.azimuth = CAMERA["azimuth"]
        self._camera.distance = CAMERA["distance"]
        self._camera.lookat[:] = CAMERA["lookat"]
        self._vopt = mujoco.MjvOption()
        self._vopt.sitegroup[:] = 0

        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        state = spaces.Box(-np.inf, np.inf, (STATE_DIM,), np.float32)
        if images:
            image = spaces.Box(0, 255, (IMAGE_SIZE, IMAGE_SIZE, 3), np.uint8)
            self.observation_space = spaces.Dict({"image": image, "state": state})
        else:
            self.observation_space = state
        self._steps = 0
        self._needs_reset = True

    # ----------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the scene; ``options={"task": name}`` switches the task."""
        super().reset(seed=seed)
        if options and "task" in options:
            if options["task"] not in MULTIMODAL_TASKS:
                raise ValueError(f"unknown task {options['task']!r}")
            self.task = options["task"]
        m, d, rng = self.model, self.data, self.np_random

        def jitter(pos: np.ndarray) -> np.ndarray:
            return pos + np.array([*rng.uniform(-JITTER, JITTER, 2), 0.0])

        m.body_pos[self._bodies["dial"]] = jitter(DIAL_POS)
        m.body_pos[self._bodies["door/door"]] = jitter(DOOR_POS)
        m.body_pos[self._bodies["drawer/drawer"]] = jitter(DRAWER_POS)
        m.body_pos[self._bodies["lever/lever"]] = jitter(LEVER_POS)
        m.body_pos[self._bodies["plategoal/puck_goal"]] = rng.uniform(
            PLATE_GOAL_LOW, PLATE_GOAL_HIGH
        )
        mujoco.mj_resetData(m, d)
        # Meta-World's _reset_hand: hold the mocap at the start pose for 50 steps, gripper open.
        d.mocap_pos[self._mocap] = HAND_INIT
        d.mocap_quat[self._mocap] = (1.0, 0.0, 1.0, 0.0)
        d.ctrl[:] = (-1.0, 1.0)
        mujoco.mj_step(m, d, 50 * FRAME_SKIP)
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        self._steps = 0
        self._needs_reset = False
        successes = self.successes()
        return self._observation(), self._info(successes)

    def step(self, action: np.ndarray) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply `action` for `ACTION_REPEAT` simulator steps."""
        if self._needs_reset:
            raise RuntimeError("call reset() first: the episode has ended or never started")
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        m, d = self.model, self.data
        any_success = np.zeros(len(MULTIMODAL_TASKS), dtype=bool)
        for _ in range(ACTION_REPEAT):
            pos = d.mocap_pos[self._mocap] + a[:3] * ACTION_SCALE
            d.mocap_pos[self._mocap] = np.clip(pos, HAND_LOW, HAND_HIGH)
            d.mocap_quat[self._mocap] = (1.0, 0.0, 1.0, 0.0)
            d.ctrl[:] = (a[3], -a[3])
            mujoco.mj_step(m, d, FRAME_SKIP)
            mujoco.mj_forward(m, d)
            any_success |= self.successes()
        self._steps += 1
        truncated = self._steps >= AGENT_STEPS
        self._needs_reset = truncated
        info = self._info(any_success)
        return self._observation(), float(info["success"]), False, truncated, info

    def render(self) -> np.ndarray | None:
        """Return the camera image (64x64 RGB uint8) in ``rgb_array`` mode."""
        if self.render_mode != "rgb_array":
            return None
        return self._render()

    def close(self) -> None:
        """Free the offscreen renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __del__(self) -> None:
        # Free the GL context while the interpreter is alive (EGL errors at shutdown otherwise).
        try:
            self.close()
        except Exception:  # noqa: BLE001 - best effort during garbage collection
            pass

    # ------------------------------------------------------------------------- task state
    @property
    def tcp_center(self) -> np.ndarray:
        """Midpoint of the two fingertips (Meta-World's ``tcp_center``)."""
        d = self.data
        return (d.site("rightEndEffector").xpos + d.site("leftEndEffector").xpos) / 2.0

    def object_positions(self) -> dict[str, np.ndarray]:
        """Meta-World's ``_get_pos_objects`` of every task, keyed by task name."""
        d = self.data
        q = d.qpos[self._qadr["knob_Joint_1"]]
        dial = d.xpos[self._bodies["dial"]] + DIAL_RADIUS * np.array([np.sin(q), -np.cos(q), 0.0])
        return {
            "dial-turn": dial,
            "door-open": d.geom("door/handle").xpos.copy(),
            "drawer-open": d.body("drawer/drawer_link").xpos + np.array([0.0, -0.16, 0.0]),
            "lever-pull": d.site("lever/leverStart").xpos.copy(),
            "plate-slide": d.geom("plate/puck").xpos.copy(),
        }

    def object_quats(self) -> dict[str, np.ndarray]:
        """Orientation (wxyz) of every task's object."""
        d = self.data
        quats = {}
        for task, kind, name in (
            ("dial-turn", "body", "dial"),
            ("door-open", "geom", "door/handle"),
            ("drawer-open", "body", "drawer/drawer_link"),
            ("lever-pull", "geom", "lever/objGeom"),
            ("plate-slide", "geom", "plate/puck"),
        ):
            if kind == "body":
                quats[task] = d.body(name).xquat.copy()
            else:
                quat = np.empty(4)
                mujoco.mju_mat2Quat(quat, d.geom(name).xmat)
                quats[task] = quat
        return quats

    def goals(self) -> dict[str, np.ndarray]:
        """Meta-World's ``_target_pos`` of every task in the current scene (privileged)."""
        bp = self.model.body_pos
        return {
            "dial-turn": bp[self._bodies["dial"]] + np.array([0.0, 0.03, 0.03]),
            "door-open": bp[self._bodies["door/door"]] + np.array([-0.3, -0.45, 0.0]),
            "drawer-open": bp[self._bodies["drawer/drawer"]]
            + np.array([0.0, -0.16 - DRAWER_MAX_DIST, 0.09]),
            "lever-pull": bp[self._bodies["lever/lever"]] + np.array([0.12, 0.0, 0.45]),
            "plate-slide": bp[self._bodies["plategoal/puck_goal"]].copy(),
        }

    def successes(self) -> np.ndarray:
        """Meta-World's success criterion of every task in the current state, (5,) bool."""
        pos, goal = self.object_positions(), self.goals()
        lever_angle = -self.data.qpos[self._qadr["lever/LeverAxis"]]
        return np.array(
            [
                np.linalg.norm(pos["dial-turn"] - goal["dial-turn"]) <= DIAL_TARGET_RADIUS,
                abs(pos["door-open"][0] - goal["door-open"][0]) <= DOOR_THRESHOLD,
                np.linalg.norm(pos["drawer-open"] - goal["drawer-open"]) <= DRAWER_THRESHOLD,
                abs(lever_angle - np.pi / 2) <= LEVER_THRESHOLD,
                np.linalg.norm(pos["plate-slide"] - goal["plate-slide"]) <= PLATE_THRESHOLD,
            ],
            dtype=bool,
        )

    def state(self) -> np.ndarray:
        """The low-dimensional state vector (`STATE_LAYOUT`), float32."""
        d = self.data
        right, left = d.body("rightclaw").xpos, d.body("leftclaw").xpos
        gripper = np.clip(np.linalg.norm(right - left) / 0.1, 0.0, 1.0)
        pos, quat = self.object_positions(), self.object_quats()
        parts = [d.body("hand").xpos, [gripper]]
        for task in MULTIMODAL_TASKS:
            parts += [pos[task], quat[task]]
        return np.concatenate(parts).astype(np.float32)

    def expert_observation(self, task: str) -> np.ndarray:
        """The 39-d Meta-World observation that ``Sawyer<Task>V3Policy`` expects (privileged).

        Layout: hand (3), gripper (1), the task's object pos (3) and quat (4), zero padding to
        18, the same 18 again for the previous frame (the experts do not read it), the goal (3).
        """
        obs = np.zeros(39)
        state = self.state().astype(np.float64)
        k = 4 + 7 * MULTIMODAL_TASKS.index(task)
        obs[:4] = state[:4]
        obs[4:11] = state[k : k + 7]
        obs[18:36] = obs[:18]
        obs[36:39] = self.goals()[task]
        return obs

    def set_joint_state(self, **qpos: float) -> None:
        """Set object joints by task name (tests and success examples), then run forward.

        Keywords: ``dial`` (rad), ``door`` (rad), ``drawer`` (m), ``lever`` (rad), ``puck``
        ((x, y) slide offsets in m as a 2-tuple).
        """
        d = self.data
        names = {"dial": "knob_Joint_1", "door": "door/doorjoint", "drawer": "drawer/goal_slidey"}
        names["lever"] = "lever/LeverAxis"
        for key, value in qpos.items():
            if key == "puck":
                d.qpos[self._puck_qadr : self._puck_qadr + 2] = value
            else:
                d.qpos[self._qadr[names[key]]] = value
        mujoco.mj_forward(self.model, d)

    # ---------------------------------------------------------------------------- helpers
    def _render(self) -> np.ndarray:
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, IMAGE_SIZE, IMAGE_SIZE)
            if not _LIVE_ENVS:
                atexit.unregister(_close_renderers)
                atexit.register(_close_renderers)
            _LIVE_ENVS.add(self)
            self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        self._renderer.update_scene(self.data, self._camera, self._vopt)
        return self._renderer.render().copy()

    def _observation(self) -> Any:
        state = self.state()
        if not self.images:
            return state
        return {"image": self._render(), "state": state}

    def _info(self, successes: np.ndarray) -> dict[str, Any]:
        return {
            "success": bool(successes[MULTIMODAL_TASKS.index(self.task)]),
            "successes": successes.copy(),
        }
