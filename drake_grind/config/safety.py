"""Safety: the approach, the supervisor's limits, and injected faults (every scenario kind).

Part of :mod:`drake_grind.config` (import the names from there).
"""

import dataclasses as dc

from drake_grind.config.controller import (
    MAX_REFERENCE_OFFSET,
)
from drake_grind.validation import (
    check_choice,
    check_finite,
    check_int_range,
    check_nonnegative,
    check_positive,
    check_range,
)

APPROACH_MODES = ("guarded", "controller")
FAULT_KINDS = ("spike", "dropout", "stale", "saturation", "bias_drift", "zeros", "nan",
               "noise", "contact_loss", "stiffness_step", "estimator")
SENSOR_FAULTS = ("spike", "dropout", "stale", "saturation", "bias_drift", "zeros", "nan",
                 "noise")


@dc.dataclass
class ApproachConfig:
    """How the tool reaches the surface from its stand-off, and leaves it at the end.

    ``guarded`` (what commercial force control does): the supervisor moves the tool along
    the normal at ``speed`` until the measured force exceeds ``contact_force``, then hands
    over to the force controller (bumpless: the controller starts from where the tool is).
    ``controller``: the impedance law itself drives the approach from the start (the
    paper's Section 3.4 simulation, whose impact this reproduces).
    """

    mode: str = "guarded"  # "guarded" | "controller"
    speed: float = 0.01  # approach (and re-approach) speed, m/s (below the interface's 12.5)
    contact_force: float = 1.0  # measured force that ends the approach, N
    max_travel: float = 0.03  # no contact within this travel: stop (no part there), m
    retract: bool = False  # retract along the normal when the program ends
    retract_speed: float = 0.025  # m/s
    retract_distance: float = 0.01  # m, from where the tool is when it starts retracting
    # Two-stage touch-down (guarded): at `speed` to `standoff` before the taught surface,
    # then at `final_speed`; after contact the supervisor presses on at `final_speed`
    # (slowing as the force nears its target) until the force reaches
    # touchdown_fraction * f_d, then hands over (0: hand over at contact).
    standoff: float = 0.001  # m before the taught surface where the slow stage starts
    final_speed: float = 0.002  # m/s, the slow final approach and the touch-down
    touchdown_fraction: float = 0.9  # of f_d, where the force controller takes over
    reapproach_speed: float = 0.001  # m/s, beyond where the surface was last seen
    # Contact: the measured force above max(contact_force, noise_sigmas * sigma) (sigma:
    # the sensor's configured noise) for contact_confirm_samples periods with the tool
    # held; a detection that does not last returns to approaching.
    noise_sigmas: float = 5.0
    contact_confirm_samples: int = 5

    def validate(self, prefix: str = "approach") -> None:
        check_choice(f"{prefix}.mode", self.mode, APPROACH_MODES)
        check_range(f"{prefix}.speed", self.speed, 0.0, 0.1, "m/s", low_inclusive=False)
        check_range(f"{prefix}.contact_force", self.contact_force, 0.0, 100.0, "N",
                    low_inclusive=False)
        check_range(f"{prefix}.max_travel", self.max_travel, 0.0, 1.0, "m", low_inclusive=False)
        check_range(f"{prefix}.retract_speed", self.retract_speed, 0.0, 0.5, "m/s",
                    low_inclusive=False)
        check_range(f"{prefix}.retract_distance", self.retract_distance, 0.0, 0.5, "m",
                    low_inclusive=False)
        check_range(f"{prefix}.standoff", self.standoff, 0.0, 0.1, "m")
        check_range(f"{prefix}.final_speed", self.final_speed, 0.0, self.speed, "m/s",
                    low_inclusive=False)
        check_range(f"{prefix}.touchdown_fraction", self.touchdown_fraction, 0.0, 1.0)
        check_range(f"{prefix}.reapproach_speed", self.reapproach_speed, 0.0, self.speed,
                    "m/s", low_inclusive=False)
        check_range(f"{prefix}.noise_sigmas", self.noise_sigmas, 0.0, 100.0)
        check_int_range(f"{prefix}.contact_confirm_samples", self.contact_confirm_samples,
                        1, 1000)


