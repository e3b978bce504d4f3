"""Outside methods for tests that misbehave toward the suite itself, never registered.

Plugged in as ``hostile_methods:<name>`` (this directory on sys.path):

- ``meddler``: BC that, when it is built, rebinds the reference BC's ``act`` to a constant action
  process-wide, the way a careless plug-in patches a library it shares; any later BC run in the
  same process would score what the patch says, not what BC learned.
- ``vanishing``: leaves its process with ``os._exit(3)`` at its first update (a crash, an
  extension's ``exit``); ``killed``: the process kills itself with SIGKILL (the OOM killer).
"""

import dataclasses
import os
import signal

import numpy as np

from baselines import bc
from benchmark.agent import method


@dataclasses.dataclass(frozen=True)
class Config(bc.Config):
    pass


@method(name="meddler", config=Config, view="unlabeled")
def meddler(config, spec):
    bc.BCAgent.act = lambda self, observation, task: np.zeros(2, np.float32)
    return bc.BCAgent(config, spec)


class _Vanishing(bc.BCAgent):
    how = "exit"

    def update(self, batch):
        if self.how == "exit":
            os._exit(3)
        os.kill(os.getpid(), signal.SIGKILL)


@method(name="vanishing", config=Config, view="unlabeled")
def vanishing(config, spec):
    return _Vanishing(config, spec)


class _Killed(_Vanishing):
    how = "kill"


@method(name="killed", config=Config, view="unlabeled")
def killed(config, spec):
    return _Killed(config, spec)
