"""Many walks on heyoka's SIMD batch integrator: each lane walks its own row, in rounds.

A round integrates every lane from where it is to its next *stop*: a phase guard with a jump or a
change of field (a knee strike), heel strike, or a fall. A lane that reaches its stop is frozen
(its ``run`` parameter set to 0: its field, its clock and its falls are then constant) by the
event's callback, which does nothing else; a phase guard without a jump or a change of field
(mid-stance) just opens the next gate in its callback. The round's ``propagate_until`` returns once
every lane has stopped, and the work between rounds is vectorised over the lanes: the compiled jumps
(one call for all lanes), the start checks, the inputs of the next step, and the lanes whose row is
done take the next row. So Python runs per round and per lane-event only in the two tiny callbacks,
not per Taylor step.

The time each lane spent in its step is a state, the clock ``c' = run * CLOCK_RATE``, so that no
callback asks heyoka for the time. Each lane's arithmetic is its own (its steps, its events, its
restarts at its own stops), so a row's result does not depend on the other rows, which lane it
took, or which thread ran it.
"""

from __future__ import annotations

import threading

import heyoka as hy
import numpy as np

from bipedlab.passive.dynamics._heyoka_system import CLOCK_RATE, START_TIME, HeyokaSystem
from bipedlab.passive.dynamics._results import fall_reasons
from bipedlab.passive.models.base import START_TOL, WalkerModel

#: lanes of the batch integrator (a multiple of the SIMD width: fewer stops per lane-step)
BATCH_LANES = 8 * max(1, hy.recommended_simd_size())
_EV_DIR = {
    1: hy.event_direction.positive,
    -1: hy.event_direction.negative,
    0: hy.event_direction.any,
}
_TIME_LIMIT = int(hy.taylor_outcome.time_limit)
_SUCCESS = int(hy.taylor_outcome.success)
_LOCAL = threading.local()


class _PhaseEvent:
    """Callback of the phase event in a lane: open the next guard (a pass-through guard), or
    freeze the lane at its stop (``stop = 0``); the other lanes go on."""

    def __call__(self, ta, d_sgn, lane: int) -> bool:
        w = _LOCAL.walk
        if w.clock[lane] - w.clock0[lane] <= w.start_clock:
            return True  # on the guard at the phase's start: no crossing (START_TIME)
        i = w.phase[lane]
        w.gates[i][lane] = 0.0
        if w.through[i]:
            w.gates[i + 1][lane] = 1.0
            w.phase[lane] = i + 1
        else:
            w.run[lane] = 0.0
            w.stop[lane] = 0
        return True


class _FallEvent:
    """Callback of a fall guard in a lane: freeze it with the fall's code."""

    def __init__(self, code: int):
        self.code = code

    def __call__(self, ta, d_sgn, lane: int) -> bool:
        w = _LOCAL.walk
        if w.stop[lane] < 0:
            w.stop[lane] = self.code
            w.run[lane] = 0.0
            w.gates[w.phase[lane]][lane] = 0.0
        return True


def build_batch(c, s: HeyokaSystem):
    """The batch integrator of a :class:`~._heyoka.Compiled` (``BATCH_LANES`` lanes).

    State: ``x`` then the clock; parameters: the scalar integrator's, then ``run``.
    """
    run = hy.par[c.n_par]
    clock = hy.make_vars("clock")
    sys = [(v, run * e) for v, e in zip(s.x, s.fields)] + [(clock, run * CLOCK_RATE)]
    reasons = fall_reasons(c.model)
    ev = []
    for j, (e, d) in enumerate(s.batch_events):
        if j < s.n_phase_events:
            cb = _PhaseEvent()
        else:
            cb = _FallEvent(reasons.index(s.event_falls[j - s.n_phase_events]))
        ev.append(hy.t_event_batch(e, direction=_EV_DIR[d], callback=cb))
    B = BATCH_LANES
    return hy.taylor_adaptive_batch(
        sys,
        np.zeros((c.n_x + 1, B)),
        tol=c.tol,
        pars=np.zeros((c.n_par + 1, B)),
        t_events=ev,
        compact_mode=c.compact,  # as the variational integrator: full mode for a small system
    )


