"""The one flight loop: plant, identifier bank and command source stepped in the graph's order.

One :meth:`Flight.step` is one sim step k, in the order the lockstep ROS graph follows
(docs/architecture.md):

    x_meas = sim.measured_x13(); air = sim.measured_air_data()
    est    = identifiers.update(u(k-1), y12(x_meas))        # every identifier run
    out    = source.step(t_k, x_meas, est[drive].sensitivity, air)
    sim.step(out.command)                                   # over [t_k, t_k+1)

Hooks act at the step boundaries (:class:`Hook`): ``before_step`` (faults, parameter changes:
what must act from step k on), ``before_plant`` (the command of step k is decided, the plant
has not moved: probes of the plant's response), ``after_step`` (recording and observers).
The in-process runner, the identification tool, the benchmarks, the tests' studies and the
campaign all drive this object; the nodes use the same core objects (Simulator,
IdentifierBank, tailsitter_awpid.command). Events of a step are recorded in the order
identifier, controller, plant (topics.FLIGHT_EVENT_ORIGINS).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from tailsitter_awpid.command import make_command_source
from tailsitter_sim import Simulator, trim_hover, trim_level
from tailsitter_sim.frames import state12_from_x13
from tailsitter_sim.ros.topics import CONTROLLER_ORIGIN, IDENTIFIER_ORIGIN
from tailsitter_wnn_id.factory import IdentifierBank
from tailsitter_wnn_id.identifier import IdentifierOutput

from ..command_source import load_command_source
from .config import PhaseConfig
from .metrics import FlightRecord
from .signals import SIGNALS


def initial_command(cfg: PhaseConfig, sim: Simulator) -> np.ndarray:
    """u(-1): the phase's explicit command or the nominal vehicle's hover / level trim (never the
    perturbed plant's: the flight computer knows only the vehicle file)."""
    if cfg.initial_command == "trim_hover":
        return trim_hover(sim.nominal_plant).delta
    if cfg.initial_command == "trim_level":
        s = cfg.initial_state
        return trim_level(sim.nominal_plant, math.sqrt(s.u**2 + s.v**2 + s.w**2), s.pd).delta
    return cfg.initial_command.array()


@dataclass
class Step:
    """What step k saw and produced (sample k of every signal)."""

    k: int
    t: float  # s, t_k
    x_true: np.ndarray  # (13,) true x13 at t_k
    x_meas: np.ndarray  # (13,) measured x13
    air_data: np.ndarray  # (3,) measured [Va alpha beta] (m/s, rad, rad)
    Va: float  # m/s, true airspeed
    identifiers: dict[str, IdentifierOutput]
    output: object = None  # the command source's output (command, reference, gains, events)
    events: list[tuple[float, str]] = field(default_factory=list)  # (t, name)

    @property
    def command(self) -> np.ndarray:
        return self.output.command


PRODUCERS: dict[str, Callable[[Step], object]] = {
    "t": lambda s: s.t,
    "x_true": lambda s: s.x_true,
    "x_meas": lambda s: s.x_meas,
    "Va": lambda s: s.Va,
    "commands": lambda s: s.output.command,
    "reference": lambda s: s.output.reference,
    "gains": lambda s: s.output.gains,
    "wind_estimate": lambda s: getattr(s.output, "wind_ned", None),
    "estimates": lambda s: {name: out.y_hat for name, out in s.identifiers.items()},
}
"""Signal name -> its value in a step (None: not produced); one entry per flight.signals.SIGNALS."""


class Hook:
    """Something that acts at the step boundaries of a :class:`Flight`; override what you need."""

    def before_step(self, flight: "Flight") -> None:
        """Before step k (``flight.k``): faults, parameter changes."""

    def before_plant(self, flight: "Flight", step: Step) -> None:
        """The command of step k is decided (``step.command``); the plant has not stepped yet."""

    def after_step(self, flight: "Flight", step: Step) -> None:
        """Step k is done: the plant is at t_k+1; record or observe ``step``."""


class Flight:
    """Owns the simulator, the identifier bank and the command source of one phase run.

    ``steps``: how many steps the phase flies (duration_s * rate_hz); :attr:`done` once they
    are flown or the vehicle crashed.
    """

    def __init__(self, cfg: PhaseConfig, seed: int, hooks: tuple[Hook, ...] | list[Hook] = ()) -> None:
        self.cfg, self.seed = cfg, int(seed)
        self.sim = Simulator(cfg.vehicle, cfg.sim, seed)
        self.u_prev = initial_command(cfg, self.sim)  # u(-1)
        self.sim.reset(cfg.initial_state.x13(), self.u_prev)
        self.identifiers = IdentifierBank(cfg.identifiers.run, seed)
        self.drive = cfg.identifiers.drive
        self.source = (load_command_source(cfg.command_source)(cfg, self.u_prev) if cfg.command_source
                       else make_command_source(cfg.controller, cfg.excitation, self.u_prev, seed))
        self.hooks = list(hooks)
        self.steps = int(round(cfg.duration_s * cfg.sim.rate_hz))
        self.k = 0  # steps flown
        self._announced: dict[str, list[str]] = {IDENTIFIER_ORIGIN: [], CONTROLLER_ORIGIN: []}

    def announce(self, origin: str, name: str) -> None:
        """An event of this step from a hook (``origin`` identifier or controller), recorded
        first among that origin's events of the step, as the node of that origin publishes it."""
        self._announced[origin].append(name)

    @property
    def done(self) -> bool:
        return self.k >= self.steps or self.sim.crashed

    def step(self) -> Step:
        """Fly step k and return what it saw and produced."""
        for hook in self.hooks:
            hook.before_step(self)
        sim = self.sim
        t = sim.t
        x = sim.measured_x13()
        step = Step(self.k, t, sim.x13.copy(), x, sim.measured_air_data(), sim.air_data()[0],
                    self.identifiers.update(self.u_prev, state12_from_x13(x)))
        announced = self._announced
        step.events.extend((t, name) for name in announced[IDENTIFIER_ORIGIN])
        step.events.extend((t, kind) for kind in self.identifiers.new_events())  # first guard trips
        step.output = self.source.step(t, x, step.identifiers[self.drive].sensitivity, step.air_data)
        step.events.extend((t, name) for name in announced[CONTROLLER_ORIGIN])
        step.events.extend((t, name) for name in step.output.events)
        announced[IDENTIFIER_ORIGIN].clear()
        announced[CONTROLLER_ORIGIN].clear()
        for hook in self.hooks:
            hook.before_plant(self, step)
        command = step.output.command
        step.events.extend((ev.t, ev.kind) for ev in sim.step(command))
        self.u_prev = command
        self.k += 1
        for hook in self.hooks:
            hook.after_step(self, step)
        return step


class Recorder(Hook):
    """Stores every declared signal each step produced (flight.signals) into preallocated
    (steps, *shape) arrays, and every event; :meth:`record` is the FlightRecord of the steps
    flown so far."""

    def __init__(self) -> None:
        self._arrays: dict[str, np.ndarray] = {}
        self._events: list[tuple[float, str]] = []
        self._n = 0

    def _store(self, flight: Flight, key: str, shape: tuple[int, ...], k: int, value) -> None:
        array = self._arrays.get(key)
        if array is None:
            array = self._arrays[key] = np.empty((flight.steps, *shape))
        array[k] = value

    def after_step(self, flight: Flight, step: Step) -> None:
        for name, signal in SIGNALS.items():
            value = PRODUCERS[name](step)
            if value is None:
                continue
            if signal.per_identifier:
                for identifier, v in value.items():
                    self._store(flight, signal.key(identifier), signal.shape, step.k, v)
            else:
                self._store(flight, name, signal.shape, step.k, value)
        self._events.extend(step.events)
        self._n = step.k + 1

    def record(self, flight: Flight) -> FlightRecord:
        return FlightRecord.from_signals({key: a[: self._n] for key, a in self._arrays.items()},
                                         self._events, flight.identifiers.counters())