@dc.dataclass
class SafetyConfig:
    """The safety supervisor between the sensor, the controller and the robot.

    Every control period it checks the measured force (limit, contact loss) and the
    sensor's health (non-finite, stale, spike, saturation), and the controller's command
    (finite, step, offset); each event is logged with its time and reason. Reactions:
    force limit, saturation, a bad command, no contact within the approach travel, or a
    sensor invalid for longer than ``sensor_timeout``: stop (retract and end the run);
    a spike below the limit: the sample is rejected (the controller sees the last good
    one); a non-finite or stale reading: hold (the tool stops where it is, the estimator
    is frozen) until the sensor is back; contact lost while the program expects it:
    re-approach at the approach speed.
    """

    enabled: bool = True  # False: no supervisor (to see what it prevents)
    force_limit: float = 22.0  # largest measured normal force, N (the tool's rating, Table 2)
    contact_loss_force: float = 0.3  # below this while contact is expected ..., N
    contact_loss_time: float = 0.02  # ... this long: contact lost, re-approach, s
    spike_step: float = 3.0  # a one-sample jump of the reading above this is a spike, N
    max_reject_samples: int = 5  # a jump that persists longer is taken as real
    stale_samples: int = 20  # the same sensor sample this many periods: stale
    sensor_timeout: float = 0.05  # invalid or stale longer than this: stop, s
    max_command_step: float = 0.001  # largest change of the command in one period, m
    max_command_offset: float = 0.02  # largest |command - measured position|, m
    # A run ends "completed" only if it was in contact (true force > 0) for at least
    # 1 - max_out_of_contact_fraction of its grinding time, else "incomplete: <why>".
    max_out_of_contact_fraction: float = 0.1
    # Rise rate (touch-down, force control, re-approach): r, the smaller of the
    # least-squares slopes of the two halves of the last force_rate_window samples; stop
    # when r > max(force_rate_floor, noise_sigmas x the slope's noise spread) and
    # f + r * reaction_time > force_limit (0 samples: no rate check).
    force_rate_window: int = 20  # samples (even; two halves)
    force_rate_floor: float = 100.0  # smallest rise rate acted on, N/s
    reaction_time: float = 0.03  # what the controller and robot need to turn a rise, s

    def validate(self, prefix: str = "safety") -> None:
        check_range(f"{prefix}.force_limit", self.force_limit, 0.0, 1.0e4, "N",
                    low_inclusive=False)
        check_range(f"{prefix}.contact_loss_force", self.contact_loss_force, 0.0,
                    self.force_limit, "N")
        check_range(f"{prefix}.contact_loss_time", self.contact_loss_time, 0.0, 10.0, "s",
                    low_inclusive=False)
        check_range(f"{prefix}.spike_step", self.spike_step, 0.0, 1.0e4, "N",
                    low_inclusive=False)
        check_int_range(f"{prefix}.max_reject_samples", self.max_reject_samples, 1, 1000)
        check_int_range(f"{prefix}.stale_samples", self.stale_samples, 2, 100000)
        check_range(f"{prefix}.sensor_timeout", self.sensor_timeout, 0.0, 10.0, "s",
                    low_inclusive=False)
        check_range(f"{prefix}.max_command_step", self.max_command_step, 0.0, 0.1, "m",
                    low_inclusive=False)
        check_range(f"{prefix}.max_command_offset", self.max_command_offset, 0.0, 1.0, "m",
                    low_inclusive=False)
        check_range(f"{prefix}.max_out_of_contact_fraction",
                    self.max_out_of_contact_fraction, 0.0, 1.0)
        n = check_int_range(f"{prefix}.force_rate_window", self.force_rate_window, 0, 1000)
        if n and (n < 4 or n % 2):
            raise ValueError(f"{prefix}.force_rate_window must be 0 (off) or an even "
                             f"integer in [4, 1000], got {n}")
        check_range(f"{prefix}.force_rate_floor", self.force_rate_floor, 0.0, 1.0e6, "N/s",
                    low_inclusive=False)
        check_range(f"{prefix}.reaction_time", self.reaction_time, 0.0, 1.0, "s",
                    low_inclusive=False)