class _Walk:
    """What the callbacks of one thread's batch read and write (rows of heyoka's parameter and
    state views: one index a write): per lane its gates, ``run`` and clock, and its phase, its stop
    (-1 while it runs, 0 at its phase guard, else a fall's code) and its clock at the start of the
    round."""

    def __init__(self, c, pv, sv, B: int):
        self.gates = [pv[c.g0 + i] for i in range(c.n_ph)]
        self.run = pv[c.n_par]
        self.clock = sv[c.n_x]
        self.start_clock = START_TIME * CLOCK_RATE
        # lists, not arrays: a callback's item access costs a third less (set per round)
        self.clock0 = [0.0] * B
        self.phase = [0] * B
        self.stop = [-1] * B
        # a phase guard the lane passes without stopping: no jump, the same field after it
        self.through = [
            c.jump_kind[i] == "none" and not c.field_changes[i] for i in range(c.n_ph - 1)
        ] + [False]


def walk_lanes(
    c,
    model: WalkerModel,
    X: np.ndarray,
    slope: float,
    n_steps: int,
    UFF: np.ndarray,
    K: np.ndarray,
    xr: np.ndarray,
    t_max: float,
):
    """Walk the rows of ``X`` on this thread's batch integrator, ``BATCH_LANES`` at a time.

    Parameters
    ----------
    c : Compiled
        The model's compiled object.
    model : WalkerModel
        The walker.
    X : numpy.ndarray
        Initial post-impact states ``(m, n_x)``, rad and rad/s.
    slope : float
        Slope angle, rad.
    n_steps : int
        Steps per row.
    UFF, K, xr : numpy.ndarray
        Feedforward inputs ``(m, n_u)`` (N m), gain ``(n_u, n_x)`` and reference state ``(n_x,)``:
        ``u_k = UFF - K (x_k - xr)``.
    t_max : float
        No heel strike within this (s) in a step ends a row with ``no_heel_strike``.

    Returns
    -------
    tuple
        ``(steps, codes, x, time)`` as :class:`~bipedlab.passive.dynamics.BatchWalk`.
    """
    m = X.shape[0]
    B = BATCH_LANES
    nx, nu, n_ph, nk, g0, run = c.n_x, c.n_u, c.n_ph, c.n_k, c.g0, c.n_par
    last = n_ph - 1
    reasons = fall_reasons(model)
    code_nhs, code_fail = len(reasons) - 2, len(reasons) - 1
    steps = np.zeros(m, dtype=np.int64)
    codes = np.zeros(m, dtype=np.int64)
    t_walk = np.zeros(m)
    x_out = X.copy()
    if n_steps == 0 or m == 0:
        return steps, codes, x_out, t_walk
    ta, _ = c.integrator("batch")
    pv, sv = ta.pars, ta.state  # views (n_par + 1, B) and (n_x + 1, B)
    w = _LOCAL.walk = _Walk(c, pv, sv, B)
    phase = np.zeros(B, dtype=np.int64)  # the lanes' phases (the callbacks' list, per round)
    kv = c.k_values(model.p)
    pv[:] = 0.0
    pv[:nk] = kv[:, None]
    pv[nk] = slope
    # the compiled functions' inputs per lane: x, k, slope, U, K (row-major), x_ref
    u0 = nx + nk + 1
    inp = np.zeros((u0 + nu + nu * nx + nx, B))
    inp[nx : u0 - 1] = kv[:, None]
    inp[u0 - 1] = slope
    inp[u0 + nu : u0 + nu + nu * nx] = K.reshape(-1)[: nu * nx, None]  # no input: K is 1 x n_x
    inp[u0 + nu + nu * nx :] = xr[:, None]
    u_rows = slice(nk + 1, nk + 1 + nu)
    n_start = len(c.start_info)
    start_codes = [reasons.index(name) for name, _, _ in c.start_info]
    mids = any(not t for t in w.through[:-1])  # a lane may stop before heel strike
    row = np.full(B, -1, dtype=np.int64)  # the row each lane walks (-1: idle)
    xs = np.zeros((nx, B))  # where each lane's next segment starts
    tau = np.zeros(B)  # the time each lane has spent in its step, s
    lsteps = np.zeros(B, dtype=np.int64)  # steps of the lane's row so far
    ltime = np.zeros(B)  # and the time they took, s
    stop_init = np.full(B, IDLE, dtype=np.int64)  # -1 where a lane walks
    zeros = np.zeros(B)
    tf = np.zeros(B)
    nxt = 0

    def finish(lanes, code, x_end) -> None:
        """The rows of ``lanes`` (a mask) end with ``code`` (an array or a number) at ``x_end``."""
        rr = row[lanes]
        steps[rr] = lsteps[lanes]
        t_walk[rr] = ltime[lanes]
        codes[rr] = code if np.ndim(code) == 0 else code[lanes]
        x_out[rr] = x_end[:, lanes].T

    def start_falls(out: np.ndarray, lanes: np.ndarray) -> np.ndarray:
        """The code of the start fall of each lane (-1: none) from the start checks ``out``."""
        code = np.full(B, -1, dtype=np.int64)
        if n_start:
            for j, (_, at_rest, d) in enumerate(c.start_info):
                g, g1, g2 = out[3 * j], out[3 * j + 1], out[3 * j + 2]
                if at_rest:  # at rest on the guard, accelerated across it
                    hit = (np.abs(g1) <= START_TOL) & (d * g2 > 0.0)
                else:  # moving across it
                    hit = d * g1 > START_TOL
                code[hit & (np.abs(g) <= START_TOL) & (code < 0)] = start_codes[j]
        elif c.python_start:
            for lane in np.flatnonzero(lanes):
                name = model.start_fall(xs[:, lane].copy(), slope)
                if name is not None:
                    code[lane] = reasons.index(name)
        code[~lanes] = -1
        return code

    def go(lanes: np.ndarray, u) -> None:
        """Start the step of ``lanes`` (a mask) from ``xs`` with the inputs ``u`` (n_u, B)."""
        if nu:
            np.copyto(pv[u_rows], u, where=lanes)
        np.copyto(pv[g0], 1.0, where=lanes)
        np.copyto(pv[run], 1.0, where=lanes)
        np.copyto(phase, 0, where=lanes)
        np.copyto(tau, 0.0, where=lanes)
        np.copyto(tf, t_max, where=lanes)

    def refill(lanes: np.ndarray) -> None:
        """The ``lanes`` (a mask) take the next rows (idle when none is left) and start them."""
        nonlocal nxt
        while lanes.any():
            new = np.zeros(B, dtype=bool)
            for lane in np.flatnonzero(lanes):
                pv[g0 : g0 + n_ph, lane] = 0.0
                if nxt < m:
                    row[lane] = nxt
                    xs[:, lane] = X[nxt]
                    inp[u0 : u0 + nu, lane] = UFF[nxt, :nu]
                    lsteps[lane] = 0
                    ltime[lane] = 0.0
                    stop_init[lane] = -1
                    nxt += 1
                    new[lane] = True
                else:
                    row[lane] = -1
                    xs[:, lane] = 0.0
                    pv[run, lane] = 0.0
                    stop_init[lane] = IDLE
                    tf[lane] = 0.0
            if not new.any():
                return
            out = None
            if c.begin_fun is not None:
                inp[:nx] = xs
                out = c.begin_fun(inp)
            code = start_falls(out[nu:] if out is not None else None, new)
            lanes = new & (code >= 0)
            if lanes.any():
                finish(lanes, code, xs)
            go(new & ~lanes, out[:nu] if nu else None)

    refill(np.ones(B, dtype=bool))
    while (row >= 0).any():
        sv[:nx] = xs
        sv[nx] = tau * CLOCK_RATE
        w.clock0 = sv[nx].tolist()
        w.phase = phase.tolist()
        w.stop = stop_init.tolist()
        ta.set_time(zeros)
        ta.reset_cooldowns()
        x_fail = {}
        while True:
            ta.propagate_until(tf - tau)
            stop = np.array(w.stop, dtype=np.int64)
            free = stop == -1
            if not free.any():  # the common case: every lane stopped in a callback
                break
            oc = np.array([int(q[0]) for q in ta.propagate_res], dtype=np.int64)
            failed = free & (oc != _SUCCESS) & (oc != _TIME_LIMIT)
            for lane in np.flatnonzero(failed):  # non-finite state: record it, freeze the lane
                x_fail[lane] = np.array(sv[:, lane])
                w.stop[lane] = code_fail
                sv[:, lane] = 0.0
                pv[run, lane] = 0.0
                pv[g0 : g0 + n_ph, lane] = 0.0
            # a lane that neither stopped nor reached t_max: the batch stopped on another lane's
            # error; go on with it
            if not (free & ~failed & (oc == _SUCCESS)).any():
                stop = np.array(w.stop, dtype=np.int64)
                break
        phase = np.array(w.phase, dtype=np.int64)
        inp[:nx] = sv[:nx]
        t_end = sv[nx] / CLOCK_RATE
        for lane, xf in x_fail.items():
            inp[:nx, lane] = xf[:nx]
        heel = (stop == 0) & (phase == last) if mids else stop == 0
        ended = (stop != 0) & (stop != IDLE)  # falls, failures, and no stop before t_max
        if ended.any():
            ltime += np.where(ended, t_end, 0.0)
            finish(ended, np.where(stop < 0, code_nhs, stop), inp[:nx])
        if mids:
            mid = (stop == 0) & (phase < last)
            if mid.any():
                for i in range(last):
                    lanes = mid & (phase == i)
                    if not lanes.any():
                        continue
                    kind = c.jump_kind[i]
                    if kind == "lock":
                        np.copyto(xs, c.lock_funs[i](inp[:u0])[:nx], where=lanes)
                    elif kind == "python":
                        g = model.phase_guards()[i]
                        for lane in np.flatnonzero(lanes):
                            xs[:, lane] = g.jump(inp[:nx, lane].copy())
                    else:
                        np.copyto(xs, inp[:nx], where=lanes)
                    np.copyto(tau, t_end, where=lanes)
                    pv[g0 + i + 1, lanes] = 1.0
                    pv[run, lanes] = 1.0
                    phase[lanes] = i + 1
        if heel.any():
            if c.heel_begin_fun is not None:
                # over all lanes, so that each lane goes through the same (SIMD) code path of the
                # compiled function whichever lanes strike together
                out = c.heel_begin_fun(inp)
                np.copyto(xs, out[:nx], where=heel)
                out = out[nx + 2 :]
            else:
                for lane in np.flatnonzero(heel):
                    xs[:, lane] = model.impact(inp[:nx, lane].copy())
                out = None
                if c.begin_fun is not None:
                    inp[:nx] = xs
                    out = c.begin_fun(inp)
            lsteps += heel
            ltime += np.where(heel, t_end, 0.0)
            done = heel & (lsteps >= n_steps)
            if n_start or c.python_start:
                code = start_falls(out[nu:] if out is not None else None, heel & ~done)
                fell = code >= 0
                if fell.any():
                    finish(fell, code, xs)
                    done |= fell
            if done.any():
                finish(done & (lsteps >= n_steps), 0, xs)
                ended |= done
                heel &= ~done
            go(heel, out[:nu] if nu else None)
        if ended.any():
            refill(ended)
    return steps, codes, x_out, t_walk


#: the stop of an idle lane (it walks no row)
IDLE = 2**31
