"""The contract between ``laundry run`` and a task module.

Each task diagram module (``diagrams/<task>.py``) defines

    def run_task(scenario: Scenario, options: RunOptions, out: RunOutputs) -> dict

which builds and simulates the task (``options.episodes`` times), writes its files into
``out`` (``replay.html``, PNGs) and returns the metrics; the command line adds ``task`` and
writes ``metrics.json``. A task raises ``ValueError`` with a one-line reason on bad input.
"""

from __future__ import annotations

from dataclasses import dataclass

from diagrams.hardware_mode import HardwareMode


@dataclass(frozen=True)
class RunOptions:
    """The ``laundry run`` options a task reads besides its scenario.

    ``seed`` is the scenario's ``random_seed`` after ``--seed`` (episode k of a multi-episode
    run uses ``seed + k``); ``garments`` the ``--garments`` count or None; ``meshcat`` True
    shows the run live at real-time rate; ``progress`` shows progress bars on a terminal;
    ``extra`` holds task-specific options (``--method``, ``--shape``, ...); ``hardware``
    (``--hardware``) runs the task against the robot's LCM interface
    (``diagrams.hardware_mode``), None in simulation.
    """

    task: str
    seed: int
    episodes: int = 1
    garments: int | None = None
    meshcat: bool = False
    progress: bool = True
    hardware: HardwareMode | None = None
    extra: tuple[tuple[str, str], ...] = ()

    def one_episode_on_hardware(self) -> None:
        """A hardware run is one episode in the world as it is (ValueError otherwise)."""
        if self.hardware is not None and (self.episodes != 1 or self.garments is not None):
            raise ValueError("--hardware: a hardware run is one episode in the world as it "
                             "is (no --episodes K > 1, no --garments)")

    def option(self, name: str, default: str | None = None) -> str | None:
        return dict(self.extra).get(name, default)

    def choice(self, name: str, default: str, allowed) -> str:
        """The ``--name`` option, which must be one of ``allowed`` (a ValueError naming the
        option otherwise)."""
        value = self.option(name, default)
        if value not in allowed:
            raise ValueError(f"--{name} {value}: must be one of "
                             f"{', '.join(str(a) for a in allowed)}")
        return value

    def int_choice(self, name: str, default: int, allowed) -> int:
        """The ``--name`` option as an integer, which must be one of ``allowed``."""
        raw = self.option(name, str(default))
        try:
            value = int(raw)
        except (TypeError, ValueError):
            raise ValueError(f"--{name} {raw}: must be an integer, one of "
                             f"{', '.join(str(a) for a in allowed)}") from None
        if value not in allowed:
            raise ValueError(f"--{name} {value}: must be one of "
                             f"{', '.join(str(a) for a in allowed)}")
        return value