@dc.dataclass
class FaultConfig:
    """A fault injected into a run: its kind, when it starts, how long it lasts, its size.

    Kinds and the field that sizes each (the others are ignored):

    - ``spike``: the normal force reading jumps by ``force_N``;
    - ``dropout``: the sensor sends nothing (reading zero, sample counter stalled);
    - ``stale``: the sensor repeats its last sample (reading and counter frozen);
    - ``saturation``: the force range drops to ``range_N`` per axis;
    - ``bias_drift``: the normal force bias grows at ``rate_N_per_s``, and is re-tared at
      the end of the fault;
    - ``zeros``: the sensor reads zero on every channel, new samples still arriving (a
      dead gauge amplifier);
    - ``nan``: the sensor reads NaN on every channel, new samples still arriving;
    - ``noise``: Gaussian noise of standard deviation ``force_N`` is added to the normal
      force reading;
    - ``contact_loss``: the surface moves ``distance`` away along the normal at ``speed``
      (0: at once), stays there until ``start + duration`` and comes back at ``speed``;
    - ``stiffness_step``: the surface stiffness is multiplied by ``factor`` (``duration``
      0: for the rest of the run; 1000 is the literal reading of the paper's "K_e = 10");
    - ``estimator``: the adaptation gains are multiplied by ``factor`` and, if
      ``k_e_hat0`` > 0, the initial stiffness estimate is set to it (for the whole run:
      ``start`` must be 0, ``duration`` is not used).
    """

    kind: str = "spike"  # one of FAULT_KINDS
    start: float = 1.5  # s
    duration: float = 0.005  # s (0: to the end of the run, stiffness_step only)
    force_N: float = 1000.0  # spike: jump of the reading, N; noise: its standard deviation, N
    range_N: float = 10.0  # saturation: force range per axis during the fault, N
    rate_N_per_s: float = 20.0  # bias_drift: growth of the normal force bias, N/s
    distance: float = 0.005  # contact_loss: how far the surface moves away, m
    speed: float = 0.01  # contact_loss: how fast it moves away and back, m/s (0: at once)
    factor: float = 1000.0  # stiffness_step: stiffness factor; estimator: gain factor
    k_e_hat0: float = 0.0  # estimator: initial stiffness estimate, N/m (0: unchanged)

    def validate(self, prefix: str = "fault") -> None:
        check_choice(f"{prefix}.kind", self.kind, FAULT_KINDS)
        check_nonnegative(f"{prefix}.start", self.start, "s")
        check_nonnegative(f"{prefix}.duration", self.duration, "s")
        if self.duration == 0.0 and self.kind not in ("stiffness_step", "estimator"):
            raise ValueError(f"{prefix}.duration must be > 0 s for kind {self.kind!r} "
                             "(0, for the rest of the run, is for stiffness_step and "
                             "estimator only)")
        if self.kind == "spike":
            check_finite(f"{prefix}.force_N", self.force_N)
        elif self.kind == "noise":
            # the noise's standard deviation
            check_range(f"{prefix}.force_N", self.force_N, 0.0, 100.0, "N",
                        low_inclusive=False)
        elif self.kind == "saturation":
            check_positive(f"{prefix}.range_N", self.range_N, "N")
        elif self.kind == "bias_drift":
            check_finite(f"{prefix}.rate_N_per_s", self.rate_N_per_s)
        elif self.kind == "contact_loss":
            check_range(f"{prefix}.distance", self.distance, 0.0, 0.1, "m",
                        low_inclusive=False)
            check_range(f"{prefix}.speed", self.speed, 0.0, 10.0, "m/s")
        elif self.kind in ("stiffness_step", "estimator"):
            check_range(f"{prefix}.factor", self.factor, 0.0, 1.0e9, low_inclusive=False)
        if self.kind == "estimator":
            check_nonnegative(f"{prefix}.k_e_hat0", self.k_e_hat0, "N/m")
            if self.start != 0.0:
                raise ValueError(f"{prefix}.start must be 0 for kind 'estimator' (the gains "
                                 f"and the initial estimate apply from the start), "
                                 f"got {self.start} s")

    @property
    def end(self) -> float:
        """End of the fault, s (inf for a stiffness step with duration 0)."""
        return self.start + self.duration if self.duration > 0.0 else float("inf")

    @property
    def effect_end(self) -> float:
        """When the fault has no effect any more, s: its end, or for a contact loss the
        surface back in place (it returns at ``speed`` from ``end``)."""
        if self.kind == "contact_loss" and self.speed > 0.0:
            return self.end + min(self.distance, self.speed * self.duration) / self.speed
        return self.end


