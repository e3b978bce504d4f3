"""Behaviour policies and the `Roller` of the AntMaze domains: D4RL-style "diverse" data.

A `Roller` holds one maze env (`benchmark.envs.antmaze.env`) and turns ``(task, Behaviour, seed)``
into an `Episode` of at most 1000 transitions, ending at the task's reward 1 (terminated) or at
1000 steps (truncated).

D4RL's AntMaze data (Fu et al. 2020, ``scripts/generation/generate_ant_maze_datasets.py``) were
collected by a learned goal-reaching ant steered by a waypoint planner over the maze cells, with a
timeout every 1000 steps and optional action noise N(0, 0.2^2); the "diverse" sets start at random
cells and walk to random goals. Ours: `benchmark.envs.antmaze.maze.WaypointPlanner` (D4RL's
controller) gives the next waypoint, the goal reacher (`benchmark.envs.antmaze.ant.GoalReacher`,
the versioned artifact ``antmaze/ant-goal-reacher-v<reacher>``, param ``reacher``, default 1:
`REACHER_ID`) walks to it, and ``noise`` is the std of Gaussian noise added
to its action before clipping to [-1, 1] (D4RL's 0.2 where a spec asks for it).

Behaviours (``Behaviour.policy``):

``diverse``
    The D4RL "diverse" behaviour: the episode starts at a free cell drawn uniformly (never the
    task's goal cell, where the episode would end at once), the behaviour goal is the centre of a
    free cell drawn uniformly (never the ant's current cell); a new goal is drawn when the torso
    comes within 0.5 m of it or after ``goal_steps`` steps on it (param, default 1000: D4RL's
    timeout, so within one 1000-step episode only arrival replaces a goal). The ant's task plays no
    part in what it does: the task only labels the episode, and the episode ends where the ant
    happens to reach the task's goal. Needs the trained reacher.
``expert``
    The planner and the reacher walking to the task's own goal from the maze's start cell (the
    evaluation start; param ``random_start`` = 1: a free cell drawn as in ``diverse``). Needs the
    trained reacher.
``random``
    Uniform random actions in [-1, 1]^8 (``noise`` is ignored), from the maze's start cell or, with
    ``random_start`` = 1, from a free cell drawn as in ``diverse``, or, with ``start_goal`` = k,
    from the goal cell of task k (the torso starts within reach of that goal: for k = the
    episode's task the episode ends at its first step with reward 1; for another task the jittering
    ant keeps earning that task's reward). Needs nothing trained: the tiny datasets use it, which
    makes them plumbing fixtures with rewards of every task, not small copies of the real data.

Every behaviour takes ``end_on_fall`` = 1 (default 0): the episode is truncated at the first step
that leaves the ant upside down (`benchmark.envs.antmaze.ant.upside_down`), as the reacher's
training env ends one. The maze env, like D4RL's, does not end an episode on a fall, so without it
a fallen ant lies on its back until the 1000-step timeout: 41% of the rows of ``medium-v1``.

``diverse`` and ``expert`` take ``reacher`` = N (default 1): the version of the goal-reacher
artifact that walks, so a dataset spec names the reacher its data were made with (v1 falls in
most episodes; v2 was trained with an alive bonus, ``tools/train_ant_reacher.py``).

The low-level policy is pluggable: ``Roller(reacher=...)`` takes any `GoalReacher` for every
version (tests pass a small random network); by default each version is read from its artifact
the first time a behaviour needs it, and a missing artifact is an error naming the missing file
and the command that makes it (`MissingReacherError`).

Seeding: ``seed`` is passed to ``env.reset(seed=seed)``; the behaviour's own draws (start cell,
goals, noise, random actions) come from ``np.random.default_rng(np.random.SeedSequence(seed)
.spawn(1)[0])``, a child stream of the same seed (the door/drawer roller explains why not
``default_rng(seed)`` itself). The reacher acts deterministically (tanh of its mean). Same seed ->
identical episode arrays.

`Roller.goal_stats` counts the behaviour goals reached and the goals that ended unreached (replaced
after ``goal_steps``, or cut by the episode's end) since the roller was made: the "planner + ant
success at reaching goals" of the dataset cards.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from benchmark.data.episode import Behaviour, Episode, record_episode
from benchmark.envs.antmaze.ant import (
    MANIFEST_FILE,
    POLICY_FILE,
    REACHER_ID,
    GoalReacher,
    policy_observation,
    upside_down,
)
from benchmark.envs.antmaze.env import (
    EPISODE_STEPS,
    GOAL_RADIUS,
    AntMazeEnv,
    AntMazeLargeEnv,
    AntMazeMediumEnv,
)
from benchmark.envs.antmaze.maze import Cell, WaypointPlanner
from benchmark.errors import RewardlessError

POLICIES = ("diverse", "expert", "random")
"""Behaviour policy names the AntMaze domains understand."""

_PARAMS = {"diverse": {"goal_steps", "reacher", "end_on_fall"},
           "expert": {"random_start", "reacher", "end_on_fall"},
           "random": {"random_start", "start_goal", "end_on_fall"}}
_NEEDS_REACHER = {"diverse", "expert"}
#: A start cell is drawn at most this often before the first allowed cell in map order is taken
#: (every maze has far more free cells than the one excluded, so this bound is never reached).
_MAX_DRAWS = 100


class MissingReacherError(RewardlessError, FileNotFoundError):
    """The goal-reacher artifact a behaviour needs has not been trained (or published) yet."""


class Roller:
    """Rolls out behaviour policies in one AntMaze env (subclasses fix the maze).

    Args:
        images: Must be False.
        reacher: The low-level goal reacher of every version; None: each version read from its
            artifact when first needed (`load_published_reacher`).
    """

    env_class: ClassVar[type[AntMazeEnv]] = AntMazeEnv

    def __init__(self, images: bool = False, reacher: GoalReacher | None = None) -> None:
        self.env = self.env_class(images=images)
        self.maze = self.env.maze
        self.planner = WaypointPlanner(self.maze)
        self._reacher = reacher
        self._published: dict[str, GoalReacher] = {}
        self._free = self.maze.free_cells()
        self.goal_stats = {"reached": 0, "unreached": 0}

    def reacher(self, version: int = 1) -> GoalReacher:
        """The goal reacher of artifact version `version` (read, sha256 checked, on first use)."""
        if self._reacher is not None:
            return self._reacher
        artifact = reacher_id(version)
        if artifact not in self._published:
            self._published[artifact] = load_published_reacher(artifact)
        return self._published[artifact]

    def rollout(self, task: str, behaviour: Behaviour, seed: int) -> Episode:
        """Run one episode of `behaviour` on `task` from ``reset(seed=seed)`` (module docstring).

        Raises:
            ValueError: Unknown task, policy or parameter.
            MissingReacherError: The behaviour needs the trained reacher and it does not exist.
        """
        behaviour.check(f"antmaze-{self.maze.name}", task, self.maze.tasks, _PARAMS)
        end_on_fall = behaviour.param("end_on_fall", 0)
        if end_on_fall not in (0, 1):
            raise ValueError(f"{behaviour.policy}: end_on_fall must be 0 or 1, not {end_on_fall:g}")
        reacher = (self.reacher(_version(behaviour)) if behaviour.policy in _NEEDS_REACHER
                   else None)
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        goal_cell = self.maze.goal_cells[task]
        start = self._start(behaviour, rng, goal_cell)
        env = self.env
        obs, _ = env.reset(seed=seed, options={"task": task, "cell": start})
        noise = float(behaviour.noise)

        if behaviour.policy == "random":
            def act(t: int) -> np.ndarray:
                return rng.uniform(-1.0, 1.0, size=8).astype(np.float32)
        else:
            if behaviour.policy == "diverse":
                goals = _GoalStream(self, rng, start,
                                    int(behaviour.param("goal_steps", EPISODE_STEPS)))
            else:
                goals = _GoalStream(self, rng, start, EPISODE_STEPS, fixed=goal_cell)

            def act(t: int) -> np.ndarray:
                state = env.state
                waypoint = self.planner.waypoint(state[:2], goals.goal(state[:2]))
                a = reacher.act(policy_observation(state, waypoint)).astype(np.float64)
                if noise > 0:
                    a = a + rng.normal(0.0, noise, size=a.shape)
                return np.clip(a, -1.0, 1.0).astype(np.float32)

        episode = record_episode(_EndOnFall(env) if end_on_fall else env, act, obs, EPISODE_STEPS,
                                 task_id=self.maze.tasks.index(task), reset_seed=seed,
                                 policy=behaviour.name)
        if behaviour.policy != "random":
            goals.finish(env.state[:2])
        return episode

    def close(self) -> None:
        """Release the env."""
        self.env.close()

    def _start(self, behaviour: Behaviour, rng: np.random.Generator, goal_cell: Cell) -> Cell:
        """The episode's start cell (module docstring: ``random_start``, ``start_goal``)."""
        start_goal = int(behaviour.param("start_goal", -1))
        random_start = behaviour.policy == "diverse" or bool(behaviour.param("random_start", 0))
        if start_goal >= 0:
            if random_start or start_goal >= len(self.maze.tasks):
                raise ValueError(f"random: start_goal must be -1 or < {len(self.maze.tasks)}, "
                                 "and not set with random_start")
            return self.maze.goal_cells[self.maze.tasks[start_goal]]
        return self._draw_cell(rng, exclude=goal_cell) if random_start else self.maze.start

    def _draw_cell(self, rng: np.random.Generator, exclude: Cell) -> Cell:
        for _ in range(_MAX_DRAWS):
            cell = self._free[int(rng.integers(len(self._free)))]
            if cell != exclude:
                return cell
        return next(c for c in self._free if c != exclude)


