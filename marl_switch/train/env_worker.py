"""The env in a child process, so that it steps while the learner updates.

``EnvWorker`` is a ``SystemView`` (``envs.system``) whose env lives in a child process: the
same calls, plus ``start_step`` / ``finish_step``, between which the parent works (an update
of the learner) while the child renders and simulates. The child runs the same env code on
the same config, so every trajectory is the same bit for bit as in-process (tested); only
the time changes. A trainer with several envs starts one worker each (``EnvWorker.many``)
and steps them all at once: ``start_step`` on each, then ``finish_step`` on each.

The child imports the env alone (no torch), and is started with ``spawn`` (no fork of a
process that holds torch's thread pools). Errors in the child come back as a
``EnvWorkerError`` with the child's traceback; a dead child is reported, not waited for, and
so is a render that never returns (``RenderTimeoutError``, naming the camera and its pose:
``marl_switch.sim.render_watch``).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
import traceback
from multiprocessing.connection import Connection
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from marl_switch.envs.config import SawyerSwitchConfig
from marl_switch.envs.observations import Observation
from marl_switch.envs.system import SystemStep, SystemView
from marl_switch.sim import render_watch
from marl_switch.sim.render_watch import RenderRecord

__all__ = ["EnvWorker", "EnvWorkerError", "RenderTimeoutError"]

START_TIMEOUT_S = 900.0
"""How long the parent waits, while the child is alive, for it to build its env. Imports and
URDF loading take a few seconds on a quiet machine but minutes on an overloaded one (a
``train`` started beside two busy ``compare`` workers took over 120 s), so this only guards
against a child that hangs; a child that dies is reported at once."""


RENDER_TIMEOUT_S = 60.0
"""How long one render may run in the child before the parent calls it hung. A render takes
milliseconds (80 x 80: about 1-3 ms; the rgb_array frame: tens); one that runs for a minute is
TinyRenderer's endless loop (``marl_switch.sim.render_watch``), not a busy machine."""


WORKER_NICENESS = 10
"""How much lower than its parent's the child's scheduling priority is. The parent (the learner:
acting, storing, updating) is the serial part of a run; with more envs than free cores a fair
share would slow it as much as the envs, so the children take the cores it leaves
(benchmarks/envs_scaling.py measures both)."""


class EnvWorkerError(RuntimeError):
    """The env's child process failed (its traceback is in the message) or died."""


class RenderTimeoutError(EnvWorkerError):
    """A render in the env's child process did not return in time; the child was stopped."""


