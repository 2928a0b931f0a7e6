"""The safety supervisor of the batched 1-D engine (:mod:`drake_grind.line.batch`).

:class:`BatchSupervisor` is :class:`~drake_grind.systems.safety_supervisor.SafetySupervisor`
with an ideal sensor for M parameter sets at once, its branches following the system's
``_update`` line by line (the batch engine's tests hold the two to the same samples).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from drake_grind.models.force_rate import rate_weights
from drake_grind.systems.safety_supervisor import (
    RATE_SUSTAINED,
    STOP_EVENTS,
    Event,
    Mode,
)

if TYPE_CHECKING:  # the per-set values the batch engine hands over
    from drake_grind.line.batch import _Params

__all__ = ["BatchSupervisor"]


class BatchSupervisor:
    """``SafetySupervisor`` with an ideal sensor (no saturation flag, no sample counter)
    for M sets; the state is its main group as arrays (the status and engaged groups are
    functions of it). See the system's docstring for the rules; the branches below
    follow its ``_update`` line by line."""

    def __init__(self, p: _Params, x0: np.ndarray):
        f, b = p.f, p.b
        self.T = f("controller.period")
        self.force_limit = f("safety.force_limit")
        self.loss_force = f("safety.contact_loss_force")
        self.loss_time = f("safety.contact_loss_time")
        self.spike_step = f("safety.spike_step")
        self.max_reject = f("safety.max_reject_samples")
        self.timeout = f("safety.sensor_timeout")
        self.max_step = f("safety.max_command_step")
        self.max_offset = f("safety.max_command_offset")
        self.controller_approach = p("approach.mode") == "controller"
        self.speed_T = f("approach.speed") * self.T
        self.contact_force = f("approach.contact_force")
        self.max_travel = f("approach.max_travel")
        self.retract = b("approach.retract")
        self.any_retract = bool(self.retract.any())
        self.retract_speed = f("approach.retract_speed")
        self.retract_T = self.retract_speed * self.T
        self.retract_distance = f("approach.retract_distance")
        self.program_end = f("duration")
        self.reapproach_T = f("approach.reapproach_speed") * self.T
        self.standoff = f("approach.standoff")
        self.confirm_n = f("approach.contact_confirm_samples")
        m = x0.size
        zeros = np.zeros(m)
        self.mode = np.where(self.controller_approach, float(Mode.FORCE), float(Mode.APPROACH))
        self.xcmd = x0.copy()
        self.xmeas = x0.copy()
        self.fgood = zeros.copy()
        self.fprev = np.full(m, math.nan)
        self.xcprev = np.full(m, math.nan)
        (self.reject, self.invalid, self.low, self.events, self.code, self.value, self.stop,
         self.contact, self.travel, self.target, self.expect,
         self.stopvalue) = (zeros.copy() for _ in range(12))
        # the second round: contact confirmation, where the surface was last seen and the
        # touch-down's secant stiffness, the glitch hold, the re-approach's way back
        (self.confirm, self.kest, self.xc1, self.fc1, self.glitch,
         self.back) = (zeros.copy() for _ in range(6))
        self.xsurf = np.full(m, math.nan)
        # the rise-rate check: one window length for the batch (checked), the weights of
        # each set's period, the buffer of the last accepted forces and its fill
        self.n_rate = int(f("safety.force_rate_window")[0]) if m else 0
        h = self.n_rate // 2
        per_set = [rate_weights(h, T) for T in self.T.tolist()] if self.n_rate else []
        self.rate_w = [np.asarray(w) for w in zip(*per_set, strict=True)]
        self.rate_min = f("safety.force_rate_floor")  # an ideal sensor: sigma = 0
        self.reaction_time = f("safety.reaction_time")
        self.rbuf = np.zeros((m, self.n_rate))
        self.rcount = zeros.copy()
        self.vret = zeros.copy()  # a rise-rate stop's retract speed (0: retract_speed)

    def rise_rate(self, f_out, watched):
        """``SafetySupervisor._rise_rate`` for every set: push, then ``(r_1, r_2)``
        (-inf where the window is not full)."""
        n = self.n_rate
        buf = self.rbuf
        buf[:, :-1] = buf[:, 1:]
        buf[:, -1] = f_out
        self.rcount = np.where(watched, np.minimum(self.rcount + 1.0, float(n)), 0.0)
        h = n // 2
        r1 = r2 = 0.0
        for i in range(h):  # the system's order of the sums
            r1 = r1 + self.rate_w[i] * buf[:, i]
            r2 = r2 + self.rate_w[i] * buf[:, h + i]
        full = self.rcount >= n
        return np.where(full, r1, -np.inf), np.where(full, r2, -np.inf)

    def status(self) -> np.ndarray:
        """The ``status`` output ``[mode, events, code, value, stop code, in contact]``."""
        return np.stack([self.mode, self.events, self.code, self.value, self.stop,
                         self.contact])

    def engaged(self) -> np.ndarray:
        return self.mode == Mode.FORCE

    def emitted(self, x_c):
        """``(x_out, bad_code, bad_value)``: the command output for the controller's
        ``x_c``; ``bad_code`` is None when every command is accepted, else 0 where one is."""
        mode = self.mode
        force = mode == Mode.FORCE
        d_step = x_c - self.xcprev
        d_off = x_c - self.xmeas
        bad_step = np.abs(d_step) > self.max_step  # False for a NaN (the first) xcprev
        bad_off = np.abs(d_off) > self.max_offset
        finite = np.isfinite(x_c)
        code = value = None
        if bad_step.any() or bad_off.any() or not finite.all():
            bad_step &= np.isfinite(self.xcprev)
            nonfinite = ~finite
            code = np.where(nonfinite, Event.COMMAND_NONFINITE,
                            np.where(bad_step, Event.COMMAND_STEP,
                                     np.where(bad_off, Event.COMMAND_OFFSET, 0)))
            code = np.where(force, code, 0)
            value = np.where(nonfinite, x_c, np.where(bad_step, d_step, d_off))
            if not code.any():
                code = value = None
        all_force = bool(force.all())
        if all_force:
            x_out = x_c if code is None else np.where(code != 0, self.xcmd, x_c)
            return x_out, code, value
        backing = (mode == Mode.RETRACT) | (mode == Mode.STOPPING)
        back = self.xcmd - (self.retract_T if not self.vret.any()
                            else np.where(self.vret > 0, self.vret * self.T, self.retract_T))
        back = np.where(self.target > back, self.target, back)  # max(back, target)
        accepted = x_c if code is None else np.where(code != 0, self.xcmd, x_c)
        # the re-approach: held while confirming, back to the surface last seen, then on
        # (at speed while more than the stand-off before it); the approach: at speed
        to_surface = self.xcmd - self.retract_T
        to_surface = np.where(self.xsurf > to_surface, self.xsurf, to_surface)
        far = np.isfinite(self.xsurf) & (self.xcmd < self.xsurf - self.standoff)
        on = self.xcmd + np.where(far, self.speed_T, self.reapproach_T)
        re = np.where(self.confirm > 0, self.xcmd,
                      np.where(self.back > 0, to_surface, on))
        ap = np.where(self.confirm > 0, self.xcmd, self.xcmd + self.speed_T)
        x_out = np.where(force, accepted,
                         np.where(mode == Mode.REAPPROACH, re,
                                  np.where(mode == Mode.APPROACH, ap,
                                           np.where(backing, back, self.xcmd))))
        return x_out, code, value

    def classify(self, f):
        """``(f_out, valid, spike, glitch)``: the force output and how the sample is taken
        (``spike`` None when no sample is held back; ``glitch`` the held jumps beyond the
        limit, or None)."""
        valid = np.isfinite(f)
        all_valid = bool(valid.all())
        spike = np.abs(f - self.fprev) > self.spike_step  # False for a NaN (first) fprev
        glitch = None
        if spike.any():
            glitch = valid & spike & (f > self.force_limit) & (self.glitch == 0)
            spike &= (valid & (self.mode == Mode.FORCE) & (f <= self.force_limit)
                      & (self.reject < self.max_reject))
            spike |= glitch
            if not glitch.any():
                glitch = None
        if not spike.any():
            spike = None
        if spike is None:
            f_out = f if all_valid else np.where(valid, f, self.fgood)
        else:
            f_out = np.where(valid & ~spike, f, self.fgood)
        return f_out, valid, spike, glitch

    def update(self, f, x, x_c, t, emitted, classified):
        """The periodic update; returns ``(logged, code, value, ended)``: the mask of sets
        that log an event this period (or None), its code and value, and the mask of
        sets the supervisor ends here (or None)."""
        x_out, bad_code, bad_value = emitted
        f_out, valid, spike, glitch = classified
        mode0 = self.mode
        mode = mode0.copy()
        all_valid = bool(valid.all())
        events = []  # (mask, code, value) in the order the system appends them

        def event(mask, code, value):
            events.append((mask, code, value))

        def stop(mask, code, value, v_retract=None):
            if not mask.any():
                return
            event(mask, code, value)
            sel = mask & (mode != Mode.STOPPING) & (mode != Mode.STOPPED)
            if v_retract is not None:
                self.vret[sel] = v_retract[sel]
            mode[sel] = Mode.STOPPING
            self.stop[sel] = code[sel] if np.ndim(code) else code
            self.stopvalue[sel] = value[sel] if np.ndim(value) else value
            self.xcmd[sel] = x[sel]
            self.target[sel] = x[sel] - self.retract_distance[sel]

        def resume(mask):
            force = (self.contact != 0) | (self.controller_approach & (self.expect == 0))
            back = mask & ~force
            self.xcmd[back] = x[back]
            self.travel[back] = 0.0
            self.confirm[back] = 0.0
            self.back[back] = np.where(np.isfinite(self.xsurf[back])
                                       & (x[back] > self.xsurf[back]), 1.0, 0.0)
            mode[mask & force] = Mode.FORCE
            mode[back] = Mode.REAPPROACH

        in_force = mode0 == Mode.FORCE
        if not in_force.all():
            moving0 = (mode0 == Mode.APPROACH) | (mode0 == Mode.REAPPROACH)
            ahead = x_out - self.xcmd
            self.travel = np.where(moving0 & (ahead > 0), self.travel + ahead, self.travel)
        self.xcmd = x_out.copy()  # stop() and resume() write into it
        self.xcprev = (x_c if bad_code is None
                       else np.where(in_force & (bad_code != 0), self.xcprev, x_c))

        # the sensor's sample
        after_glitch = self.glitch > 0
        if spike is None:
            taken = valid
        else:
            taken = valid & ~spike
            counted = spike if glitch is None else spike & ~glitch
            self.reject = np.where(counted, self.reject + 1, self.reject)
            if glitch is not None:
                self.glitch = np.where(glitch, 1.0, self.glitch)
            event(spike, Event.SPIKE_REJECTED, f - self.fprev)
        if self.glitch.any():
            self.glitch = np.where(taken, 0.0, self.glitch)
        if self.reject.any():
            accepted = taken & (self.reject >= self.max_reject)
            if accepted.any():
                event(accepted, Event.JUMP_ACCEPTED, self.reject.copy())
            self.reject = np.where(taken, 0.0, self.reject)
        if all_valid and spike is None:
            self.fgood = self.fprev = f
            if self.invalid.any():
                self.invalid = np.zeros_like(self.invalid)
        else:
            self.fgood = np.where(taken, f, self.fgood)
            self.fprev = np.where(taken, f, self.fprev)
            self.invalid = np.where(valid, 0.0, self.invalid + 1)

        # limits, every mode, on the raw valid reading (a jump beyond them held once: a
        # glitch; after one, not what the position implies: an implausible reading)
        beyond = valid & (f > self.force_limit)
        if glitch is not None:
            beyond &= ~glitch
        if beyond.any():
            known = (self.kest > 0) & np.isfinite(self.xsurf)
            implied = np.where(known, np.maximum(self.kest * (x - self.xsurf), 0.0), np.inf)
            odd = after_glitch & (implied < 0.5 * f) & (f - implied > self.spike_step)
            stop(beyond, np.where(odd, Event.IMPLAUSIBLE, Event.FORCE_LIMIT), f)
        if bad_code is not None:
            stop(bad_code != 0, bad_code, bad_value)
        if self.n_rate:
            watched = valid & (f_out > self.contact_force) & (
                (mode == Mode.FORCE) | (mode == Mode.REAPPROACH) | (mode == Mode.TOUCHDOWN))
            r1, r2 = self.rise_rate(f_out, watched)
            with np.errstate(invalid="ignore"):  # -inf - -inf: the window is not full
                fast = (watched & (r1 > self.rate_min) & (r2 >= RATE_SUSTAINED * r1)
                        & (f_out + r2 * self.reaction_time > self.force_limit))
            if fast.any():
                with np.errstate(divide="ignore", invalid="ignore"):
                    v = np.where(self.kest > 0, r2 / self.kest - (x - self.xmeas) / self.T,
                                 0.0)
                v = np.minimum(np.maximum(self.retract_speed, v), self.max_step / self.T)
                stop(fast, Event.FORCE_RATE, r2, v)

        force_now = mode == Mode.FORCE
        if all_valid and force_now.all():
            c4 = force_now
            c1 = c2 = c3 = c5 = None
        else:
            lost_time = self.invalid * self.T
            moving = (mode == Mode.APPROACH) | (mode == Mode.REAPPROACH)
            c1 = (force_now | moving) & ~valid
            c2 = ~c1 & (mode == Mode.HOLD)
            c3 = ~c1 & ~c2 & moving
            c4 = ~c1 & ~c2 & ~c3 & force_now
            c5 = (~c1 & ~c2 & ~c3 & ~c4 & ((mode == Mode.RETRACT) | (mode == Mode.STOPPING))
                  & (x_out <= self.target))
        if c1 is not None and c1.any():
            lost = c1 & (lost_time >= self.timeout)
            stop(lost, Event.SENSOR_LOST, lost_time)
            hold = c1 & ~lost
            mode[hold] = Mode.HOLD
            event(hold, Event.SENSOR_INVALID, f)
        if c2 is not None and c2.any():
            back = c2 & valid
            resume(back)
            event(back, Event.SENSOR_BACK, f)
            stop(c2 & ~valid & (lost_time >= self.timeout), Event.SENSOR_LOST, lost_time)
        contact_now = valid & (f_out > self.contact_force)
        if c3 is not None and c3.any():
            self.back = np.where(c3 & (self.back > 0) & (x_out <= self.xsurf), 0.0,
                                 self.back)
            above = c3 & contact_now
            self.confirm = np.where(above, self.confirm + 1, self.confirm)
            touch = above & (self.confirm >= self.confirm_n)
            mode[touch] = Mode.FORCE
            self.contact[touch] = 1.0
            self.expect[touch] = 1.0
            self.low[touch] = self.confirm[touch] = self.back[touch] = 0.0
            first = touch & (self.kest <= 0)
            self.xc1[first], self.fc1[first] = x[first], f_out[first]
            unseen = touch & ~np.isfinite(self.xsurf)
            self.xsurf[unseen] = x[unseen]
            event(touch, Event.CONTACT, f_out)
            false = c3 & ~contact_now & (self.confirm > 0) & taken
            event(false, Event.FALSE_CONTACT, f_out)
            self.confirm[false] = 0.0
            stop(c3 & ~touch & (self.travel >= self.max_travel), Event.NO_CONTACT,
                 self.travel)
        if c4.any():
            unexpected = c4 & (self.expect == 0)
            if unexpected.any():
                above = unexpected & contact_now
                self.confirm = np.where(above, self.confirm + 1,
                                        np.where(unexpected, 0.0, self.confirm))
                first = above & (self.confirm >= self.confirm_n)
                self.expect[first] = 1.0
                self.contact[first] = 1.0
                self.confirm[first] = 0.0
                new = first & (self.kest <= 0)
                self.xc1[new], self.fc1[new] = x[new], f_out[new]
                event(first, Event.CONTACT, f_out)
            # where the surface is seen (the stiffness from the first contact's secant)
            seen = c4 & (self.expect != 0) & taken & (f_out > self.loss_force)
            if seen.any():
                secant = (seen & (self.kest <= 0) & (f_out >= 2.0 * self.fc1 + 1.0)
                          & (x > self.xc1))
                self.kest = np.where(secant, (f_out - self.fc1) / (x - self.xc1), self.kest)
                self.xsurf = np.where(seen, np.where(self.kest > 0, x - f_out / self.kest, x),
                                      self.xsurf)
            low = c4 & (self.expect != 0) & valid & (f_out < self.loss_force)
            if low.any():
                self.low = np.where(low, self.low + 1, np.where(c4, 0.0, self.low))
                gone = low & (self.low * self.T >= self.loss_time)
                if gone.any():
                    self.contact[gone] = 0.0
                    self.low[gone] = 0.0
                    resume(gone)
                    event(gone, Event.CONTACT_LOST, f_out)
            elif self.low.any():
                self.low = np.where(c4, 0.0, self.low)
        if c5 is not None and c5.any():
            done = c5 & (mode == Mode.RETRACT)
            mode[done] = Mode.DONE
            event(done, Event.RETRACTED, x_out)
            mode[c5 & (mode == Mode.STOPPING)] = Mode.STOPPED
        if self.any_retract:
            ending = (((mode == Mode.FORCE) | (mode == Mode.APPROACH)
                       | (mode == Mode.REAPPROACH) | (mode == Mode.HOLD))
                      & self.retract & (t >= self.program_end))
            if ending.any():
                mode[ending] = Mode.RETRACT
                self.xcmd[ending] = x[ending]
                self.target[ending] = x[ending] - self.retract_distance[ending]
                event(ending, Event.PROGRAM_END, t)

        self.mode = mode
        self.xmeas = x
        ended = None
        if not (mode == Mode.FORCE).all():
            ended = (mode == Mode.STOPPED) | (mode == Mode.DONE)
            if not ended.any():
                ended = None
        events = [e for e in events if e[0].any()]
        if not events:
            return None, None, None, ended
        # one event a period is logged: the first stop event, else the first event
        m = mode.size
        first_code, first_value = np.zeros(m), np.zeros(m)
        stop_code, stop_value = np.zeros(m), np.zeros(m)
        for mask, code, value in events:
            code_a = np.broadcast_to(code, (m,))
            value_a = np.broadcast_to(value, (m,))
            sel = mask & (first_code == 0)
            first_code[sel], first_value[sel] = code_a[sel], value_a[sel]
            is_stop = np.isin(code_a, list(STOP_EVENTS))
            sel = mask & is_stop & (stop_code == 0)
            stop_code[sel], stop_value[sel] = code_a[sel], value_a[sel]
        logged = first_code != 0
        code = np.where(stop_code != 0, stop_code, first_code)
        value = np.where(stop_code != 0, stop_value, first_value)
        self.events = np.where(logged, self.events + 1, self.events)
        self.code = np.where(logged, code, self.code)
        self.value = np.where(logged, value, self.value)
        return logged, code, value, ended
