"""AntMaze (issue 14): D4RL-style diverse data in gymnasium-robotics' medium and large mazes.

Under construction, and so not yet registered: a `Domain` record comes with its roller, its suites
and their datasets, which need the trained goal reacher first. What is here:

- ``maze.py``: the medium and large maps, cell <-> xy in gymnasium-robotics' frame and D4RL's,
  the goal cells as task names (medium 3, large 7), breadth-first search and D4RL's waypoint
  planner;
- ``ant.py``: the goal-reaching ant env the low-level policy is trained in, the observation it
  reads, and the trained policy (`GoalReacher`) read from its versioned artifact
  ``datasets/antmaze/ant-goal-reacher-v1/`` (trained by ``tools/train_ant_reacher.py``).

To come (issue 14, the data and the suite): ``env.py`` (the maze env with tasks and the task
indicator), ``policies.py`` (the roller: planner + reacher, D4RL's goal resampling and action
noise), the ``Domain`` record with the ``antmaze-medium`` and ``antmaze-large`` suites, and the
dataset specs under ``datasets/antmaze/``.

Importing this package is cheap (domain discovery imports every subpackage): the simulator is
imported only when an env is made.
"""
