"""The result of a simulation."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SimEvent", "SimResult"]


@dataclass(frozen=True)
class SimEvent:
    """Something that ended or marked a simulation.

    ``kind`` is one of ``"ground_contact"`` (H_LG <= 0; the simulation stops
    unless ``stop_on_ground=False``), ``"out_of_validity_domain"`` (a state
    left the model's box; the simulation ends with the state from which no
    step could be taken, and ``data`` names the variable, its value and
    bounds).
    """

    kind: str
    t: float
    message: str
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class SimResult:
    """Time histories of a simulation.

    Attributes
    ----------
    t : (k,) s
    x : (k, n) states in ``state_names`` order
    u : (k, m) applied inputs (actuator outputs when ``actuators=True``)
    u_command : (k, m) commanded inputs (equal to ``u`` without actuators)
    events : list of SimEvent
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    events: list[SimEvent]
    u_command: np.ndarray
    method: str
    dt: float
    wall_time_s: float
    diagnostics: dict[str, float] = field(default_factory=dict)

    @property
    def stopped_early(self) -> bool:
        return any(e.kind in ("ground_contact", "out_of_validity_domain") for e in self.events)

    def state(self, name: str) -> np.ndarray:
        return self.x[:, self.state_names.index(name)]

    def input(self, name: str) -> np.ndarray:
        return self.u[:, self.input_names.index(name)]

    def to_csv(self, path: str | Path) -> Path:
        """Write t, the states and the applied inputs (SI) as CSV."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t", *self.state_names, *self.input_names])
            for k in range(self.t.size):
                w.writerow([repr(float(self.t[k])), *map(repr, self.x[k].tolist()), *map(repr, self.u[k].tolist())])
        return path