class _EndOnFall:
    """The env as `record_episode` steps it, truncating the step that leaves the ant upside down."""

    def __init__(self, env: AntMazeEnv) -> None:
        self.env = env

    def step(self, action: np.ndarray) -> tuple:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated or upside_down(self.env.state), info


class _GoalStream:
    """The behaviour goals of one episode; counts arrivals into the roller's `goal_stats`.

    ``fixed``: always that cell's centre (``expert``); otherwise ``diverse``'s stream: a free cell
    other than `start` first, replaced on arrival (within `GOAL_RADIUS`) or after `goal_steps`
    steps by a free cell other than the ant's.
    """

    def __init__(self, roller: Roller, rng: np.random.Generator, start: Cell, goal_steps: int,
                 fixed: Cell | None = None) -> None:
        if goal_steps < 1:
            raise ValueError("diverse: goal_steps must be >= 1")
        self.roller, self.rng, self.goal_steps, self.fixed = roller, rng, goal_steps, fixed
        cell = fixed if fixed is not None else roller._draw_cell(rng, exclude=start)
        self.current = roller.maze.cell_center(cell)
        self.steps = 0

    def _arrived(self, xy: np.ndarray) -> bool:
        return bool(np.linalg.norm(self.current - xy) <= GOAL_RADIUS)

    def goal(self, xy: np.ndarray) -> np.ndarray:
        """The goal to walk to from `xy`, after replacing a goal reached or timed out."""
        if self.fixed is None and (self._arrived(xy) or self.steps >= self.goal_steps):
            self.roller.goal_stats["reached" if self._arrived(xy) else "unreached"] += 1
            maze = self.roller.maze
            self.current = maze.cell_center(self.roller._draw_cell(
                self.rng, exclude=maze.free_cell_of(xy)))
            self.steps = 0
        self.steps += 1
        return self.current

    def finish(self, xy: np.ndarray) -> None:
        """Count the goal posed when the episode ended: reached if the ant stands at it."""
        self.roller.goal_stats["reached" if self._arrived(xy) else "unreached"] += 1


