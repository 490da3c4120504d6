"""The one flight loop: plant, identifier bank and command source stepped in the graph's order.

One :meth:`Flight.step` is one sim step k, in the order the lockstep ROS graph follows
(docs/architecture.md):

    x_meas = sim.measured_x13(); air = sim.measured_air_data(); f = sim.imu()[1]
    est    = identifiers.update(u(k-1), y12(x_meas))        # every identifier run
    out    = source.step(t_k, x_meas, est[drive].sensitivity, air, f)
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
from functools import partial
from operator import attrgetter
from typing import Callable, Mapping

import numpy as np
from tailsitter_awpid.command import make_command_source
from tailsitter_sim import Simulator, trim_hover, trim_level
from tailsitter_sim.frames import rotation_body_to_ned, state12_from_x13
from tailsitter_sim.ros.topics import CONTROLLER_ORIGIN, IDENTIFIER_ORIGIN
from tailsitter_sim.signals import RECORDED, Signal
from tailsitter_wnn_id.factory import IdentifierBank
from tailsitter_wnn_id.identifier import IdentifierOutput

from ..command_source import load_command_source
from .config import PhaseConfig
from .metrics import FlightRecord


def initial_command(cfg: PhaseConfig, sim: Simulator) -> np.ndarray:
    """u(-1): the phase's explicit command or the nominal vehicle's hover / level trim (never the
    perturbed plant's: the flight computer knows only the vehicle file)."""
    if cfg.initial_command == "trim_hover":
        return trim_hover(sim.nominal_plant).delta
    if cfg.initial_command == "trim_level":
        s = cfg.initial_state
        return trim_level(sim.nominal_plant, math.sqrt(s.u**2 + s.v**2 + s.w**2), s.pd).delta
    return cfg.initial_command.array()


def initial_x13(cfg: PhaseConfig, sim: Simulator) -> np.ndarray:
    """The phase's x13 at t = 0 on ``sim`` (built from the phase's sim section and the run's seed).

    With ``initial_state.velocity_relative_to: air`` the body velocity u v w is the velocity
    relative to the air, so the air's own velocity at t = 0 (``sim.air_ned``: steady wind plus
    the turbulence's first sample) is added in body axes: a vehicle that has been cruising at
    its airspeed, not one thrown into the gust at its speed over the ground."""
    s = cfg.initial_state
    x13 = s.x13()
    if s.velocity_relative_to == "air":
        x13[3:6] += rotation_body_to_ned(x13[6:10]).T @ sim.air_ned
    return x13


@dataclass(slots=True)
class Step:
    """What step k saw and produced (sample k of every signal)."""

    k: int
    t: float  # s, t_k
    x_true: np.ndarray  # (13,) true x13 at t_k (the simulator's array: it replaces it each step, never writes into it)
    x_meas: np.ndarray  # (13,) measured x13
    air_data: np.ndarray  # (3,) measured [Va alpha beta] (m/s, rad, rad)
    Va: float  # m/s, true airspeed
    identifiers: dict[str, IdentifierOutput]
    output: object = None  # the command source's output (command, reference, gains, events)
    events: list[tuple[float, str]] = field(default_factory=list)  # (t, name)
    values: dict[str, object] | None = None  # record key -> value, from hooks (:meth:`put`)

    @property
    def command(self) -> np.ndarray:
        return self.output.command

    def put(self, key: str, value) -> None:
        """A hook's value of the recorded signal ``key`` at this step (the Recorder stores it)."""
        if self.values is None:
            self.values = {}
        self.values[key] = value


PRODUCERS: dict[str, Callable[..., object]] = {
    "t": attrgetter("t"),
    "x_true": attrgetter("x_true"),
    "x_meas": attrgetter("x_meas"),
    "Va": attrgetter("Va"),
    "commands": attrgetter("output.command"),
    "reference": attrgetter("output.reference"),
    "gains": attrgetter("output.gains"),
    "wind_estimate": lambda s: getattr(s.output, "wind_ned", None),
    "air_data_estimate": lambda s: getattr(s.output, "air_data", None),
    "estimates": lambda identifier: lambda s: s.identifiers[identifier].y_hat,
}
"""Record name -> its value in a step (None: not produced), ``(step)`` or, for a
per-identifier signal, ``(identifier) -> (step)``: the flight's own producers of the recorded
signals (tailsitter_sim.signals.RECORDED). A signal without an entry here is produced by a
hook, which calls ``step.put(key, value)`` in its ``before_plant`` (or in an ``after_step``
that runs before the :class:`Recorder`)."""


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
        self.sim.reset(initial_x13(cfg, self.sim), self.u_prev)
        self.identifiers = IdentifierBank(cfg.identifiers.run, seed)
        self.drive = cfg.identifiers.drive
        self.source = (load_command_source(cfg.command_source)(cfg, self.u_prev) if cfg.command_source
                       else make_command_source(cfg.controller, cfg.excitation, self.u_prev, seed))
        self.hooks = tuple(hooks)
        # each boundary calls only the hooks that act there (a call costs ~0.1 us per step)
        self._before_step, self._before_plant, self._after_step = (
            tuple(h for h in self.hooks if getattr(type(h), name) is not getattr(Hook, name))
            for name in ("before_step", "before_plant", "after_step"))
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
        for hook in self._before_step:
            hook.before_step(self)
        sim, identifiers, announced = self.sim, self.identifiers, self._announced
        t = sim.t
        x = sim.measured_x13()
        step = Step(self.k, t, sim.x13, x, sim.measured_air_data(), sim.airspeed,
                    identifiers.update(self.u_prev, state12_from_x13(x)))
        events = step.events
        by_identifier, by_controller = announced[IDENTIFIER_ORIGIN], announced[CONTROLLER_ORIGIN]
        if by_identifier:
            events.extend((t, name) for name in by_identifier)
            by_identifier.clear()
        new = identifiers.new_events()  # first guard trips
        if new:
            events.extend((t, kind) for kind in new)
        output = step.output = self.source.step(t, x, step.identifiers[self.drive].sensitivity,
                                                step.air_data, sim.imu()[1])
        if by_controller:
            events.extend((t, name) for name in by_controller)
            by_controller.clear()
        if output.events:
            events.extend((t, name) for name in output.events)
        for hook in self._before_plant:
            hook.before_plant(self, step)
        command = output.command
        plant_events = sim.step(command)
        if plant_events:
            events.extend((ev.t, ev.kind) for ev in plant_events)
        self.u_prev = command
        self.k += 1
        for hook in self._after_step:
            hook.after_step(self, step)
        return step


def _hook_value(step: Step, key: str) -> object:
    """A recorded signal's value a hook produced at ``step`` (None: none)."""
    values = step.values
    return None if values is None else values.get(key)


class Recorder(Hook):
    """Stores every recorded signal each step produced (``signals``: by record name, the
    table's RECORDED) into preallocated (steps, *shape) arrays, and every event; :meth:`record`
    is the FlightRecord of the steps flown so far.

    The record keys and their producers (:data:`PRODUCERS`, else a hook's :meth:`Step.put`) are
    resolved once, at the first step (the flight's identifiers are known by then); a signal
    whose producer gives None at a step (``reference`` without a controller) is not stored,
    and has no array until a step produces it.
    """

    def __init__(self, signals: Mapping[str, Signal] = RECORDED) -> None:
        self.signals = signals
        self._arrays: dict[str, np.ndarray] = {}
        self._events: list[tuple[float, str]] = []
        self._n = 0
        self._resolved = False
        # per step, in table order: (producer, array) of the keys stored already, and
        # (producer, key, shape) of those not produced yet (checked each step until they are)
        self._stored: list[tuple[Callable, np.ndarray]] = []
        self._pending: list[tuple[Callable, str, tuple]] = []

    def _resolve(self, step: Step) -> None:
        for name, signal in self.signals.items():
            produce = PRODUCERS.get(name)
            keys = ([(identifier, signal.key(identifier)) for identifier in step.identifiers]
                    if signal.per_identifier else [(None, name)])
            for identifier, key in keys:
                if produce is None:
                    slot_producer = partial(_hook_value, key=key)
                elif identifier is None:
                    slot_producer = produce
                else:
                    slot_producer = produce(identifier)
                self._pending.append((slot_producer, key, signal.record_shape))
        self._resolved = True

    def after_step(self, flight: Flight, step: Step) -> None:
        k = step.k
        if not self._resolved:
            self._resolve(step)
        for produce, array in self._stored:
            value = produce(step)
            if value is not None:
                array[k] = value
        if self._pending:
            self._store_new(flight, step)
        if step.events:
            self._events.extend(step.events)
        self._n = k + 1

    def _store_new(self, flight: Flight, step: Step) -> None:
        """Give each pending key that ``step`` produces its array (in table order) and store it."""
        pending = []
        for slot in self._pending:
            produce, key, shape = slot
            value = produce(step)
            if value is None:
                pending.append(slot)
                continue
            array = self._arrays[key] = np.empty((flight.steps, *shape))
            array[step.k] = value
            self._stored.append((produce, array))
        self._pending = pending

    def record(self, flight: Flight) -> FlightRecord:
        return FlightRecord.from_signals({key: a[: self._n] for key, a in self._arrays.items()},
                                         self._events, flight.identifiers.counters())