def _check_rated_force(controller, safety) -> None:
    """The desired force must be below the supervisor's limit, the tool's rating; the
    adaptive reference ``x^_e + f_d / k^_e`` must start within a metre of ``x^_e`` (an
    estimate near zero puts it kilometres into the part). Scenario-level checks: an
    injected estimator fault may break the second on purpose."""
    safety.validate()
    f_d = check_finite("controller.f_d", controller.f_d)
    if not 0.0 < f_d < safety.force_limit:
        raise ValueError(f"controller.f_d must be in (0, {safety.force_limit:g}) N, below "
                         f"safety.force_limit (the tool's rated force), got {controller.f_d:g} N")
    prefix = "controller"
    ad = controller.adaptation
    if controller.estimates_environment:
        for field, k in (("k_e_hat0", ad.k_e_hat0), ("k_e_min", ad.k_e_min)):
            if check_positive(f"{prefix}.adaptation.{field}", k, "N/m") and \
                    f_d / k > MAX_REFERENCE_OFFSET:
                raise ValueError(
                    f"{prefix}.adaptation.{field} = {k:g} N/m puts the reference "
                    f"f_d / k^_e = {f_d / k:.3g} m beyond x^_e; it must be >= "
                    f"f_d / {MAX_REFERENCE_OFFSET:g} m = {f_d / MAX_REFERENCE_OFFSET:g} N/m")


def _check_sensor_rate(sensor, controller, safety) -> None:
    """A force-control sensor samples at 100 Hz or faster, often enough for the supervisor
    not to take it for stale."""
    check_range("sensor.rate_hz", sensor.rate_hz, 100.0, 1.0e5, "Hz")
    per_sample = 1.0 / (sensor.rate_hz * controller.period)  # control periods per sample
    if per_sample >= safety.stale_samples:
        raise ValueError(f"sensor.rate_hz = {sensor.rate_hz:g} Hz gives a new sample every "
                         f"{per_sample:.0f} control periods: safety.stale_samples "
                         f"({safety.stale_samples}) would take it for stale; sample faster")


def _validate_faults(faults, duration: float | None = None, prefix: str = "faults") -> None:
    """Each fault, then the schedule against the run: a fault must start before the run
    ends (``duration``, s; None: not known at load, checked at build), and two faults of
    one kind must not overlap in time."""
    for i, f in enumerate(faults):
        f.validate(f"{prefix}[{i}]")
    if duration is not None:
        check_fault_schedule(faults, duration, prefix)
    for i, a in enumerate(faults):
        for j in range(i):
            b = faults[j]
            if a.kind == b.kind and a.kind != "estimator" and a.start < b.end \
                    and b.start < a.end:
                raise ValueError(f"{prefix}[{i}] ({a.kind}, {a.start:g} s to {a.end:g} s) "
                                 f"overlaps {prefix}[{j}] ({b.start:g} s to {b.end:g} s): "
                                 "one fault of a kind at a time")


def check_fault_schedule(faults, end: float, prefix: str = "faults",
                         what: str = "duration") -> None:
    """Every fault must start before the run ends at ``end`` (s)."""
    for i, f in enumerate(faults):
        if f.kind != "estimator" and f.start >= end:
            raise ValueError(f"{prefix}[{i}].start = {f.start:g} s is after the run's end "
                             f"({what} {end:g} s)")