def reacher_id(version: int) -> str:
    """The artifact id of goal-reacher version `version` (1: `REACHER_ID`)."""
    return REACHER_ID.rsplit("-v", 1)[0] + f"-v{version}"


def _version(behaviour: Behaviour) -> int:
    version = behaviour.param("reacher", 1)
    if version != int(version) or version < 1:
        raise ValueError(f"{behaviour.policy}: reacher must be an artifact version >= 1, "
                         f"not {version:g}")
    return int(version)


def load_published_reacher(artifact: str = REACHER_ID) -> GoalReacher:
    """The published goal reacher `artifact` (default `REACHER_ID`), sha256 checked.

    Raises:
        MissingReacherError: Its manifest or weights are missing (not trained yet), naming the
            missing file and the command that makes it.
    """
    from benchmark import paths

    folder = paths.datasets_root() / artifact
    for name in (MANIFEST_FILE, POLICY_FILE):
        if not (folder / name).is_file():
            raise MissingReacherError(
                f"{folder / name} does not exist: the AntMaze behaviour needs the trained goal "
                f"reacher {artifact}; make it with `make ant-reacher REACHER={artifact}` "
                f"(python tools/train_ant_reacher.py {artifact}, hours on CPU), see its card.md")
    return GoalReacher.load(folder)


class MediumRoller(Roller):
    """The roller of the medium maze (domain ``antmaze-medium``)."""

    env_class = AntMazeMediumEnv


class LargeRoller(Roller):
    """The roller of the large maze (domain ``antmaze-large``)."""

    env_class = AntMazeLargeEnv