def _serve(connection: Connection, config: SawyerSwitchConfig, record: RenderRecord) -> None:
    """The child: build the env, then answer (command, argument) requests until ``close``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle: it closes the child
    os.nice(WORKER_NICENESS)
    from marl_switch.envs import sawyer_switch_v0

    render_watch.arm(record)  # every render writes what it draws where the parent can read it

    try:
        env = sawyer_switch_v0.parallel_env(config)
        system = SystemView(env)
        agents = tuple(env.possible_agents)
        connection.send(
            (
                "ok",
                (
                    agents,
                    {agent: env.observation_space(agent) for agent in agents},
                    {agent: env.action_space(agent) for agent in agents},
                ),
            )
        )
    except BaseException:
        connection.send(("error", traceback.format_exc()))
        return
    while True:
        command, argument = connection.recv()
        try:
            if command == "step":
                result: Any = system.step(argument)
            elif command == "reset":
                result = system.reset(**argument)
            elif command == "state":
                result = env.state()
            elif command == "cpu":
                result = time.process_time()
            elif command == "close":
                env.close()
                connection.send(("ok", None))
                return
            else:
                raise ValueError(f"unknown env worker command {command!r}")
        except Exception:
            connection.send(("error", traceback.format_exc()))
            continue
        connection.send(("ok", result))


class RemoteEnv:
    """What the trainer reads of the env itself: its config, spaces and ``state()``, answered by the child."""

    def __init__(self, worker: EnvWorker, config: SawyerSwitchConfig, description: tuple[Any, ...]) -> None:
        self._worker = worker
        self.config = config
        agents, observation_spaces, action_spaces = description
        self.possible_agents: list[str] = list(agents)
        self._observation_spaces: dict[str, spaces.Space[Any]] = observation_spaces
        self._action_spaces: dict[str, spaces.Discrete] = action_spaces

    @property
    def agents(self) -> list[str]:
        return self.possible_agents if self._worker.running else []

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._action_spaces[agent]

    def state(self) -> NDArray[np.float64]:
        state: NDArray[np.float64] = self._worker.call("state")
        return state

    def close(self) -> None:
        self._worker.close()


class EnvWorker:
    """A ``SystemView`` of an env that runs in a child process (see the module docstring)."""

    def __init__(self, config: SawyerSwitchConfig, *, render_timeout_s: float = RENDER_TIMEOUT_S) -> None:
        self._start(config, render_timeout_s)
        self._connect()

    @classmethod
    def many(
        cls, config: SawyerSwitchConfig, count: int, *, render_timeout_s: float = RENDER_TIMEOUT_S
    ) -> list[EnvWorker]:
        """``count`` workers of ``config``, started together (their imports and scene loading
        overlap), each its own process; all are closed if one fails to start."""
        workers = [cls.__new__(cls) for _ in range(count)]
        started: list[EnvWorker] = []
        try:
            for worker in workers:
                worker._start(config, render_timeout_s)
                started.append(worker)
            for worker in workers:
                worker._connect()
        except BaseException:
            for worker in started:
                worker.close()
            raise
        return workers

    def _start(self, config: SawyerSwitchConfig, render_timeout_s: float) -> None:
        if not render_timeout_s > 0:
            raise ValueError(f"render_timeout_s must be a positive number of seconds, got {render_timeout_s!r}")
        context = multiprocessing.get_context("spawn")
        self._connection, child = context.Pipe()
        self._config = config
        self._render_timeout_s = render_timeout_s
        self._record = RenderRecord(context)
        self._process = context.Process(
            target=_serve, args=(child, config, self._record), name="marl-switch-env", daemon=True
        )
        self._process.start()
        child.close()
        self._stepping = False
        self._running = False
        self._closed = False

    def _connect(self) -> None:
        """Wait for the child to build its env, and read its agents and spaces."""
        self.env = RemoteEnv(self, self._config, self._receive(timeout=START_TIMEOUT_S))
        self.agents: tuple[str, ...] = tuple(self.env.possible_agents)
        self.action_sizes: tuple[int, ...] = tuple(int(self.env.action_space(agent).n) for agent in self.agents)

    # -- the SystemView interface ------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._running

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, dict[str, Any]]:
        self.start_reset(seed, options)
        return self.finish_reset()

    def step(self, actions: NDArray[np.int64]) -> SystemStep:
        self.start_step(actions)
        return self.finish_step()

    # -- overlapping ---------------------------------------------------------------------------
    def start_reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        """Send the reset; the child resets while the caller works (or resets other workers)."""
        assert not self._stepping, "finish the step or reset in progress first"
        self._connection.send(("reset", {"seed": seed, "options": options}))
        self._stepping = True

    def finish_reset(self) -> tuple[Observation, dict[str, Any]]:
        """Wait for the reset ``start_reset`` began; the first observation and info."""
        assert self._stepping, "start_reset() first"
        self._stepping = False
        observation, info = self._receive()
        self._running = True
        return observation, info

    def start_step(self, actions: NDArray[np.int64]) -> None:
        """Send the system action; the child steps while the caller works."""
        assert not self._stepping, "finish_step() the step in progress first"
        self._connection.send(("step", actions))
        self._stepping = True

    def finish_step(self) -> SystemStep:
        """Wait for the step ``start_step`` began, and return what it led to."""
        assert self._stepping, "start_step() first"
        self._stepping = False
        step: SystemStep = self._receive()
        self._running = not (step.terminated or step.truncated)
        return step

    # -- plumbing ------------------------------------------------------------------------------
    def call(self, command: str, argument: Any = None) -> Any:
        assert not self._stepping, "finish_step() the step in progress first"
        self._connection.send((command, argument))
        return self._receive()

    def cpu_seconds(self) -> float:
        """CPU time the child has used so far (benchmarks add it to the parent's)."""
        seconds: float = self.call("cpu")
        return seconds

    def _receive(self, timeout: float | None = None) -> Any:
        while not self._connection.poll(1.0 if timeout is None else min(timeout, 1.0)):
            if not self._process.is_alive():
                raise EnvWorkerError(f"the env worker process died (exit code {self._process.exitcode})")
            hung = self._record.overdue(self._render_timeout_s)
            if hung is not None:
                self._stop_hung_child()
                raise RenderTimeoutError(
                    f"a render did not return within {self._render_timeout_s:g} s, so the env worker was stopped: "
                    f"{hung}. PyBullet's TinyRenderer loops for ever when a face of some body lies in the "
                    "camera's eye plane (docs/cameras.md): move the camera off it (SimConfig.hand_camera_offset "
                    "shifts the wrist camera along its view axis)"
                )
            if timeout is not None:
                timeout -= 1.0
                if timeout <= 0:
                    raise EnvWorkerError(
                        "the env worker process did not answer in time (is the machine overloaded? "
                        "--inline-env steps the env in this process instead)"
                    )
        status, value = self._connection.recv()
        if status == "error":
            raise EnvWorkerError(f"the env worker process failed:\n{value}")
        return value

    def _stop_hung_child(self) -> None:
        """Kill a child stuck in C code (it cannot answer), and mark this worker closed."""
        self._closed = True
        self._stepping = self._running = False
        self._process.kill()
        self._process.join(timeout=10)
        self._connection.close()

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            if self._process.is_alive():
                if self._stepping:
                    self._stepping = False
                    self._receive()
                self.call("close")
        except (EnvWorkerError, OSError, EOFError):
            pass
        finally:
            self._process.join(timeout=10)
            if self._process.is_alive():
                self._process.terminate()
                self._process.join()
            self._connection.close()
