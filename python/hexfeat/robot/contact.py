"""Ground contact of a descending leg from its servos' goal-vs-actual error (Mrva 2015).

When a leg is lowered, its femur and tibia servos follow their goals with a small
error; when the foot meets the ground they no longer can, and the error grows.
:class:`ContactDetector` takes one sample at a time and decides:

1. error of servo ``j``: ``e_j = actual_j - goal_j`` (servo units, e.g. AX-12 ticks);
2. baseline ``b_j``: the mean error over the first ``baseline_samples`` samples of the
   descent (the free-swinging leg's error; no decision on those samples), else 0;
3. a sample is *over* when ``max_j |e_j - b_j| > threshold``;
4. contact is declared at the sample completing a run of consecutive over samples at
   least ``persistence`` samples long and spanning at least ``persistence_s`` seconds
   (first to last sample of the run); a sample not over ends the run;
5. the outcome is then kept until :meth:`ContactDetector.reset`.

The caller ends a descent that found no ground with :meth:`ContactDetector.end_descent`
(the leg hit its reach limit): the outcome becomes ``"no_ground"``.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np
import numpy.typing as npt

from hexfeat import _native
from hexfeat._arrays import as_f64
from hexfeat.errors import ConfigError, ShapeError

__all__ = ["ContactDetector", "ContactOutcome"]

State = Literal["searching", "contact", "no_ground"]


class ContactOutcome(NamedTuple):
    """What a :class:`ContactDetector` says after a sample.

    ``state`` is ``"searching"``, ``"contact"`` or ``"no_ground"``; ``t_s`` the time
    contact was confirmed or the descent ended (None while searching); ``onset_s`` the
    time of the first sample of the run that confirmed contact (None otherwise).
    """

    state: State
    t_s: float | None
    onset_s: float | None

    @property
    def contact(self) -> bool:
        """True once the foot is on the ground."""
        return self.state == "contact"


_STATES: dict[str, State] = {s: s for s in ("searching", "contact", "no_ground")}


def _outcome(raw: tuple[str, float | None, float | None]) -> ContactOutcome:
    state, t, onset = raw
    return ContactOutcome(_STATES[state], t, onset)


#: Most servos one detector watches (the core's bound; a leg has 2 or 3).
MAX_SERVOS = 100_000

#: Largest count the native side takes (a 64-bit signed integer).
_MAX_I64 = 2**63 - 1


def _count(name: str, value: Any, minimum: int, maximum: int = _MAX_I64) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ConfigError(f"{name}: expected an integer, got {value!r}")
    if value < minimum:
        raise ConfigError(f"{name}: must be >= {minimum} (got {value})")
    if value > maximum:
        raise ConfigError(f"{name}: must be at most {maximum} (got {value})")
    return int(value)


def _number(name: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        raise ConfigError(f"{name}: expected a number, got {value!r}")
    return float(value)


class ContactDetector:
    """Streaming ground-contact detector for one leg's descent (module docs).

    ``threshold``: error above the baseline counting as over, in servo units (> 0);
    ``persistence``: consecutive over samples needed (>= 1); ``persistence_s``: minimum
    duration of that run in seconds (>= 0); ``baseline_samples``: samples at the start
    of each descent averaged into the baseline (0 = none); ``n_servos``: servos per
    sample (2 for a leg's femur and tibia; at most :data:`MAX_SERVOS`). Counts out of
    range are a :class:`~hexfeat.ConfigError` naming the argument.
    """

    def __init__(
        self,
        threshold: float,
        persistence: int = 1,
        *,
        persistence_s: float = 0.0,
        baseline_samples: int = 0,
        n_servos: int = 2,
    ) -> None:
        self._native = _native.ContactDetector(
            _number("threshold", threshold),
            _count("persistence", persistence, 1),
            _number("persistence_s", persistence_s),
            _count("baseline_samples", baseline_samples, 0),
            _count("n_servos", n_servos, 1, MAX_SERVOS),
        )

    def __repr__(self) -> str:
        d = self._native
        return (
            f"ContactDetector(threshold={d.threshold}, persistence={d.persistence}, "
            f"persistence_s={d.persistence_s}, baseline_samples={d.baseline_samples}, "
            f"n_servos={d.n_servos})"
        )

    @property
    def n_servos(self) -> int:
        """Servos per sample."""
        return int(self._native.n_servos)

    @property
    def outcome(self) -> ContactOutcome:
        """The current outcome."""
        return _outcome(self._native.outcome)

    @property
    def baseline(self) -> npt.NDArray[np.float64]:
        """The baseline error per servo (zeros until its samples are in, or with none)."""
        return self._native.baseline

    def _servos(self, arg: str, value: Any) -> npt.NDArray[np.float64]:
        a = as_f64(arg, value, (0, 1)).reshape(-1)
        if a.shape[0] != self.n_servos:
            raise ShapeError(
                f"{arg}: expected {self.n_servos} values (one per servo), got {a.size}"
            )
        return a

    def push(self, t: float, goal: Any, actual: Any) -> ContactOutcome:
        """Feed one sample: time ``t`` (s, strictly increasing within a descent), and the
        goal and actual positions of the ``n_servos`` servos (a number for one servo)."""
        out = self._native.push(
            _number("t", t), self._servos("goal", goal), self._servos("actual", actual)
        )
        return _outcome(out)

    def end_descent(self, t: float) -> ContactOutcome:
        """The descent ended at ``t`` (reach limit): ``"no_ground"`` unless in contact."""
        return _outcome(self._native.end_descent(_number("t", t)))

    def reset(self) -> None:
        """Start a new descent: forget the baseline, the current run and the outcome."""
        self._native.reset()
