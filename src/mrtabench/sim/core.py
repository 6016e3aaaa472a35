"""The robot shell's event loop in compiled code, for trials of quiet or silent teams and of
the four consensus allocators (CBAA, ACBBA, PI, HIPC) and DMCHBA.

Between two decisions of a learned policy (:mod:`mrtabench.envs`) nothing but the shell
runs: robots turn, announce, move, publish their state reports and intents through the
bus and the loss model, sense, plan paths and keep their safety rules. In Python that is
~60 us per event and ~8 events per decision (docs/design.md, "Where the time still
goes"), which bounded the environments at ~2,000 decisions/s. This module runs the same
loop over arrays with Numba and returns to Python only when a robot must decide.

It is an exact re-implementation of :class:`~mrtabench.sim.shell.Simulation` for the
trials it accepts (:func:`supports`): a static, homogeneous mission on the empty grid,
no tracer, compute-aware timing off, the compiled planner, one of the four built-in loss
models, and allocators that send no protocol messages (or the consensus ones, below): quiet ones, whose only hooks
with an effect are ``plan`` and ``on_target_removed`` (:attr:`Allocator.quiet`:
``PolicyAllocator`` without learned messages or a companion), or silent ones, whose
``on_collision_event`` and ``recover`` change their own state too and whose collision
answer is declared (:attr:`Allocator.silent`: DMCHBA's rules under a subclass). The learning environments and
``run_trial`` (so campaigns of such allocators) use it. The Python shell stays the
reference: ``tests/integration/test_compiled_core.py`` runs both on the same trials and
checks the records, the robot and target tables and every decision's observation equal.

A team of :class:`~mrtabench.allocators.cbaa.CBAA`, :class:`~mrtabench.allocators.acbba.ACBBA`
(the published table), :class:`~mrtabench.allocators.pi.PI` (the published merge) or
:class:`~mrtabench.allocators.hipc.HIPC` robots runs here whole: the allocator's tables
(claims, bundles, outboxes, last records sent, HIPC's plan key and prediction trackers)
are arrays of the loop and its ``plan``, ``flush``, ``receive`` and hooks are compiled
statement for statement, so its messages travel the compiled bus and the trial never
returns to Python (a nominal CBAA trial delivers ~1,100 copies and flushes ~150 times;
returning to Python for each would cost what the loop saves). So does a
:class:`~mrtabench.allocators.dmchba.DMCHBA` team (no messages, but a view and a hook
replay per decision were most of its trial), whose clone-Hungarian solve is
:func:`lsap`, SciPy's assignment ties included. The Python classes stay
the reference (``tests/integration/test_compiled_consensus.py``). Allocator
work is timed by the loop with the monotonic clock ``time.perf_counter`` reads, around the
same calls the Python shell times, so ``alloc_time_s`` measures the compiled code; the
Python allocator objects are not moved on (as the generators are not). The kernels live in this file because Numba's
disk cache checks only a cached function's own source file: a loop compiled against
kernels in another module could keep running their old code after an edit there.

How it stays exact:

* State is imported from a started :class:`Simulation` (robots, wake queue, bus queue,
  counters) and the records are written back into its recorder and bus at every return.
* Random draws: every stream the loop uses (the shell's, the bus delays', the loss
  model's, each robot's quarantine stream) is a buffer of the values the Python objects
  would hand out next, in order (a generator's ``random(k)`` blocks are its single draws
  in order). Before each event the loop checks that every buffer holds enough for one
  event and otherwise returns so that Python tops it up; an event never stops half way.
* Floating-point expressions are written in the Python shell's operation order.
* Heaps pop by unique ``(time, sequence)`` keys, so any correct heap pops the same order.
* ``on_target_removed`` calls, and a silent allocator's ``on_collision_event`` and
  ``recover`` calls, are logged (robot, target, which hook, time, what the robot's view
  is made of) and replayed in order, with the view Python would have built, before the
  next decision is handed out. The loop applies a silent allocator's declared collision
  answer (:attr:`Allocator.collision_clears_goal`) at once; the replay checks it.

Once a simulation is driven here it must not be stepped by :meth:`Simulation.advance`
again: the Python objects' generators are not moved on.
"""

from __future__ import annotations

import math
from functools import lru_cache
from types import MappingProxyType

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from .. import twins
from ..allocators.base import EPS, REWARD, RobotView
from ..allocators.acbba import ACBBA, AcbbaRecord
from ..allocators.cbaa import CBAA, CbaaDelta
from ..allocators.dmchba import COMMIT_DEPTH as DMCHBA_DEPTH, DMCHBA
from ..allocators.dmchba import PSEUDO_TASK_COST as DMCHBA_PSEUDO_COST, TIE_BUDGET as DMCHBA_TIE_BUDGET
from ..allocators.hipc import BAD_PREDICTION_LIMIT, HIPC, HipcRecord
from ..allocators.pi import PI, PiRecord
from ..comms.bus import ALLOC, INTENT, STATE, IntentMessage, StateMessage
from ..comms.encoding import encoded_size
from ..comms.models import Bernoulli, GilbertElliott, Ideal, Rayleigh
from .planner_fast import BLOCKED, STATIC, TARGETS, VISITED, astar_masks, path_offset
from .robot import ANNOUNCE, MOVE, PLAN, TURNING
from .shell import checked_goal

_new_object, _set_attribute = object.__new__, object.__setattr__

# -- array layouts --------------------------------------------------------------------------------
#: Columns of the per-robot integer table ``rob``.
(CELL, HEAD, GOAL, PHASE, TURNS, TSTEP, NEXT, GDIST, MOVED, SSEQ, ISEQ, ANNSET, ANNCELL, ANNINT,
 STEPS_, COMPL, COLL, QUAR, STALL, PFAIL, HASQ, TEMP) = range(22)
N_TEMP = 4  # temporarily blocked cells a robot can hold (one in practice: it re-plans after a block)
ROB_COLS = TEMP + N_TEMP
#: Fields of the per-(robot, peer) table ``peer``.
PSEQ, PLIVE, ISEEN, ILOC, INEXT, SEEN, PLOC, PNEXT = range(8)
#: Fields of the per-(robot, target) table ``rt``.
ACTIVE, QLEVEL, GBLOCKS = range(3)
#: Columns of the bus heap's integer table. ``B_VAL`` holds a float (a bid), written and read
#: through the table's float64 view (``K_BUS_F``): the heap moves it with the rest of the row.
#: An allocator message also carries a stamp and a list of target indices (an ACBBA bundle;
#: ``B_LEN`` -1: none) in the row itself, ``B_LIST`` onwards (the row is as wide as the list can be).
B_SEQ, B_RECV, B_CAT, B_SEND, B_LOC, B_INT, B_MSEQ, B_VAL, B_STAMP, B_LEN, B_LIST = range(11)
#: Scalars of ``state`` (int64).
(S_WANT, S_REMAIN, S_DUPV, S_EVENTS, S_STAG, S_COUNTED, S_WSIZE, S_WSEQ, S_BSIZE, S_BSEQ, S_PUB_ST,
 S_PUB_IN, S_DELIV, S_DROP, S_PENDING, S_LOGN, S_TERM, S_PUB_AL, S_STAMP, S_BYTES_AL) = range(20)
#: Scalars of ``fstate`` (float64).
F_NOW, F_LASTC = range(2)
#: Configuration floats ``cfg``.
(C_TURN, C_SETTLE, C_MMEAN, C_MJIT, C_MMIN, C_MMAX, C_BACKOFF, C_IDLE, C_DELAY, C_DJIT, C_QJIT, C_STALL,
 C_PDROP, C_PGG, C_PBB) = range(15)
#: Configuration integers ``icfg``.
(I_BLOCKS, I_MAXEV, I_MAXSTAG, I_SENSE_REST, I_MODEL, I_G, I_HOOKS, I_CLEARS, I_ALLOC, I_RELEASES, I_CANCELS,
 I_TIMED, I_NEED, I_COPIES, I_DEPTH, I_LAMPORT, I_IDENTICAL, I_RESETREL, I_WIDTH) = range(19)
#: Who decides (``icfg[I_ALLOC]``): the Python allocators (quiet or silent ones), or the tables
#: here of CBAA, ACBBA, PI or HIPC.
A_PYTHON, A_CBAA, A_ACBBA, A_PI, A_HIPC, A_DMCHBA = range(6)
#: Loss model kinds.
M_IDEAL, M_BERNOULLI, M_GE, M_RAYLEIGH = range(4)
#: Stream rows of the random buffer: the shell's, the bus delays', the loss model's, then one per robot.
R_SHELL, R_BUS, R_CHAN, R_ROBOT = range(4)
#: Return codes of :func:`run`.
DONE, DECIDE, REFILL, FLUSH_LOG, GROW = range(5)
#: Termination codes.
T_NONE, T_ALL, T_CAP, T_STAG = range(4)
TERMINATIONS = {T_ALL: "all_visited", T_CAP: "event_cap", T_STAG: "stagnation"}
CAT_STATE, CAT_INTENT, CAT_ALLOC = 0, 1, 2

#: Width of a random buffer. Every return to Python for a refill unboxes the table tuple again
#: (its 52 arrays): 256 -> 1024 cut a nominal CBAA trial's returns from ~11.5 to ~3.8
#: and its CPU time from 2.2 to 1.2 ms (values unused at the end are never read).
RANDOM_BLOCK = 1024
#: Columns of the hook log: robot, target (-1 for the other hooks), kind (below), cell, heading, goal,
#: quarantine flag, then the perceived peer cells.
LOG_PEERS = 7
#: Kinds of hook-log rows: a removal by a peer or by the robot itself (``by_self``), a
#: collision-prevention event, a stall recovery. Only trials of silent allocators log the last two.
LOG_REMOVED_BY_PEER, LOG_REMOVED_BY_SELF, LOG_COLLISION, LOG_RECOVER = range(4)
#: A compiled allocator's tables: ``K_AL_I``, ``K_AL_F`` per robot and target (int, float fields),
#: ``K_AL_L`` per robot and target a list, ``K_AL_R`` per robot (``AR_CALLS`` and the allocator's
#: own), ``K_PATH`` per robot a route of target indices. ``K_MSG`` is the stamp, list length and
#: list of the message being published, ``K_SIZES`` the wire bytes of an allocator message by list
#: length + 1 (0: no list), ``K_RX`` the bus row of the allocator message being delivered.
#:
#: CBAA's tables (``K_AL_I``, ``K_AL_F``, ``K_AL_R``). Each of the
#: Python allocator's dicts keyed by cell is a presence field, its values and an insertion stamp
#: (``state[S_STAMP]`` counts them), because the order of a dict's items decides the order of
#: the messages: the winner table (``CB_WIN`` -1 when absent, the bid ``CB_BID``), the outbox
#: (``CB_O*``), the last entry sent per cell (``CB_S*``, no order) and the learned releases (``CB_L*``).
(CB_WIN, CB_WSTAMP, CB_OHAS, CB_OWIN, CB_OREL, CB_OSTAMP, CB_SHAS, CB_SWIN, CB_SREL, CB_LHAS, CB_LWIN, CB_LREL,
 CB_LSTAMP) = range(13)
CB_BID, CB_OBID, CB_SBID, CB_LBID = range(4)
AR_CALLS, CBR_TASK = range(2)
#: ACBBA's tables (the published rules): claim table, outbox, resend, last record sent, removed cells.
(AC_PRES, AC_WIN, AC_STAMP, AC_OHAS, AC_OSTAMP, AC_RHAS, AC_RWIN, AC_RSTAMP, AC_SHAS, AC_SWIN, AC_SSTAMP, AC_SORDER,
 AC_SLEN, AC_REMOVED) = range(14)
AC_BID, AC_RBID, AC_SBID = range(3)
_, AC_CLOCK, AC_PLEN, PR_SIGLEN = range(4)  # K_AL_R after AR_CALLS (the last: PI's)
#: PI's last signature sent, entry j in row j of the robot's per-target fields (see _pi_rescore).
PI_SIGCELL, PI_SIGBID = AC_REMOVED + 1, AC_BID + 1
#: ACBBA's decision-table actions (Johnson et al. 2010, Table 1).
AC_UPDATE, AC_LEAVE, AC_RESET, AC_REFRESH = range(4)
#: Allocator time per robot (``K_ATIME``): all work (SPEC 9's ``alloc_time_s``), the entry point alone.
AT_ALL, AT_ENTRY = range(2)


def supports(sim, spec) -> bool:
    """Whether :func:`run` reproduces ``sim`` exactly (see the module docstring): its
    allocators quiet (:attr:`~mrtabench.allocators.base.Allocator.quiet`), silent, or a team
    the loop runs whole (a consensus team or DMCHBA: :func:`_compiled_team`), and the trial
    one the loop implements; and the loop's Python reference unchanged since it was verified
    (:func:`mrtabench.twins.current`)."""
    if sim.schedule is not None or sim.announcer is not None or sim.tracer is not None or sim.masks is None:
        return False
    if sim.world is not None and not sim.world.is_empty:
        return False
    if spec.compute.mode != "off" or any(v != 1.0 for v in sim.speeds):
        return False
    if type(sim.bus.loss_model) not in (Ideal, Bernoulli, GilbertElliott, Rayleigh):
        return False
    if sim.bus.observer is not None:
        return False
    return (_hook_mode(sim.allocators) is not None or _compiled_team(sim.allocators) is not None) and twins.current("shell")


#: The longest list (an ACBBA bundle: its depth) an allocator message carries in the loop.
MAX_LIST = 32


def _compiled_team(allocators) -> tuple[int, dict] | None:
    """``(kind, options)`` of a team whose allocator the loop runs itself: every robot a
    :class:`CBAA`, every one an :class:`ACBBA` with the published ``ended_claims=False``,
    every one a :class:`PI` with both of our options off, every one a :class:`HIPC`, the
    last three with a depth up to :data:`MAX_LIST`, or every one a :class:`DMCHBA`; exactly
    those classes (a subclass may change the rules) and one set of parameters, and the class's
    sources unchanged since its twin was verified (:func:`mrtabench.twins.current`); else ``None``."""
    kinds = {type(a) for a in allocators}
    if len(kinds) != 1:
        return None
    kind = kinds.pop()
    options = {tuple(sorted(a.params.items())) for a in allocators}
    if len(options) != 1:
        return None
    options = dict(options.pop())
    if kind is CBAA and twins.current("cbaa"):
        return A_CBAA, options
    if kind is ACBBA and not options["ended_claims"] and options["depth"] <= MAX_LIST and twins.current("acbba"):
        return A_ACBBA, options
    if (kind is PI and not options["deferred_rescoring"] and not options["answer_rejected"]
            and options["depth"] <= MAX_LIST and twins.current("pi")):
        return A_PI, options
    if kind is HIPC and options["depth"] <= MAX_LIST and twins.current("hipc"):
        return A_HIPC, options
    if kind is DMCHBA and twins.current("dmchba"):
        return A_DMCHBA, options
    return None


def _fresh(kind: int, allocator) -> bool:
    """Whether a compiled allocator has not been called yet (the loop starts from empty tables)."""
    a = allocator
    if kind == A_DMCHBA:
        return not (a.route or a.assigned or a.self_only or not a.must_solve or a.last_inputs is not None or a.solves)
    if kind == A_CBAA:
        return not (a.winner or a.outbox or a.learned or a.last_sent or a.task is not None)
    if kind == A_PI:
        return not (a.table.entries or a.path or a.removed or a.clock or a.last_signature or a.reassert)
    if kind == A_HIPC:
        return not (a.table.entries or a.path or a.removed or a.clock or a.last_signature or a.pending_releases
                    or a._plan_key is not None or a.tracker.bad or a.tracker._predicted or a.tracker._last_plan)
    return not (a.table.entries or a.path or a.outbox or a.resend or a.last_sent or a.removed or a.clock)


def _hook_mode(allocators) -> tuple[bool, bool] | None:
    """``(log the collision and recovery hooks, a collision clears the goal)`` of a team the
    loop can run: all quiet (:attr:`Allocator.quiet`: neither hook has an effect), or all
    silent (:attr:`Allocator.silent`) with one declared ``collision_clears_goal``; ``None``
    otherwise."""
    if all(getattr(a, "quiet", False) for a in allocators):
        return False, False
    if not all(getattr(a, "silent", False) for a in allocators):
        return None
    clears = {bool(a.collision_clears_goal) for a in allocators}
    return (True, clears.pop()) if len(clears) == 1 else None


def run_quiet(sim) -> str:
    """Run a built, not yet started simulation to its end in the compiled loop; return the
    termination (``Simulation.run``'s protocol). A quiet or silent team's calls are timed
    with the simulation's clock, as the Python shell times them; a team the loop runs whole never
    returns here before the end (the loop times its work itself)."""
    shell = CompiledShell(sim, start=True)
    clock, allocators = sim.clock, sim.allocators
    termination = shell.advance()
    while termination is None:
        view = shell.decision_view()
        started = clock()
        goal = allocators[shell.paused].plan(view)
        termination = shell.decide(goal, clock() - started)
    return termination


# -- compiled helpers -----------------------------------------------------------------------------
# The helpers take the whole table tuple and are compiled with Numba's ``_nrt=False``: they
# allocate nothing, and with reference counting on every call paid increfs and decrefs for
# the ~30 arrays in the tuple (10.8 -> 7.3 ms per nominal episode without them). The entry
# points (run, start_robot, start_wakes) too: Python's call of run() then costs ~4.8
# instead of ~9.3 us (measured on this tuple).
@njit(cache=True, _nrt=False, inline="always")
def _heap_less(times, ints, a, b):
    return times[a] < times[b] or (times[a] == times[b] and ints[a, 0] < ints[b, 0])


@njit(cache=True, _nrt=False, inline="always")
def _heap_swap(times, ints, a, b):
    times[a], times[b] = times[b], times[a]
    for c in range(ints.shape[1]):
        ints[a, c], ints[b, c] = ints[b, c], ints[a, c]


@njit(cache=True, _nrt=False)
def _heap_up(times, ints, j):
    while j > 0:
        up = (j - 1) >> 1
        if _heap_less(times, ints, up, j):
            break
        _heap_swap(times, ints, up, j)
        j = up


@njit(cache=True, _nrt=False)
def _heap_pop_root(times, ints, size):
    """Move the last entry to the root and sift it down; ``size`` is the new size."""
    times[0] = times[size]
    for c in range(ints.shape[1]):
        ints[0, c] = ints[size, c]
    i = 0
    while True:
        first = 2 * i + 1
        if first >= size:
            break
        if first + 1 < size and _heap_less(times, ints, first + 1, first):
            first += 1
        if _heap_less(times, ints, i, first):
            break
        _heap_swap(times, ints, i, first)
        i = first


@njit(cache=True)
def draws_per_event(n):
    """What each shared random buffer must hold before an event of an ``n``-robot trial:
    an event makes at most two publications, each drawing per receiver from the loss
    model's and the bus's streams."""
    return 4 * n + 8


@njit(cache=True, _nrt=False, inline="always")
def _draw(rand, rpos, stream):
    i = rpos[stream]
    rpos[stream] = i + 1
    return rand[stream, i]


#: Positions of the arrays in the table tuple every compiled step takes (see :class:`CompiledShell`).
(K_ROB, K_NONE, K_PEER, K_RT, K_QUNTIL, K_CELLS, K_COSTS, K_FWORK, K_IWORK, K_WAKE_T, K_WAKE_I, K_BUS_T,
 K_BUS_I, K_RAND, K_RPOS, K_RLEN, K_STATE, K_FSTATE, K_CFG, K_ICFG, K_QS, K_LINKS, K_THRESH, K_TCELL,
 K_TARGET_AT, K_FIRST_T, K_FIRST_R, K_DUPS, K_LAST_POS, K_LOG_I, K_LOG_F, K_SCRATCH,
 K_AL_I, K_AL_F, K_AL_R, K_ATIME, K_CLK, K_ORDER, K_BUS_F, K_SORT, K_AL_L, K_PATH, K_MSG, K_SIZES, K_RX,
 K_RX_F, K_AUX, K_HS_I, K_HS_F, K_HS_B, K_HS_BF, K_HS_X) = range(52)


@njit(cache=True, _nrt=False)
def _publish(tb, now, sender, cat, loc, intent, mseq, value):
    """:meth:`Bus.publish`: the loss model per receiver in id order, then the delays of the kept copies.
    An allocator message travels as ``loc`` = the target's index, ``intent`` = the winner (PI:
    the owner), ``mseq`` = CBAA's release flag or the record's order, ``value`` = the bid, and
    its stamp and list from ``K_MSG``."""
    state, cfg, icfg, rand, rpos = tb[K_STATE], tb[K_CFG], tb[K_ICFG], tb[K_RAND], tb[K_RPOS]
    bus_t, bus_i, links, thresholds, rob = tb[K_BUS_T], tb[K_BUS_I], tb[K_LINKS], tb[K_THRESH], tb[K_ROB]
    n, g = rob.shape[0], icfg[I_G]
    if cat == CAT_STATE:
        state[S_PUB_ST] += 1
    elif cat == CAT_INTENT:
        state[S_PUB_IN] += 1
    else:
        state[S_PUB_AL] += 1
        state[S_BYTES_AL] += tb[K_SIZES][tb[K_MSG][1] + 1]
    model = icfg[I_MODEL]
    kept = tb[K_SCRATCH]
    n_kept = 0
    for r in range(n):
        if r == sender:
            continue
        keep = True
        if cat != CAT_INTENT and model != M_IDEAL:
            u = _draw(rand, rpos, R_CHAN)
            if model == M_BERNOULLI:
                keep = u >= cfg[C_PDROP]
            elif model == M_GE:
                bad = links[sender, r] != 0
                stay = cfg[C_PBB] if bad else cfg[C_PGG]
                links[sender, r] = (1 if bad else 0) if u < stay else (0 if bad else 1)
                keep = not bad
            else:
                sc, rc = rob[sender, CELL], rob[r, CELL]
                dx, dy = sc // g - rc // g, sc % g - rc % g
                keep = -math.log1p(-u) >= thresholds[dx + g - 1, dy + g - 1]
        if keep:
            kept[n_kept] = r
            n_kept += 1
    if cat != CAT_INTENT:
        state[S_DROP] += (n - 1) - n_kept
    base = now + cfg[C_DELAY]
    jitter = cfg[C_DJIT]
    if state[S_BSIZE] + n_kept > bus_t.shape[0]:
        raise RuntimeError("compiled shell: the bus queue is full")
    for j in range(n_kept):
        u = _draw(rand, rpos, R_BUS)
        state[S_BSEQ] += 1
        size = state[S_BSIZE]
        bus_t[size] = base + jitter * (2.0 * u - 1.0)
        bus_i[size, B_SEQ] = state[S_BSEQ]
        bus_i[size, B_RECV] = kept[j]
        bus_i[size, B_CAT] = cat
        bus_i[size, B_SEND] = sender
        bus_i[size, B_LOC] = loc
        bus_i[size, B_INT] = intent
        bus_i[size, B_MSEQ] = mseq
        tb[K_BUS_F][size, B_VAL] = value
        if cat == CAT_ALLOC:  # the stamp and the list (K_MSG)
            msg = tb[K_MSG]
            bus_i[size, B_STAMP], bus_i[size, B_LEN] = msg[0], msg[1]
            for j in range(max(msg[1], 0)):
                bus_i[size, B_LIST + j] = msg[2 + j]
        state[S_BSIZE] = size + 1
        _heap_up(bus_t, bus_i, size)


# -- the allocator clock --------------------------------------------------------------------------
CLOCK_MONOTONIC = 1  # Linux's id; time.perf_counter reads this clock too


@intrinsic
def _clock_gettime(typingctx, clock_id, buf):
    """``clock_gettime(clock_id, buf)`` of the C library into an int64 pair ``(s, ns)``.

    Declared by symbol (not through ``ctypes``) so that the functions calling it stay in
    Numba's disk cache: a ctypes function pointer is a run-time address, which a cached
    function may not hold. ~40 ns a call here (vDSO), as ``time.perf_counter``.
    """
    sig = types.int32(types.int64, buf)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.IntType(32), [ir.IntType(32), ir.IntType(8).as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        array = context.make_array(signature.args[1])(context, builder, args[1])
        return builder.call(fn, [builder.trunc(args[0], ir.IntType(32)),
                                 builder.bitcast(array.data, ir.IntType(8).as_pointer())])
    return sig, codegen


@njit(cache=True, _nrt=False, inline="always")
def _clock_ns(tb):
    """Nanoseconds of the monotonic clock in a timed trial (0 in an untimed one, which reads no clock)."""
    if tb[K_ICFG][I_TIMED] == 0:
        return 0
    buf = tb[K_CLK]
    _clock_gettime(CLOCK_MONOTONIC, buf)
    return buf[0] * 1_000_000_000 + buf[1]


@njit(cache=True, _nrt=False, inline="always")
def _book(tb, r, started_ns, entry):
    """Book the allocator work since ``started_ns`` to robot ``r`` (``entry``: the entry point)."""
    if tb[K_ICFG][I_TIMED] == 0:
        return
    elapsed = (_clock_ns(tb) - started_ns) * 1e-9
    atime = tb[K_ATIME]
    atime[r, AT_ALL] += elapsed
    if entry:
        atime[r, AT_ENTRY] += elapsed


# -- CBAA in the loop (Choi, Brunet & How 2009; SPEC 5.1) --------------------------------------------
# :class:`~mrtabench.allocators.cbaa.CBAA` over arrays, statement for statement (it stays the
# reference: tests/integration/test_compiled_consensus.py). A cell is its target's index; the Python
# dicts' insertion order is kept by stamps (see CB_WIN). The view's valid targets are
# ``_is_valid`` in the order of the cells (``K_ORDER``), its distance Manhattan's (the empty
# grid) and its speed 1 (a homogeneous team), so a bid is ``REWARD - d`` exactly.
@njit(cache=True, _nrt=False, inline="always")
def _outbids(bid, robot, other_bid, other):
    """:func:`mrtabench.allocators.bidding.outbids`."""
    return bid > other_bid + EPS or (abs(bid - other_bid) <= EPS and robot < other)


@njit(cache=True, _nrt=False)
def _stamp(tb):
    state = tb[K_STATE]
    state[S_STAMP] += 1
    return state[S_STAMP]


@njit(cache=True, _nrt=False)
def _cb_queue(tb, r, k, winner, bid, release):
    """``outbox[cell] = (winner, bid, release)``: a new key goes last, an existing one keeps its place."""
    ci, cf = tb[K_AL_I], tb[K_AL_F]
    if ci[r, k, CB_OHAS] == 0:
        ci[r, k, CB_OHAS] = 1
        ci[r, k, CB_OSTAMP] = _stamp(tb)
    ci[r, k, CB_OWIN], ci[r, k, CB_OREL] = winner, release
    cf[r, k, CB_OBID] = bid


@njit(cache=True, _nrt=False)
def _cb_set(tb, r, k, winner, bid):
    """``CBAA._set``: the table entry, queued."""
    ci = tb[K_AL_I]
    if ci[r, k, CB_WIN] < 0:
        ci[r, k, CB_WSTAMP] = _stamp(tb)
    ci[r, k, CB_WIN] = winner
    tb[K_AL_F][r, k, CB_BID] = bid
    _cb_queue(tb, r, k, winner, bid, 0)


@njit(cache=True, _nrt=False)
def _cb_clear(tb, r, k):
    """``CBAA._clear``: drop the entry, queue its release."""
    ci = tb[K_AL_I]
    winner = ci[r, k, CB_WIN]
    ci[r, k, CB_WIN] = -1
    _cb_queue(tb, r, k, winner, tb[K_AL_F][r, k, CB_BID], 1)


@njit(cache=True, _nrt=False)
def _cb_sorted(tb, r, has_field, value_field, value, skip, stamp_field):
    """Into ``tb[K_SORT]``, in insertion order (the stamps), the cells whose ``has_field`` is
    set (``value_field`` < 0) or whose ``value_field`` equals ``value``, but ``skip``; their count."""
    ci, out = tb[K_AL_I], tb[K_SORT]
    count = 0
    for k in range(ci.shape[1]):
        if k == skip:
            continue
        if value_field >= 0:
            if ci[r, k, value_field] != value:
                continue
        elif ci[r, k, has_field] == 0:
            continue
        stamp = ci[r, k, stamp_field]
        j = count
        while j > 0 and ci[r, out[j - 1], stamp_field] > stamp:
            out[j] = out[j - 1]
            j -= 1
        out[j] = k
        count += 1
    return count


@njit(cache=True, _nrt=False)
def _cb_clear_held(tb, r, winner, skip):
    """``for cell in [c for c, w in winner.items() if w == winner and c != skip]: _clear(cell)``."""
    out = tb[K_SORT]
    for j in range(_cb_sorted(tb, r, 0, CB_WIN, winner, skip, CB_WSTAMP)):
        _cb_clear(tb, r, out[j])


@njit(cache=True, _nrt=False)
def _cb_plan(tb, r, now):
    """``CBAA.plan``: keep the task while valid and won, else the best claimable valid cell (-1: none)."""
    ci, cf, cr, out = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_SORT]
    for j in range(_cb_sorted(tb, r, CB_LHAS, -1, 0, -1, CB_LSTAMP)):  # outbox.update(learned)
        k = out[j]
        _cb_queue(tb, r, k, ci[r, k, CB_LWIN], cf[r, k, CB_LBID], ci[r, k, CB_LREL])
        ci[r, k, CB_LHAS] = 0
    task = cr[r, CBR_TASK]
    if task >= 0:
        if _is_valid(tb, r, task, now) and ci[r, task, CB_WIN] == r:
            return task
        if ci[r, task, CB_WIN] == r:
            _cb_clear(tb, r, task)
        cr[r, CBR_TASK] = -1
    order, tcell, g = tb[K_ORDER], tb[K_TCELL], tb[K_ICFG][I_G]
    cell = tb[K_ROB][r, CELL]
    best, best_bid = -1, 0.0
    for j in range(order.shape[0]):  # the valid targets by cell: ties go to the smaller cell
        k = order[j]
        if not _is_valid(tb, r, k, now):
            continue
        bid = REWARD - float(_manhattan(cell, tcell[k], g))
        owner = ci[r, k, CB_WIN]
        claimable = owner < 0 or owner == r or _outbids(bid, r, cf[r, k, CB_BID], owner)
        if claimable and (best < 0 or bid > best_bid + EPS):
            best, best_bid = k, bid
    _cb_clear_held(tb, r, r, best)
    if best >= 0:
        _cb_set(tb, r, best, r, best_bid)
        cr[r, CBR_TASK] = best
    return best


@njit(cache=True, _nrt=False)
def _cb_flush(tb, r, now):
    """``CBAA.flush`` and the shell's publication of its messages, in the outbox's order."""
    started = _clock_ns(tb)
    ci, cf, out = tb[K_AL_I], tb[K_AL_F], tb[K_SORT]
    task = tb[K_AL_R][r, CBR_TASK]
    if task >= 0 and ci[r, task, CB_WIN] == r:
        bid = REWARD - float(_manhattan(tb[K_ROB][r, CELL], tb[K_TCELL][task], tb[K_ICFG][I_G]))
        if abs(bid - cf[r, task, CB_BID]) > EPS:
            _cb_set(tb, r, task, r, bid)
    count = _cb_sorted(tb, r, CB_OHAS, -1, 0, -1, CB_OSTAMP)
    sent = 0
    for j in range(count):
        k = out[j]
        winner, bid, release = ci[r, k, CB_OWIN], cf[r, k, CB_OBID], ci[r, k, CB_OREL]
        ci[r, k, CB_OHAS] = 0
        if (ci[r, k, CB_SHAS] != 0 and ci[r, k, CB_SWIN] == winner and cf[r, k, CB_SBID] == bid
                and ci[r, k, CB_SREL] == release):
            continue  # the entry last sent for the cell
        ci[r, k, CB_SHAS], ci[r, k, CB_SWIN], ci[r, k, CB_SREL] = 1, winner, release
        cf[r, k, CB_SBID] = bid
        out[sent] = k  # the messages, in order (sent <= j: the list is read ahead of the writes)
        sent += 1
    _book(tb, r, started, False)
    msg = tb[K_MSG]
    msg[0], msg[1] = 0, -1  # no stamp, no list
    for j in range(sent):  # the shell publishes the returned messages (not allocator time)
        k = out[j]
        _publish(tb, now, r, CAT_ALLOC, k, ci[r, k, CB_SWIN], ci[r, k, CB_SREL], cf[r, k, CB_SBID])


@njit(cache=True, _nrt=False)
def _cb_receive(tb, r, k, sender_winner, bid, release):
    """``CBAA.receive`` of the entry ``(cell k, sender_winner, bid, release)``: whether the task was lost."""
    ci, cf, cr = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R]
    if sender_winner == r or sender_winner < 0:
        return False  # this robot is the authority on its own claims
    if release != 0:
        if ci[r, k, CB_WIN] == sender_winner and cf[r, k, CB_BID] <= bid + EPS:
            _cb_clear(tb, r, k)
        return False
    _cb_clear_held(tb, r, sender_winner, k)
    owner = ci[r, k, CB_WIN]
    if owner == sender_winner:
        if abs(cf[r, k, CB_BID] - bid) > EPS:
            _cb_set(tb, r, k, sender_winner, bid)
        return False
    if owner >= 0 and not _outbids(bid, sender_winner, cf[r, k, CB_BID], owner):
        return False
    lost = owner == r and k == cr[r, CBR_TASK]
    _cb_set(tb, r, k, sender_winner, bid)
    if lost:
        cr[r, CBR_TASK] = -1
    return lost


@njit(cache=True, _nrt=False)
def _cb_removed(tb, r, k, by_self):
    """``CBAA.on_target_removed``: drop the entry; with completion releases, release it (now
    or after the next call) and keep a queued release queued (it moves to the end)."""
    ci, cf, cr = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R]
    winner, bid = ci[r, k, CB_WIN], cf[r, k, CB_BID]
    ci[r, k, CB_WIN] = -1
    queued, queued_release = ci[r, k, CB_OHAS] != 0, ci[r, k, CB_OREL] != 0
    ci[r, k, CB_OHAS] = 0
    releases = tb[K_ICFG][I_RELEASES] != 0
    if releases and queued and queued_release:
        _cb_queue(tb, r, k, ci[r, k, CB_OWIN], cf[r, k, CB_OBID], 1)
    if releases and winner >= 0:
        if by_self:
            _cb_queue(tb, r, k, winner, bid, 1)
        else:
            if ci[r, k, CB_LHAS] == 0:
                ci[r, k, CB_LHAS] = 1
                ci[r, k, CB_LSTAMP] = _stamp(tb)
            ci[r, k, CB_LWIN], ci[r, k, CB_LREL] = winner, 1
            cf[r, k, CB_LBID] = bid
    if cr[r, CBR_TASK] == k:
        cr[r, CBR_TASK] = -1


@njit(cache=True, _nrt=False)
def _cb_recover(tb, r):
    """``CBAA.recover``: release the own claims, forget the table and the task."""
    _cb_clear_held(tb, r, r, -1)
    ci = tb[K_AL_I]
    for k in range(ci.shape[1]):
        ci[r, k, CB_WIN] = -1
    tb[K_AL_R][r, CBR_TASK] = -1


# -- ACBBA in the loop (Johnson et al. 2010; SPEC 5.2) ----------------------------------------------
# :class:`~mrtabench.allocators.acbba.ACBBA` with its published rules (``ended_claims`` off; the
# other three options are read from ``icfg``) over arrays, statement for statement; the Python
# class stays the reference (tests/integration/test_compiled_consensus.py). The claim table's
# entries are present or not (``AC_PRES``: an unowned entry is present with winner -1), the
# outbox keeps its insertion order by stamps, the bundle is ``K_PATH[r, :AC_PLEN]`` and the
# last record sent per cell is its fields plus its bundle (``K_AL_L``).
@njit(cache=True, _nrt=False, inline="always")
def _on_path(tb, r, k, length):
    """The index of target ``k`` in robot ``r``'s path (its first ``length`` entries), else -1."""
    path = tb[K_PATH]
    for j in range(length):
        if path[r, j] == k:
            return j
    return -1


@njit(cache=True, _nrt=False)
def _cheapest_insertion(tb, r, k, length):
    """:func:`mrtabench.allocators.routes.insertion_cost` of target ``k`` into robot ``r``'s path
    (its first ``length`` entries) from its cell, in the closed form of the empty grid:
    ``(increase, index)``, ties to the earlier index."""
    path, tcell, g = tb[K_PATH], tb[K_TCELL], tb[K_ICFG][I_G]
    start = tb[K_ROB][r, CELL]
    px, py = start // g, start % g
    cx, cy = tcell[k] // g, tcell[k] % g
    increase, index = -1, 0
    for j in range(length):
        nc = tcell[path[r, j]]
        nx, ny = nc // g, nc % g
        step = abs(px - cx) + abs(py - cy) + abs(cx - nx) + abs(cy - ny) - abs(px - nx) - abs(py - ny)
        if increase < 0 or step < increase:
            increase, index = step, j
        px, py = nx, ny
    append = abs(px - cx) + abs(py - cy)
    if increase < 0 or append < increase:
        increase, index = append, length
    return increase, index


@njit(cache=True, _nrt=False)
def _insert(tb, r, k, index):
    """``path.insert(index, k)``."""
    path, ar = tb[K_PATH], tb[K_AL_R]
    for j in range(ar[r, AC_PLEN], index, -1):
        path[r, j] = path[r, j - 1]
    path[r, index] = k
    ar[r, AC_PLEN] += 1


@njit(cache=True, _nrt=False)
def _first_broken(tb, r, now, valid):
    """:func:`mrtabench.allocators.routes.first_broken` of robot ``r``'s path with the test
    "held" (``valid``: held and valid at ``now``, a bundle method's ``release_broken``)."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    for j in range(ar[r, AC_PLEN]):
        k = path[r, j]
        held = ai[r, k, AC_PRES] != 0 and ai[r, k, AC_WIN] == r
        if not held or (valid and not _is_valid(tb, r, k, now)):
            return j
    return ar[r, AC_PLEN]


@njit(cache=True, _nrt=False, inline="always")
def _unown(tb, r, k):
    """``ClaimTable.unown`` of a present entry: no winner, no bid, its stamp kept."""
    tb[K_AL_I][r, k, AC_WIN] = -1
    tb[K_AL_F][r, k, AC_BID] = 0.0


@njit(cache=True, _nrt=False)
def _drop_stale(tb, r, versioned):
    """``ClaimTable.drop_stale(sender, list)`` of the delivered row (``K_RX``): the sender's
    claims not in its list become unowned, stamps kept; ``versioned``: each bumps HIPC's
    table version, as ``ClaimTable.set`` does."""
    rx, ai, af = tb[K_RX], tb[K_AL_I], tb[K_AL_F]
    sender, length = rx[B_SEND], rx[B_LEN]
    for c in range(ai.shape[1]):
        if ai[r, c, AC_PRES] == 0 or ai[r, c, AC_WIN] != sender:
            continue
        listed = False
        for j in range(length):
            if rx[B_LIST + j] == c:
                listed = True
                break
        if not listed:
            _unown(tb, r, c)
            if versioned:
                tb[K_AL_R][r, HR_VERSION] += 1


@njit(cache=True, _nrt=False)
def _ac_set(tb, r, k, winner, bid, stamp):
    """``ClaimTable.set``."""
    ai = tb[K_AL_I]
    ai[r, k, AC_PRES], ai[r, k, AC_WIN], ai[r, k, AC_STAMP] = 1, winner, stamp
    tb[K_AL_F][r, k, AC_BID] = bid


@njit(cache=True, _nrt=False, inline="always")
def _ac_tick(tb, r):
    ar = tb[K_AL_R]
    ar[r, AC_CLOCK] += 1
    return ar[r, AC_CLOCK]


@njit(cache=True, _nrt=False)
def _ac_queue(tb, r, k):
    """``outbox[cell] = None``: a new key goes last, an existing one keeps its place."""
    ai = tb[K_AL_I]
    if ai[r, k, AC_OHAS] == 0:
        ai[r, k, AC_OHAS] = 1
        ai[r, k, AC_OSTAMP] = _stamp(tb)


@njit(cache=True, _nrt=False)
def _ac_release_suffix(tb, r, index):
    """``BundleAllocator.release_suffix`` with ACBBA's ``_release`` (published: the entry
    becomes unowned with stamp 0 after a tick, the resend is dropped, the cell queued)."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    for j in range(index, ar[r, AC_PLEN]):
        k = path[r, j]
        if ai[r, k, AC_PRES] != 0 and ai[r, k, AC_WIN] == r:
            _ac_tick(tb, r)
            _ac_set(tb, r, k, -1, 0.0, 0)
            ai[r, k, AC_RHAS] = 0
            _ac_queue(tb, r, k)
    if index < ar[r, AC_PLEN]:
        ar[r, AC_PLEN] = index


@njit(cache=True, _nrt=False)
def _ac_plan(tb, r, now):
    """``ACBBA.plan``: release the bundle from its first broken entry, rebuild it by greedy
    marginal insertion (bids ``REWARD - max(0, increase)`` fixed at insertion); the first task."""
    ai, af, ar, path = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_PATH]
    _ac_release_suffix(tb, r, _first_broken(tb, r, now, True))
    order, depth = tb[K_ORDER], tb[K_ICFG][I_DEPTH]
    while ar[r, AC_PLEN] < depth:
        plen = ar[r, AC_PLEN]
        best, best_bid, best_index = -1, 0.0, 0
        for jj in range(order.shape[0]):  # the valid targets not in the path, by cell
            k = order[jj]
            if not _is_valid(tb, r, k, now) or _on_path(tb, r, k, plen) >= 0:
                continue
            increase, index = _cheapest_insertion(tb, r, k, plen)
            bid = REWARD - float(max(0, increase))
            winner = ai[r, k, AC_WIN] if ai[r, k, AC_PRES] != 0 else -1
            if winner >= 0 and winner != r and not _outbids(bid, r, af[r, k, AC_BID], winner):
                continue
            if best < 0 or bid > best_bid + EPS:
                best, best_bid, best_index = k, bid, index
        if best < 0:
            break
        _insert(tb, r, best, best_index)
        _ac_set(tb, r, best, r, best_bid, _ac_tick(tb, r))  # _claim
        ai[r, best, AC_RHAS] = 0
        _ac_queue(tb, r, best)
    return path[r, 0] if ar[r, AC_PLEN] > 0 else -1


@njit(cache=True, _nrt=False)
def _ac_decide(me, sender, rw, rb, rs, lw, lb, ls):
    """:func:`mrtabench.allocators.acbba.decide` with ``ended_claims=False`` (the published
    table): ``2 * action + rebroadcast``."""
    newer = rs > ls
    if rw == sender:
        if lw == me:
            return 2 * AC_UPDATE + 1 if _outbids(rb, sender, lb, me) else 2 * AC_REFRESH + 1
        if lw == sender:
            return 2 * AC_UPDATE + 1 if newer else 2 * AC_LEAVE
        if lw == -1:
            return 2 * AC_UPDATE + 1
        if _outbids(rb, sender, lb, lw) or newer:
            return 2 * AC_UPDATE + 1
        return 2 * AC_LEAVE + 1
    if rw == me:
        if lw == me:
            return 2 * AC_LEAVE
        if lw == sender:
            return 2 * AC_RESET + 1
        return 2 * AC_LEAVE + 1
    if rw == -1:
        if lw == me:
            return 2 * AC_LEAVE + 1
        if lw == sender:
            return 2 * AC_UPDATE + 1
        if lw == -1:
            return 2 * AC_LEAVE
        return 2 * AC_UPDATE + 1 if newer else 2 * AC_LEAVE
    if lw == me:
        return 2 * AC_UPDATE + 1 if _outbids(rb, rw, lb, me) else 2 * AC_REFRESH + 1
    if lw == sender:
        return 2 * AC_UPDATE + 1
    if lw == rw:
        return 2 * AC_UPDATE + 1 if newer else 2 * AC_LEAVE
    if lw == -1:
        return 2 * AC_UPDATE + 1
    if _outbids(rb, rw, lb, lw) or newer:
        return 2 * AC_UPDATE + 1
    return 2 * AC_LEAVE + 1


@njit(cache=True, _nrt=False)
def _ac_receive(tb, r, rb):
    """``ACBBA._receive_published`` of the delivered row (``K_RX``; ``rb`` its bid): whether the bundle emptied."""
    rx, ai, af, ar, icfg = tb[K_RX], tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_ICFG]
    k, sender, rw, rs, blen = rx[B_LOC], rx[B_SEND], rx[B_INT], rx[B_STAMP], rx[B_LEN]
    if ai[r, k, AC_REMOVED] != 0 or sender == r:
        return False
    if icfg[I_LAMPORT] != 0 and rs > ar[r, AC_CLOCK]:
        ar[r, AC_CLOCK] = rs
    if blen >= 0:  # a record with the sender's bundle
        _drop_stale(tb, r, False)
    present = ai[r, k, AC_PRES] != 0
    lw = ai[r, k, AC_WIN] if present else -1
    lb = af[r, k, AC_BID] if present else 0.0
    ls = ai[r, k, AC_STAMP] if present else 0
    decision = _ac_decide(r, sender, rw, rb, rs, lw, lb, ls)
    action = decision // 2
    if action == AC_UPDATE:
        if rw >= 0:
            _ac_set(tb, r, k, rw, rb, rs)
        elif lw >= 0:
            _ac_set(tb, r, k, -1, 0.0, 0)
        ai[r, k, AC_RHAS] = 0
    elif action == AC_RESET:
        _ac_set(tb, r, k, -1, 0.0, 0)
        if icfg[I_RESETREL] == 0:  # published: re-send the incoming entry
            ai[r, k, AC_RHAS], ai[r, k, AC_RWIN], ai[r, k, AC_RSTAMP] = 1, rw, rs
            af[r, k, AC_RBID] = rb
    elif action == AC_REFRESH:
        _ac_set(tb, r, k, r, lb, _ac_tick(tb, r))
        ai[r, k, AC_RHAS] = 0
    if decision % 2 != 0:
        _ac_queue(tb, r, k)
    if lw != r or action != AC_UPDATE:
        return False
    index = _on_path(tb, r, k, ar[r, AC_PLEN])
    _ac_release_suffix(tb, r, index if index >= 0 else ar[r, AC_PLEN])
    return ar[r, AC_PLEN] == 0


@njit(cache=True, _nrt=False)
def _ac_flush(tb, r, now):
    """``ACBBA.flush`` and the shell's publication of its records, in the outbox's order."""
    started = _clock_ns(tb)
    ai, af, ar, al, path, out = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_AL_L], tb[K_PATH], tb[K_SORT]
    count = _cb_sorted(tb, r, AC_OHAS, -1, 0, -1, AC_OSTAMP)
    plen, identical = ar[r, AC_PLEN], tb[K_ICFG][I_IDENTICAL] != 0
    msg = tb[K_MSG]
    for j in range(count):  # each record is built, compared, published before the next
        k = out[j]
        ai[r, k, AC_OHAS] = 0
        if ai[r, k, AC_PRES] == 0:
            continue
        order = _on_path(tb, r, k, plen)
        blen = -1
        if ai[r, k, AC_WIN] == r and order >= 0:
            winner, bid, stamp, blen = r, af[r, k, AC_BID], ai[r, k, AC_STAMP], plen
        elif ai[r, k, AC_RHAS] != 0:
            winner, bid, stamp, order = ai[r, k, AC_RWIN], af[r, k, AC_RBID], ai[r, k, AC_RSTAMP], -1
            ai[r, k, AC_RHAS] = 0
        elif ai[r, k, AC_WIN] == -1:
            winner, bid, stamp, order = -1, 0.0, 0, -1  # a release carries no winner and no time
        else:
            winner, bid, stamp, order = ai[r, k, AC_WIN], af[r, k, AC_BID], ai[r, k, AC_STAMP], -1
        if not identical:
            same = (ai[r, k, AC_SHAS] != 0 and ai[r, k, AC_SWIN] == winner and af[r, k, AC_SBID] == bid
                    and ai[r, k, AC_SSTAMP] == stamp and ai[r, k, AC_SORDER] == order and ai[r, k, AC_SLEN] == blen)
            if same:
                for i in range(max(blen, 0)):
                    if al[r, k, i] != path[r, i]:
                        same = False
                        break
            if same:
                continue
            ai[r, k, AC_SHAS], ai[r, k, AC_SWIN], ai[r, k, AC_SSTAMP] = 1, winner, stamp
            ai[r, k, AC_SORDER], ai[r, k, AC_SLEN] = order, blen
            af[r, k, AC_SBID] = bid
            for i in range(max(blen, 0)):
                al[r, k, i] = path[r, i]
        _book(tb, r, started, False)  # the shell publishes the returned records (not allocator time)
        msg[0], msg[1] = stamp, blen
        for i in range(max(blen, 0)):
            msg[2 + i] = path[r, i]
        _publish(tb, now, r, CAT_ALLOC, k, winner, order, bid)
        started = _clock_ns(tb)
    _book(tb, r, started, False)


@njit(cache=True, _nrt=False)
def _ac_removed(tb, r, k):
    """``ACBBA.on_target_removed``: the cell leaves every table."""
    ai = tb[K_AL_I]
    ai[r, k, AC_REMOVED] = 1
    ai[r, k, AC_PRES] = 0
    ai[r, k, AC_OHAS] = 0
    ai[r, k, AC_RHAS] = 0
    ai[r, k, AC_SHAS] = 0


@njit(cache=True, _nrt=False)
def _ac_recover(tb, r):
    """``ACBBA.recover``: release the bundle, forget every other entry."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    plen = ar[r, AC_PLEN]
    _ac_release_suffix(tb, r, 0)
    for k in range(ai.shape[1]):  # all but the released suffix (path[r, :plen] still holds it)
        if ai[r, k, AC_PRES] != 0 and _on_path(tb, r, k, plen) < 0:
            ai[r, k, AC_PRES] = 0


# -- PI in the loop (Zhao, Wang & Wang 2016; SPEC 5.3) ----------------------------------------------
# :class:`~mrtabench.allocators.pi.PI` with its published rules (both options off) over arrays,
# statement for statement; the Python class stays the reference
# (tests/integration/test_compiled_consensus.py). The claim table is ACBBA's layout (``AC_PRES``,
# ``AC_WIN``, ``AC_STAMP``, ``AC_BID``: the owner's significance), the path ``K_PATH``; the last
# signature sent is its length (``PR_SIGLEN``) and, row ``j`` of the robot's per-target fields,
# its ``j``-th cell and significance (``PI_SIGCELL``, ``PI_SIGBID``; a path is never longer than
# the targets).
@njit(cache=True, _nrt=False, inline="always")
def _undercuts(value, robot, other_value, other):
    """:func:`mrtabench.allocators.bidding.undercuts`."""
    return value < other_value - EPS or (abs(value - other_value) <= EPS and robot < other)


@njit(cache=True, _nrt=False)
def _pi_rescore(tb, r):
    """``PI.rescore``: every own task's removal significance; a changed one is re-stamped."""
    ai, af, ar, path, tcell, g = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_PATH], tb[K_TCELL], tb[K_ICFG][I_G]
    plen = ar[r, AC_PLEN]
    prev = tb[K_ROB][r, CELL]
    for j in range(plen):
        k = path[r, j]
        cell = tcell[k]
        if j + 1 < plen:
            nxt = tcell[path[r, j + 1]]
            significance = float(_manhattan(prev, cell, g) + _manhattan(cell, nxt, g) - _manhattan(prev, nxt, g))
        else:
            significance = float(_manhattan(prev, cell, g))
        winner = ai[r, k, AC_WIN] if ai[r, k, AC_PRES] != 0 else -1
        if winner != r or abs(af[r, k, AC_BID] - significance) > EPS:
            ar[r, AC_CLOCK] += 1
            _ac_set(tb, r, k, r, significance, ar[r, AC_CLOCK])
        prev = cell


@njit(cache=True, _nrt=False)
def _pi_keep(tb, r, k, now, valid):
    """The test of ``remove_tasks``: held (and, at a planning event, valid)."""
    ai = tb[K_AL_I]
    held = ai[r, k, AC_PRES] != 0 and ai[r, k, AC_WIN] == r
    return held and (not valid or _is_valid(tb, r, k, now))


@njit(cache=True, _nrt=False)
def _pi_remove_tasks(tb, r, now, valid):
    """``PI.remove_tasks``: drop the path tasks that fail the test (only those, in order); whether any."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    plen = ar[r, AC_PLEN]
    kept = 0
    for j in range(plen):
        k = path[r, j]
        if _pi_keep(tb, r, k, now, valid):
            path[r, kept] = k
            kept += 1
        elif ai[r, k, AC_PRES] != 0 and ai[r, k, AC_WIN] == r:
            _unown(tb, r, k)
    ar[r, AC_PLEN] = kept
    return kept != plen


@njit(cache=True, _nrt=False)
def _pi_release_path(tb, r):
    """``PI.release_path``: unown the held path tasks, empty the path."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    for j in range(ar[r, AC_PLEN]):
        k = path[r, j]
        if ai[r, k, AC_PRES] != 0 and ai[r, k, AC_WIN] == r:
            _unown(tb, r, k)
    ar[r, AC_PLEN] = 0


@njit(cache=True, _nrt=False)
def _pi_fill(tb, r, now):
    """``PI.fill``: insert includable tasks up to the depth (unowned first by lowest impact,
    then the largest ``significance - impact``), rescoring after each."""
    ai, af, ar, path = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_PATH]
    order, depth = tb[K_ORDER], tb[K_ICFG][I_DEPTH]
    while ar[r, AC_PLEN] < depth:
        plen = ar[r, AC_PLEN]
        free, free_impact, free_index = -1, 0.0, 0
        taken, taken_gain, taken_index = -1, 0.0, 0
        for jj in range(order.shape[0]):  # the valid targets not in the path, by cell
            k = order[jj]
            if not _is_valid(tb, r, k, now) or _on_path(tb, r, k, plen) >= 0:
                continue
            increase, index = _cheapest_insertion(tb, r, k, plen)
            impact = float(increase)
            owner = ai[r, k, AC_WIN] if ai[r, k, AC_PRES] != 0 else -1
            if owner < 0 or owner == r:
                if free < 0 or impact < free_impact:
                    free, free_impact, free_index = k, impact, index
            elif free < 0 and _undercuts(impact, r, af[r, k, AC_BID], owner):
                gain = af[r, k, AC_BID] - impact
                if taken < 0 or gain > taken_gain + EPS:
                    taken, taken_gain, taken_index = k, gain, index
        if free >= 0:
            k, index = free, free_index
        elif taken >= 0:
            k, index = taken, taken_index
        else:
            break
        _insert(tb, r, k, index)
        _pi_rescore(tb, r)


@njit(cache=True, _nrt=False)
def _pi_plan(tb, r, now):
    """``PI.plan``: drop invalid or lost tasks, rescore, fill; the first task."""
    _pi_remove_tasks(tb, r, now, True)
    _pi_rescore(tb, r)
    _pi_fill(tb, r, now)
    ar = tb[K_AL_R]
    return tb[K_PATH][r, 0] if ar[r, AC_PLEN] > 0 else -1


@njit(cache=True, _nrt=False)
def _pi_receive(tb, r, significance):
    """``PI.receive`` (published) of the delivered row (``K_RX``): whether the goal changed."""
    rx, ai, af, ar, path = tb[K_RX], tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_PATH]
    k, sender, stamp, blen = rx[B_LOC], rx[B_SEND], rx[B_STAMP], rx[B_LEN]
    if sender == r:
        return False
    _drop_stale(tb, r, False)  # the message's path
    if k >= 0 and ai[r, k, AC_REMOVED] == 0:
        present = ai[r, k, AC_PRES] != 0
        owner = ai[r, k, AC_WIN] if present else -1
        local_stamp = ai[r, k, AC_STAMP] if present else 0
        local_bid = af[r, k, AC_BID] if present else 0.0
        if ((owner == sender and stamp >= local_stamp) or owner < 0
                or _undercuts(significance, sender, local_bid, owner)):
            _ac_set(tb, r, k, sender, significance, stamp)
    goal = path[r, 0] if ar[r, AC_PLEN] > 0 else -1
    if _pi_remove_tasks(tb, r, 0.0, False):
        _pi_rescore(tb, r)
    return goal >= 0 and (ar[r, AC_PLEN] == 0 or path[r, 0] != goal)


@njit(cache=True, _nrt=False)
def _path_announceable(tb, r):
    """Every path task is still in the table: a path still holding a just-completed task is
    not announced (the planning event due at the next wake settles it first)."""
    ai, path = tb[K_AL_I], tb[K_PATH]
    for j in range(tb[K_AL_R][r, AC_PLEN]):
        if ai[r, path[r, j], AC_PRES] == 0:
            return False
    return True


@njit(cache=True, _nrt=False)
def _signature_changed(tb, r, stamps):
    """Whether the path's signature (its cells and their bids, with ``stamps`` their stamps
    too: HIPC's) differs from the last one announced; a changed one becomes the last."""
    ai, af, ar, path = tb[K_AL_I], tb[K_AL_F], tb[K_AL_R], tb[K_PATH]
    plen = ar[r, AC_PLEN]
    same = ar[r, PR_SIGLEN] == plen
    if same:
        for j in range(plen):
            k = path[r, j]
            if (ai[r, j, PI_SIGCELL] != k or af[r, j, PI_SIGBID] != af[r, k, AC_BID]
                    or (stamps and ai[r, j, HI_SIGSTAMP] != ai[r, k, AC_STAMP])):
                same = False
                break
    if same:
        return False
    ar[r, PR_SIGLEN] = plen
    for j in range(plen):
        k = path[r, j]
        ai[r, j, PI_SIGCELL], ai[r, j, HI_SIGSTAMP] = k, ai[r, k, AC_STAMP]
        af[r, j, PI_SIGBID] = af[r, k, AC_BID]
    return True


@njit(cache=True, _nrt=False)
def _publish_path(tb, r, now):
    """One record per path task ``(cell, owner r, bid, stamp, order)``, each with the whole path."""
    ai, af, path, msg = tb[K_AL_I], tb[K_AL_F], tb[K_PATH], tb[K_MSG]
    plen = tb[K_AL_R][r, AC_PLEN]
    msg[1] = plen
    for j in range(plen):
        msg[2 + j] = path[r, j]
    for j in range(plen):
        k = path[r, j]
        msg[0] = ai[r, k, AC_STAMP]
        _publish(tb, now, r, CAT_ALLOC, k, r, j, af[r, k, AC_BID])


@njit(cache=True, _nrt=False)
def _pi_flush(tb, r, now):
    """``PI.flush`` (published): the path's records when its signature changed (a clear-path
    record for an empty path), then the shell's publication of them."""
    started = _clock_ns(tb)
    changed = _path_announceable(tb, r) and _signature_changed(tb, r, False)
    _book(tb, r, started, False)
    if not changed:
        return
    if tb[K_AL_R][r, AC_PLEN] == 0:
        msg = tb[K_MSG]
        msg[0], msg[1] = 0, 0
        _publish(tb, now, r, CAT_ALLOC, -1, -1, -1, 0.0)  # the clear-path record
        return
    _publish_path(tb, r, now)


@njit(cache=True, _nrt=False)
def _pi_removed(tb, r, k):
    """``PI.on_target_removed``: the cell is forgotten (a path task goes at the next planning event)."""
    ai = tb[K_AL_I]
    ai[r, k, AC_REMOVED] = 1
    ai[r, k, AC_PRES] = 0


@njit(cache=True, _nrt=False)
def _pi_recover(tb, r):
    """``PI.recover``: release the path, forget the table."""
    _pi_release_path(tb, r)
    ai = tb[K_AL_I]
    for k in range(ai.shape[1]):
        ai[r, k, AC_PRES] = 0


# -- HIPC in the loop (Johnson, Choi & How 2016; SPEC 5.4) ------------------------------------------
# :class:`~mrtabench.allocators.hipc.HIPC` over arrays, statement for statement; the Python class
# stays the reference (tests/integration/test_compiled_consensus.py). The claim table is ACBBA's
# layout plus its version counter (``HR_VERSION``: every set, pop and clear bumps it, as
# ``ClaimTable`` does, because the plan key reads it); the pending releases are a dict with
# insertion stamps (``HI_P*``); the last signature is PI's plus a stamp per entry
# (``HI_SIGSTAMP``). Per robot, ``K_AUX`` holds the plan key of the last call and the
# prediction tracker (see :func:`_hi_offsets`); the greedy team assignment works in ``K_HS_I``
# and ``K_HS_F``.
HI_PHAS, HI_PSTAMP, HI_PORDER, HI_SIGSTAMP = AC_OHAS, AC_RSTAMP, AC_OSTAMP, AC_SSTAMP
HR_VERSION = PR_SIGLEN + 1
NO_PREDICTION = -2  # (a prediction of no task is -1)


@njit(cache=True, _nrt=False, inline="always")
def _hi_offsets(n, m, w):
    """Column offsets in a robot's ``K_AUX`` row: the plan key (set flag 0, cell 1, table
    version 2, path length 3, then the path, the perceived peers, the valid targets and the
    bad-prediction counts), then the tracker (bad counts, -1 absent; predictions, -2
    absent; the last plan received per peer, length -1 absent, then the cells)."""
    o_path = 4
    o_peers = o_path + w
    o_valid = o_peers + n
    o_kbad = o_valid + m
    o_bad = o_kbad + n
    o_pred = o_bad + n
    o_lplen = o_pred + n
    o_lplan = o_lplen + n
    return o_path, o_peers, o_valid, o_kbad, o_bad, o_pred, o_lplen, o_lplan, o_lplan + n * w


@njit(cache=True, _nrt=False, inline="always")
def _hs_offsets(n, m, w):
    """Offsets in the greedy's scratch ``K_HS_I``: the remaining cells (from 0), each cell's
    claimant (-1: none; its bid in ``K_HS_F``), each robot's modeled flag, route end, plan
    (``w`` cells) and plan length."""
    o_claim, o_mod = m, 2 * m
    o_ends = o_mod + n
    o_plans = o_ends + n
    o_lens = o_plans + n * w
    return o_claim, o_mod, o_ends, o_plans, o_lens


@njit(cache=True, _nrt=False)
def _hi_set(tb, r, k, winner, bid, stamp):
    _ac_set(tb, r, k, winner, bid, stamp)
    tb[K_AL_R][r, HR_VERSION] += 1


@njit(cache=True, _nrt=False)
def _hi_pop(tb, r, k):
    tb[K_AL_I][r, k, AC_PRES] = 0
    tb[K_AL_R][r, HR_VERSION] += 1


@njit(cache=True, _nrt=False)
def _hi_release_suffix(tb, r, index):
    """``release_suffix`` with HIPC's ``_release``: a held cell becomes unowned with a fresh
    stamp, which the pending releases remember (a new key goes last)."""
    ai, ar, path = tb[K_AL_I], tb[K_AL_R], tb[K_PATH]
    for j in range(index, ar[r, AC_PLEN]):
        k = path[r, j]
        if ai[r, k, AC_PRES] != 0 and ai[r, k, AC_WIN] == r:
            ar[r, AC_CLOCK] += 1
            _hi_set(tb, r, k, -1, 0.0, ar[r, AC_CLOCK])
            if ai[r, k, HI_PHAS] == 0:
                ai[r, k, HI_PHAS] = 1
                ai[r, k, HI_PORDER] = _stamp(tb)
            ai[r, k, HI_PSTAMP] = ar[r, AC_CLOCK]
    if index < ar[r, AC_PLEN]:
        ar[r, AC_PLEN] = index


@njit(cache=True, _nrt=False)
def _hi_best_of(tb, robot, n_remaining):
    """``best_of(robot)`` of :func:`greedy_team_assignment`: ``(cell, score)``, -1 for none."""
    hs, hf, tcell, g = tb[K_HS_I], tb[K_HS_F], tb[K_TCELL], tb[K_ICFG][I_G]
    o_claim, _, o_ends, _, _ = _hs_offsets(tb[K_ROB].shape[0], tcell.shape[0], tb[K_ICFG][I_WIDTH])
    end = hs[o_ends + robot]
    best, best_score = -1, 0.0
    for j in range(n_remaining):
        k = hs[j]
        score = REWARD - float(_manhattan(end, tcell[k], g))
        if best < 0 or score > best_score + EPS:
            claimant = hs[o_claim + k]
            if claimant >= 0 and claimant != robot and _outbids(hf[k], claimant, score, robot):
                continue
            best, best_score = k, score
    return best, best_score


@njit(cache=True, _nrt=False)
def _hi_team_plan(tb, r, now, everyone):
    """``team_plan(view, neighbourhood(view, everyone))`` into the scratch (:func:`_hs_offsets`):
    the modeled flags and, per modeled robot, its plan."""
    hs, hf, ai, af = tb[K_HS_I], tb[K_HS_F], tb[K_AL_I], tb[K_AL_F]
    rob, peer, order, icfg = tb[K_ROB], tb[K_PEER], tb[K_ORDER], tb[K_ICFG]
    n, m, depth = rob.shape[0], tb[K_TCELL].shape[0], icfg[I_DEPTH]
    w = icfg[I_WIDTH]
    o_bad = _hi_offsets(n, m, w)[4]
    aux = tb[K_AUX]
    o_claim, o_mod, o_ends, o_plans, o_lens = _hs_offsets(n, m, w)
    for p in range(n):  # neighbourhood: self, and every known peer (predictable, unless everyone)
        modeled = p == r
        if not modeled and peer[r, p, SEEN] >= 0:
            modeled = everyone or aux[r, o_bad + p] < BAD_PREDICTION_LIMIT
        hs[o_mod + p] = 1 if modeled else 0
        hs[o_ends + p] = rob[r, CELL] if p == r else peer[r, p, SEEN]
        hs[o_lens + p] = 0
    count = 0
    for jj in range(order.shape[0]):  # the valid cells, but those won by a robot not planned for
        k = order[jj]
        hs[o_claim + k] = -1
        if not _is_valid(tb, r, k, now):
            continue
        if ai[r, k, AC_PRES] != 0 and ai[r, k, AC_WIN] >= 0 and ai[r, k, AC_WIN] != r:
            winner = ai[r, k, AC_WIN]
            if hs[o_mod + winner] == 0:
                continue
            hs[o_claim + k] = winner
            hf[k] = af[r, k, AC_BID]
        hs[count] = k
        count += 1
    best_cell, best_score = tb[K_HS_B], tb[K_HS_BF]
    for p in range(n):  # best = {r: best_of(r) for r in order}; -2: no entry (deleted or not modeled)
        if hs[o_mod + p] != 0:
            best_cell[p], best_score[p] = _hi_best_of(tb, p, count)
        else:
            best_cell[p] = -2
    while True:
        robot, top = -1, 0.0
        for p in range(n):
            if best_cell[p] >= 0 and (robot < 0 or best_score[p] > top + EPS):
                robot, top = p, best_score[p]
        if robot < 0:
            break
        cell = best_cell[robot]
        length = hs[o_lens + robot]
        hs[o_plans + robot * w + length] = cell
        hs[o_lens + robot] = length + 1
        hs[o_ends + robot] = tb[K_TCELL][cell]
        for j in range(count):  # remaining.remove(cell)
            if hs[j] == cell:
                for i in range(j, count - 1):
                    hs[i] = hs[i + 1]
                count -= 1
                break
        if length + 1 >= depth:
            best_cell[robot] = -2
        else:
            best_cell[robot], best_score[robot] = _hi_best_of(tb, robot, count)
        for p in range(n):
            if best_cell[p] == cell:
                best_cell[p], best_score[p] = _hi_best_of(tb, p, count)


@njit(cache=True, _nrt=False)
def _hi_plan_key(tb, r, now):
    """Whether the plan key (cell, perceived peers, valid targets, table version, bad-prediction
    counts, path) equals the last call's; it is stored as the last call's either way."""
    ai, ar, path, aux, rob, peer, icfg = tb[K_AL_I], tb[K_AL_R], tb[K_PATH], tb[K_AUX], tb[K_ROB], tb[K_PEER], tb[K_ICFG]
    n, m, w = rob.shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    o_path, o_peers, o_valid, o_kbad, o_bad = _hi_offsets(n, m, w)[:5]
    row = aux[r]
    same = row[0] != 0 and row[1] == rob[r, CELL] and row[2] == ar[r, HR_VERSION] and row[3] == ar[r, AC_PLEN]
    if same:
        for j in range(ar[r, AC_PLEN]):
            if row[o_path + j] != path[r, j]:
                same = False
    if same:
        for p in range(n):
            if row[o_peers + p] != peer[r, p, SEEN] or row[o_kbad + p] != row[o_bad + p]:
                same = False
    for k in range(m):  # compared and stored: the only part computed here
        valid = 1 if _is_valid(tb, r, k, now) else 0
        same = same and row[o_valid + k] == valid
        row[o_valid + k] = valid
    row[0], row[1], row[2], row[3] = 1, rob[r, CELL], ar[r, HR_VERSION], ar[r, AC_PLEN]
    for j in range(ar[r, AC_PLEN]):
        row[o_path + j] = path[r, j]
    for p in range(n):
        row[o_peers + p] = peer[r, p, SEEN]
        row[o_kbad + p] = row[o_bad + p]
    return same


@njit(cache=True, _nrt=False)
def _hi_plan(tb, r, now):
    """``HIPC.plan``: the memo on the plan key; repair, plan the neighbourhood, claim the own
    part, predict the peers (excluded ones from a plan for every known robot)."""
    ar, path, hs, icfg, aux, peer = tb[K_AL_R], tb[K_PATH], tb[K_HS_I], tb[K_ICFG], tb[K_AUX], tb[K_PEER]
    n, m, w = tb[K_ROB].shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    if _hi_plan_key(tb, r, now):
        return path[r, 0] if ar[r, AC_PLEN] > 0 else -1
    _hi_release_suffix(tb, r, _first_broken(tb, r, now, True))
    _hi_team_plan(tb, r, now, False)
    _, o_mod, _, o_plans, o_lens = _hs_offsets(n, m, w)
    own = hs[o_lens + r]
    differs = own != ar[r, AC_PLEN]
    for j in range(min(own, ar[r, AC_PLEN])):
        if hs[o_plans + r * w + j] != path[r, j]:
            differs = True
    if differs:
        _hi_release_suffix(tb, r, 0)
        ai, tcell, g = tb[K_AL_I], tb[K_TCELL], icfg[I_G]
        prev = tb[K_ROB][r, CELL]
        for j in range(own):  # appended bids, claimed in order
            k = hs[o_plans + r * w + j]
            ar[r, AC_CLOCK] += 1
            _hi_set(tb, r, k, r, REWARD - float(_manhattan(prev, tcell[k], g)), ar[r, AC_CLOCK])
            ai[r, k, HI_PHAS] = 0
            path[r, j] = k
            prev = tcell[k]
        ar[r, AC_PLEN] = own
    o_pred = _hi_offsets(n, m, w)[5]
    excluded, flags = False, tb[K_HS_X]
    for p in range(n):  # predictions for the modeled peers; the known others are excluded
        flags[p] = 0
        if p == r:
            continue
        if hs[o_mod + p] != 0:
            aux[r, o_pred + p] = hs[o_plans + p * w] if hs[o_lens + p] > 0 else -1
        elif peer[r, p, SEEN] >= 0:
            excluded, flags[p] = True, 1
    if excluded:  # (the flags outlive the scratch the second plan overwrites)
        _hi_team_plan(tb, r, now, True)
        for p in range(n):
            if flags[p] != 0:
                aux[r, o_pred + p] = hs[o_plans + p * w] if hs[o_lens + p] > 0 else -1
    return path[r, 0] if ar[r, AC_PLEN] > 0 else -1


@njit(cache=True, _nrt=False)
def _hi_observe(tb, r, sender):
    """``PredictionTracker.observe`` of the delivered row's bundle (``K_RX``)."""
    rx, aux, icfg = tb[K_RX], tb[K_AUX], tb[K_ICFG]
    n, m, w = tb[K_ROB].shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    offsets = _hi_offsets(n, m, w)
    o_bad, o_pred, o_lplen, o_lplan = offsets[4], offsets[5], offsets[6], offsets[7]
    blen = rx[B_LEN]
    same = aux[r, o_lplen + sender] == blen
    if same:
        for j in range(blen):
            if aux[r, o_lplan + sender * w + j] != rx[B_LIST + j]:
                same = False
                break
    if same:
        return
    aux[r, o_lplen + sender] = blen
    for j in range(blen):
        aux[r, o_lplan + sender * w + j] = rx[B_LIST + j]
    predicted = aux[r, o_pred + sender]
    if predicted == NO_PREDICTION:
        return
    first = rx[B_LIST] if blen > 0 else -1
    count = max(aux[r, o_bad + sender], 0)
    aux[r, o_bad + sender] = count + 1 if first != predicted else max(0, count - 1)


@njit(cache=True, _nrt=False)
def _hi_receive(tb, r, bid):
    """``HIPC.receive`` of the delivered row (``K_RX``): whether the bundle emptied."""
    rx, ai, af, ar = tb[K_RX], tb[K_AL_I], tb[K_AL_F], tb[K_AL_R]
    k, sender, winner, stamp, blen = rx[B_LOC], rx[B_SEND], rx[B_INT], rx[B_STAMP], rx[B_LEN]
    if sender == r:
        return False
    _hi_observe(tb, r, sender)
    _drop_stale(tb, r, True)  # the message's bundle
    if winner >= 0 and ai[r, k, AC_REMOVED] == 0:  # not a release record
        present = ai[r, k, AC_PRES] != 0
        owner = ai[r, k, AC_WIN] if present else -1
        local_stamp = ai[r, k, AC_STAMP] if present else 0
        local_bid = af[r, k, AC_BID] if present else 0.0
        if (owner == sender and stamp >= local_stamp) or owner < 0 or _outbids(bid, sender, local_bid, owner):
            _hi_set(tb, r, k, sender, bid, stamp)
    had_path = ar[r, AC_PLEN] > 0
    _hi_release_suffix(tb, r, _first_broken(tb, r, 0.0, False))
    return had_path and ar[r, AC_PLEN] == 0


@njit(cache=True, _nrt=False)
def _hi_flush(tb, r, now):
    """``HIPC.flush``: bundle records when the signature changed, else (an empty bundle) the
    pending releases still in the table, in their order; the pending releases are cleared."""
    started = _clock_ns(tb)
    if not _path_announceable(tb, r):
        _book(tb, r, started, False)
        return
    ai, ar, out = tb[K_AL_I], tb[K_AL_R], tb[K_SORT]
    changed = _signature_changed(tb, r, True)
    plen = ar[r, AC_PLEN]
    count = _cb_sorted(tb, r, HI_PHAS, -1, 0, -1, HI_PORDER) if changed and plen == 0 else 0
    for k in range(ai.shape[1]):  # pending_releases.clear() (the releases to send are in out)
        ai[r, k, HI_PHAS] = 0
    _book(tb, r, started, False)
    if changed and plen > 0:
        _publish_path(tb, r, now)
        return
    msg = tb[K_MSG]
    msg[1] = 0
    for j in range(count):
        k = out[j]
        if ai[r, k, AC_PRES] == 0:
            continue
        msg[0] = ai[r, k, HI_PSTAMP]
        _publish(tb, now, r, CAT_ALLOC, k, -1, -1, 0.0)


@njit(cache=True, _nrt=False)
def _hi_removed(tb, r, k):
    """``HIPC.on_target_removed``."""
    ai = tb[K_AL_I]
    ai[r, k, AC_REMOVED] = 1
    _hi_pop(tb, r, k)
    ai[r, k, HI_PHAS] = 0


@njit(cache=True, _nrt=False)
def _hi_recover(tb, r):
    """``HIPC.recover``: release the bundle, forget the claims but the pending releases,
    reset the tracker and mark every known peer at the bad-prediction limit."""
    _hi_release_suffix(tb, r, 0)
    ai, aux, peer, icfg = tb[K_AL_I], tb[K_AUX], tb[K_PEER], tb[K_ICFG]
    for k in range(ai.shape[1]):
        if ai[r, k, AC_PRES] != 0 and ai[r, k, HI_PHAS] == 0:
            _hi_pop(tb, r, k)
    n, m, w = tb[K_ROB].shape[0], tb[K_TCELL].shape[0], icfg[I_WIDTH]
    offsets = _hi_offsets(n, m, w)
    o_bad, o_pred, o_lplen = offsets[4], offsets[5], offsets[6]
    for p in range(n):
        aux[r, o_bad + p] = -1
        aux[r, o_pred + p] = NO_PREDICTION
        aux[r, o_lplen + p] = -1
    for p in range(n):
        if p != r and peer[r, p, SEEN] >= 0:
            aux[r, o_bad + p] = BAD_PREDICTION_LIMIT


# -- DMCHBA in the loop (Samiei et al. 2024; SPEC 5.5) ----------------------------------------------
# :class:`~mrtabench.allocators.dmchba.DMCHBA` over arrays, statement for statement; the Python
# class stays the reference (tests/integration/test_compiled_consensus.py). It sends no messages,
# so the loop runs its plan and hooks where the Python shell calls them. Per robot, the committed
# route is its ``K_PATH`` row (length ``AC_PLEN``), and ``K_AUX`` holds the flags and the inputs
# of the last solve (:func:`_dm_offsets`);
# a solve builds the clone matrix in ``K_HS_F`` and solves it with :func:`lsap` in ``K_HS_I``.
DM_MUST, DM_SELF, DM_HASLAST = range(3)


@njit(cache=True, _nrt=False, inline="always")
def _dm_offsets(n, m):
    """Column offsets in a robot's ``K_AUX`` row after the flags: the last solve's team (a
    cell per robot id, -1: not in it) and valid targets (0/1 per target), then the row's width."""
    o_team = DM_HASLAST + 1
    o_valid = o_team + n
    return o_team, o_valid, o_valid + m


@njit(cache=True, _nrt=False, inline="always")
def _dm_cap(scratch):
    """The largest clone matrix's size (``K_HS_I`` holds 9 rows of it, see :func:`_dm_scratch`)."""
    return scratch.shape[0] // 9


@njit(cache=True, _nrt=False, inline="always")
def _dm_scratch(cap):
    """Offsets in ``K_HS_I`` (after the team ids, cells and valid targets, ``3 * cap``):
    :func:`lsap`'s path, col4row, row4col, SR, SC and remaining; and in ``K_HS_F`` after the
    ``cap * cap`` cost matrix: u, v and the shortest path costs."""
    base = 3 * cap
    return base, base + cap, base + 2 * cap, base + 3 * cap, base + 4 * cap, base + 5 * cap


@njit(cache=True, _nrt=False)
def lsap(cost, size, u, v, spc, path, col4row, row4col, sr, sc, remaining):
    """The square linear sum assignment of ``cost`` (row-major, ``size x size``) into
    ``col4row``: the shortest augmenting path method of Crouse (2016, "On implementing 2D
    rectangular assignment algorithms", Algorithm 1), with the choices SciPy's
    ``linear_sum_assignment`` makes where several columns tie (the columns scanned from the
    last; a tie goes to an unassigned column), so it returns SciPy's assignment also where
    the optimum is not unique (tested equal, ties included). Rows are added one at a time;
    each is joined to the assignment by a Dijkstra search over reduced costs, then the dual
    variables ``u`` (rows) and ``v`` (columns) are updated and the path is flipped."""
    for i in range(size):
        u[i] = 0.0
        v[i] = 0.0
        col4row[i] = -1
        row4col[i] = -1
        path[i] = -1
    for row in range(size):
        for j in range(size):
            remaining[j] = size - 1 - j
            spc[j] = np.inf
            sr[j] = 0
            sc[j] = 0
        left = size
        low = 0.0
        i = row
        sink = -1
        while sink < 0:
            sr[i] = 1
            best, lowest = -1, np.inf
            for it in range(left):
                j = remaining[it]
                reduced = low + cost[i * size + j] - u[i] - v[j]
                if reduced < spc[j]:
                    path[j] = i
                    spc[j] = reduced
                if spc[j] < lowest or (spc[j] == lowest and row4col[j] < 0):
                    lowest = spc[j]
                    best = it
            low = lowest
            if low == np.inf:
                raise RuntimeError("lsap: an infeasible cost matrix")
            j = remaining[best]
            if row4col[j] < 0:
                sink = j
            else:
                i = row4col[j]
            sc[j] = 1
            left -= 1
            remaining[best] = remaining[left]
        u[row] += low
        for i in range(size):
            if sr[i] != 0 and i != row:
                u[i] += low - spc[col4row[i]]
        for j in range(size):
            if sc[j] != 0:
                v[j] -= low - spc[j]
        j = sink
        while True:
            i = path[j]
            row4col[j] = i
            col4row[i], j = j, col4row[i]
            if i == row:
                break


@njit(cache=True, _nrt=False)
def _dm_inputs(tb, r, now):
    """The solve's inputs, ``(valid_targets, team)``, into ``K_HS_I``: the team's ids and cells
    (self plus every perceived peer by id; self alone after a recovery) and the valid targets
    in cell order; returns ``(team size, target count)``."""
    rob, peer, aux, scratch, order = tb[K_ROB], tb[K_PEER], tb[K_AUX], tb[K_HS_I], tb[K_ORDER]
    n, m = rob.shape[0], order.shape[0]
    cap = _dm_cap(scratch)
    agents = 0
    for p in range(n):
        cell = rob[r, CELL] if p == r else (-1 if aux[r, DM_SELF] != 0 else peer[r, p, SEEN])
        if cell >= 0:
            scratch[agents] = p
            scratch[cap + agents] = cell
            agents += 1
    count = 0
    for j in range(m):
        k = order[j]
        if _is_valid(tb, r, k, now):
            scratch[2 * cap + count] = k
            count += 1
    return agents, count


@njit(cache=True, _nrt=False)
def _dm_same_inputs(tb, r, agents, count):
    """Whether the inputs in ``K_HS_I`` are those of the robot's last solve."""
    aux, scratch, n, m = tb[K_AUX], tb[K_HS_I], tb[K_ROB].shape[0], tb[K_ORDER].shape[0]
    if aux[r, DM_HASLAST] == 0:
        return False
    cap = _dm_cap(scratch)
    o_team, o_valid, _ = _dm_offsets(n, m)
    held = 0
    for p in range(n):
        cell = aux[r, o_team + p]
        if cell >= 0:
            if held >= agents or scratch[held] != p or scratch[cap + held] != cell:
                return False
            held += 1
    if held != agents:
        return False
    seen = 0
    for k in range(m):
        if aux[r, o_valid + k] != 0:
            seen += 1
    if seen != count:
        return False
    for j in range(count):
        if aux[r, o_valid + scratch[2 * cap + j]] == 0:
            return False
    return True


@njit(cache=True, _nrt=False)
def _dm_keep_inputs(tb, r, agents, count):
    """Remember the inputs in ``K_HS_I`` as the robot's last solve's."""
    aux, scratch, n, m = tb[K_AUX], tb[K_HS_I], tb[K_ROB].shape[0], tb[K_ORDER].shape[0]
    cap = _dm_cap(scratch)
    o_team, o_valid, _ = _dm_offsets(n, m)
    for p in range(n):
        aux[r, o_team + p] = -1
    for a in range(agents):
        aux[r, o_team + scratch[a]] = scratch[cap + a]
    for k in range(m):
        aux[r, o_valid + k] = 0
    for j in range(count):
        aux[r, o_valid + scratch[2 * cap + j]] = 1
    aux[r, DM_HASLAST] = 1


@njit(cache=True, _nrt=False)
def _dm_solve(tb, r, agents, count):
    """:meth:`DMCHBA.solve` on the inputs in ``K_HS_I``: one clone-Hungarian solve over the
    team (:func:`~mrtabench.allocators.dmchba.manhattan_clone_costs`' matrix, entry by entry
    in its operation order), then the own targets in greedy nearest-neighbour order from the
    robot's cell; the first ``DMCHBA_DEPTH`` become the route."""
    scratch, costs, tcell, path, ar = tb[K_HS_I], tb[K_HS_F], tb[K_TCELL], tb[K_PATH], tb[K_AL_R]
    g = tb[K_ICFG][I_G]
    ar[r, AC_PLEN] = 0
    if count == 0:
        return
    cap = _dm_cap(scratch)
    k = max(1, (count + agents - 1) // agents)
    size = agents * k
    eps_row = DMCHBA_TIE_BUDGET / (max(1, count) * size)
    eps_pair = DMCHBA_TIE_BUDGET / (max(1, count) ** 2 * size)
    for i in range(size * size):
        costs[i] = DMCHBA_PSEUDO_COST
    own = -1
    for row in range(size):
        a = row // k
        if scratch[a] == r:
            own = a
        rank = float(row + 1)
        row_term, pair_weight = eps_row * rank, eps_pair * rank
        here = scratch[cap + a]
        for c in range(count):
            d = float(_manhattan(here, tcell[scratch[2 * cap + c]], g))
            costs[row * size + c] = ((d - REWARD) + row_term) + pair_weight * (count - c)
    o_path, o_col, o_row, o_sr, o_sc, o_rem = _dm_scratch(cap)
    f0 = cap * cap
    lsap(costs, size, costs[f0:f0 + cap], costs[f0 + cap:f0 + 2 * cap], costs[f0 + 2 * cap:f0 + 3 * cap],
         scratch[o_path:o_path + cap], scratch[o_col:o_col + cap], scratch[o_row:o_row + cap],
         scratch[o_sr:o_sr + cap], scratch[o_sc:o_sc + cap], scratch[o_rem:o_rem + cap])
    # the own targets (at most k), greedy nearest neighbour from the robot's cell, ties: the lower cell
    held = 0
    for row in range(own * k, own * k + k):
        col = scratch[o_col + row]
        if col < count:
            scratch[o_rem + held] = tcell[scratch[2 * cap + col]]  # (the search is done with remaining)
            held += 1
    here = tb[K_ROB][r, CELL]
    while held > 0 and ar[r, AC_PLEN] < DMCHBA_DEPTH:
        pick = 0
        for j in range(1, held):
            dj, dp = _manhattan(here, scratch[o_rem + j], g), _manhattan(here, scratch[o_rem + pick], g)
            if dj < dp or (dj == dp and scratch[o_rem + j] < scratch[o_rem + pick]):
                pick = j
        here = scratch[o_rem + pick]
        path[r, ar[r, AC_PLEN]] = tb[K_TARGET_AT][here]
        ar[r, AC_PLEN] += 1
        held -= 1
        scratch[o_rem + pick] = scratch[o_rem + held]


@njit(cache=True, _nrt=False)
def _dm_plan(tb, r, now):
    """:meth:`DMCHBA.plan`: drop the route's invalid targets; re-solve when asked to or when
    the route is empty and the inputs changed; the route's first target (-1: none)."""
    aux, path, ar = tb[K_AUX], tb[K_PATH], tb[K_AL_R]
    kept = 0
    for j in range(ar[r, AC_PLEN]):
        k = path[r, j]
        if _is_valid(tb, r, k, now):
            path[r, kept] = k
            kept += 1
    ar[r, AC_PLEN] = kept
    if aux[r, DM_MUST] != 0 or kept == 0:
        agents, count = _dm_inputs(tb, r, now)
        if aux[r, DM_MUST] != 0 or not _dm_same_inputs(tb, r, agents, count):
            _dm_solve(tb, r, agents, count)
            _dm_keep_inputs(tb, r, agents, count)
            aux[r, DM_MUST] = 0
    return path[r, 0] if ar[r, AC_PLEN] > 0 else -1


@njit(cache=True, _nrt=False)
def _dm_removed(tb, r, k, by_self):
    """:meth:`DMCHBA.on_target_removed`: the target leaves the route; a peer's completion of
    a routed target asks for a new solve."""
    path, ar = tb[K_PATH], tb[K_AL_R]
    length = ar[r, AC_PLEN]
    j = _on_path(tb, r, k, length)
    if j < 0:
        return
    for i in range(j, length - 1):
        path[r, i] = path[r, i + 1]
    ar[r, AC_PLEN] = length - 1
    if not by_self:
        tb[K_AUX][r, DM_MUST] = 1


@njit(cache=True, _nrt=False)
def _dm_recover(tb, r):
    """:meth:`DMCHBA.recover`: plan for itself only from now on, re-solve, forget the route."""
    aux = tb[K_AUX]
    aux[r, DM_SELF] = 1
    aux[r, DM_MUST] = 1
    tb[K_AL_R][r, AC_PLEN] = 0


# -- the compiled allocators' hooks, by kind -------------------------------------------------------
@njit(cache=True, _nrt=False)
def _alloc_call(tb, r, now):
    """The shell's ``call_allocator``: the timed entry point, then the flush; the goal (-1: none)."""
    kind = tb[K_ICFG][I_ALLOC]
    started = _clock_ns(tb)
    if kind == A_CBAA:
        goal = _cb_plan(tb, r, now)
    elif kind == A_ACBBA:
        goal = _ac_plan(tb, r, now)
    elif kind == A_PI:
        goal = _pi_plan(tb, r, now)
    elif kind == A_HIPC:
        goal = _hi_plan(tb, r, now)
    else:
        goal = _dm_plan(tb, r, now)
    _book(tb, r, started, True)
    tb[K_AL_R][r, AR_CALLS] += 1
    _alloc_flush(tb, r, now)
    return goal


@njit(cache=True, _nrt=False)
def _alloc_flush(tb, r, now):
    kind = tb[K_ICFG][I_ALLOC]
    if kind == A_CBAA:
        _cb_flush(tb, r, now)
    elif kind == A_ACBBA:
        _ac_flush(tb, r, now)
    elif kind == A_PI:
        _pi_flush(tb, r, now)
    elif kind == A_HIPC:
        _hi_flush(tb, r, now)  # (DMCHBA sends nothing)


@njit(cache=True, _nrt=False)
def _alloc_removed(tb, r, k, by_self):
    started = _clock_ns(tb)
    kind = tb[K_ICFG][I_ALLOC]
    if kind == A_CBAA:
        _cb_removed(tb, r, k, by_self)
    elif kind == A_ACBBA:
        _ac_removed(tb, r, k)
    elif kind == A_PI:
        _pi_removed(tb, r, k)
    elif kind == A_HIPC:
        _hi_removed(tb, r, k)
    else:
        _dm_removed(tb, r, k, by_self)
    _book(tb, r, started, False)


@njit(cache=True, _nrt=False)
def _alloc_recover(tb, r):
    started = _clock_ns(tb)
    kind = tb[K_ICFG][I_ALLOC]
    if kind == A_CBAA:
        _cb_recover(tb, r)
    elif kind == A_ACBBA:
        _ac_recover(tb, r)
    elif kind == A_PI:
        _pi_recover(tb, r)
    elif kind == A_HIPC:
        _hi_recover(tb, r)
    else:
        _dm_recover(tb, r)
    _book(tb, r, started, False)


@njit(cache=True, _nrt=False)
def _alloc_collision(tb, r):
    """``on_collision_event``: whether the goal is cleared (CBAA: no; the others release their
    path, DMCHBA asks for a new solve)."""
    kind = tb[K_ICFG][I_ALLOC]
    if kind == A_CBAA:
        return False
    started = _clock_ns(tb)
    if kind == A_ACBBA:
        _ac_release_suffix(tb, r, 0)
    elif kind == A_PI:
        _pi_release_path(tb, r)
    elif kind == A_HIPC:
        _hi_release_suffix(tb, r, 0)
    else:
        tb[K_AUX][r, DM_MUST] = 1
    _book(tb, r, started, False)
    return True


@njit(cache=True, _nrt=False)
def _alloc_receive(tb, r):
    """``receive`` of the delivered row (``K_RX``): whether the robot's goal must go."""
    rx, bid, kind = tb[K_RX], tb[K_RX_F][B_VAL], tb[K_ICFG][I_ALLOC]
    started = _clock_ns(tb)
    if kind == A_CBAA:  # loc: the cell's target index, intent: the winner, mseq: a release
        lost = _cb_receive(tb, r, rx[B_LOC], rx[B_INT], bid, rx[B_MSEQ])
    elif kind == A_ACBBA:
        lost = _ac_receive(tb, r, bid)
    elif kind == A_PI:
        lost = _pi_receive(tb, r, bid)
    else:
        lost = _hi_receive(tb, r, bid)
    _book(tb, r, started, False)
    return lost


@njit(cache=True, _nrt=False, inline="always")
def _cancel_pending(rob, r):
    """:meth:`RobotState.cancel_pending`: drop the pending turn, settle and move."""
    rob[r, PHASE] = PLAN
    rob[r, TURNS] = 0
    rob[r, NEXT] = -1


@njit(cache=True, _nrt=False, inline="always")
def _clear_goal(rob, r):
    """``clear_goal(robot)``: forget the goal and drop the pending turn, settle and move."""
    rob[r, GOAL] = -1
    rob[r, GDIST] = -1
    _cancel_pending(rob, r)


@njit(cache=True, _nrt=False, inline="always")
def _manhattan(a, b, g):
    """The empty grid's path distance between flat cells ``a`` and ``b``."""
    return abs(a // g - b // g) + abs(a % g - b % g)


@njit(cache=True, _nrt=False)
def _remove_target(tb, r, k, by_self, now):
    """A local completion: the target leaves the robot's set; the hook call is logged."""
    rob, rt, quntil, cells, tcell = tb[K_ROB], tb[K_RT], tb[K_QUNTIL], tb[K_CELLS], tb[K_TCELL]
    rt[r, k, ACTIVE] = 0
    cells[r, TARGETS, tcell[k]] = 0
    quntil[r, k] = np.nan
    rt[r, k, QLEVEL] = 0
    if tb[K_ICFG][I_ALLOC] != A_PYTHON:
        _alloc_removed(tb, r, k, by_self)
    else:
        _log_hook(tb, r, k, LOG_REMOVED_BY_SELF if by_self else LOG_REMOVED_BY_PEER, now)
    _clear_goal(rob, r)


@njit(cache=True, _nrt=False)
def _log_hook(tb, r, k, kind, now):
    """Log an allocator hook call of robot ``r`` with what its view is made of at ``now``
    (replayed in order, with that view, before the next decision is handed out)."""
    rob, peer, quntil, state, log_i, log_f = tb[K_ROB], tb[K_PEER], tb[K_QUNTIL], tb[K_STATE], tb[K_LOG_I], tb[K_LOG_F]
    i = state[S_LOGN]
    log_i[i, 0], log_i[i, 1], log_i[i, 2] = r, k, kind
    log_i[i, 3], log_i[i, 4], log_i[i, 5], log_i[i, 6] = rob[r, CELL], rob[r, HEAD], rob[r, GOAL], rob[r, HASQ]
    for p in range(rob.shape[0]):
        log_i[i, LOG_PEERS + p] = peer[r, p, SEEN]
    log_f[i, 0] = now
    for j in range(quntil.shape[1]):
        log_f[i, 1 + j] = quntil[r, j]
    state[S_LOGN] = i + 1


@njit(cache=True, _nrt=False)
def _sense(tb, r):
    """:meth:`RobotState.sense`: snapshot the peer positions and the protected cells."""
    peer = tb[K_PEER]
    for p in range(peer.shape[1]):
        peer[r, p, SEEN] = peer[r, p, PLIVE]
        peer[r, p, PLOC] = peer[r, p, ILOC]
        peer[r, p, PNEXT] = peer[r, p, INEXT]


@njit(cache=True, _nrt=False, inline="always")
def _protected(peer, r, cell, loc_field, next_field):
    for p in range(peer.shape[1]):
        if peer[r, p, loc_field] == cell or peer[r, p, next_field] == cell:
            return True
    return False


@njit(cache=True, _nrt=False, inline="always")
def _is_valid(tb, r, k, now):
    until = tb[K_QUNTIL][r, k]
    return tb[K_RT][r, k, ACTIVE] != 0 and (np.isnan(until) or until <= now)


@njit(cache=True, _nrt=False)
def _count_goal_block(tb, r, k, now):
    """Count a block of goal ``k`` in this move cycle; quarantine it on the configured count."""
    rob, rt, quntil, cfg, icfg, qs = tb[K_ROB], tb[K_RT], tb[K_QUNTIL], tb[K_CFG], tb[K_ICFG], tb[K_QS]
    count = rt[r, k, GBLOCKS] + 1
    rt[r, k, GBLOCKS] = count
    if count < icfg[I_BLOCKS]:
        return
    level = rt[r, k, QLEVEL]
    duration = qs[min(level, qs.shape[0] - 1)]
    if cfg[C_QJIT] > 0.0:
        duration *= 1.0 + cfg[C_QJIT] * _draw(tb[K_RAND], tb[K_RPOS], R_ROBOT + r)
    quntil[r, k] = now + duration
    rob[r, HASQ] = 1  # the robot has held a quarantine entry (views then check the table)
    rt[r, k, QLEVEL] = level + 1
    rt[r, k, GBLOCKS] = 0
    rob[r, QUAR] += 1
    _clear_goal(rob, r)


@njit(cache=True, _nrt=False)
def _block(tb, r, cell, now):
    """A collision-prevention event: keep ``cell`` blocked, back off, maybe quarantine."""
    rob, cfg = tb[K_ROB], tb[K_CFG]
    rob[r, COLL] += 1
    held = False
    for j in range(N_TEMP):
        if rob[r, TEMP + j] == cell:
            held = True
    if not held:
        for j in range(N_TEMP):
            if rob[r, TEMP + j] < 0:
                rob[r, TEMP + j] = cell
                break
        else:
            raise RuntimeError("compiled shell: too many temporarily blocked cells")
    _cancel_pending(rob, r)
    if rob[r, GOAL] >= 0:
        _count_goal_block(tb, r, rob[r, GOAL], now)
    icfg = tb[K_ICFG]
    if icfg[I_HOOKS] != 0:  # a silent allocator's on_collision_event: logged, its declared answer applied
        _log_hook(tb, r, -1, LOG_COLLISION, now)
        if icfg[I_CLEARS] != 0:
            _clear_goal(rob, r)
    elif icfg[I_ALLOC] != A_PYTHON and _alloc_collision(tb, r):
        _clear_goal(rob, r)
    return cfg[C_BACKOFF]  # (on_collision_event of a quiet allocator returns False)


@njit(cache=True, _nrt=False)
def _publish_intent(tb, r, intent, now):
    rob = tb[K_ROB]
    cell = rob[r, CELL]
    if rob[r, ANNSET] != 0 and rob[r, ANNCELL] == cell and rob[r, ANNINT] == intent:
        return
    rob[r, ANNSET], rob[r, ANNCELL], rob[r, ANNINT] = 1, cell, intent
    rob[r, ISEQ] += 1
    _publish(tb, now, r, CAT_INTENT, cell, intent, rob[r, ISEQ], 0.0)


@njit(cache=True, _nrt=False)
def _publish_state(tb, r, now):
    rob = tb[K_ROB]
    rob[r, SSEQ] += 1
    _publish(tb, now, r, CAT_STATE, rob[r, CELL], -1, rob[r, SSEQ], 0.0)


@njit(cache=True, _nrt=False)
def _announce(tb, r, now):
    rob = tb[K_ROB]
    _publish_intent(tb, r, rob[r, NEXT], now)
    rob[r, PHASE] = MOVE
    return tb[K_CFG][C_SETTLE]


@njit(cache=True, _nrt=False)
def _start_step(tb, r, nxt, now):
    """Begin the turn/announce/move cycle towards the neighbouring cell ``nxt``."""
    rob, g = tb[K_ROB], tb[K_ICFG][I_G]
    cell, heading = rob[r, CELL], rob[r, HEAD]
    dx, dy = nxt // g - cell // g, nxt % g - cell % g
    if dx == 0 and dy == 1:
        new_heading = 0
    elif dx == 1 and dy == 0:
        new_heading = 1
    elif dx == 0 and dy == -1:
        new_heading = 2
    else:
        new_heading = 3
    diff = (new_heading - heading) % 4
    turns = 2 if diff == 2 else (1 if diff != 0 else 0)
    rob[r, NEXT] = nxt
    if turns == 0:
        return _announce(tb, r, now)
    rob[r, TSTEP] = 1 if diff != 3 else -1
    rob[r, HEAD] = (heading + rob[r, TSTEP]) % 4
    rob[r, TURNS] = turns - 1
    rob[r, PHASE] = TURNING if rob[r, TURNS] != 0 else ANNOUNCE
    return tb[K_CFG][C_TURN]


@njit(cache=True, _nrt=False)
def _idle(tb, r, now):
    rob, rt, none_since, cfg = tb[K_ROB], tb[K_RT], tb[K_NONE], tb[K_CFG]
    _publish_intent(tb, r, -1, now)
    has_active = False
    for k in range(rt.shape[1]):
        if rt[r, k, ACTIVE] != 0:
            has_active = True
            break
    if has_active:
        if np.isnan(none_since[r]):
            none_since[r] = now
        elif now - none_since[r] >= cfg[C_STALL]:
            if tb[K_ICFG][I_HOOKS] != 0:  # a silent allocator's recover() (a quiet one's does nothing)
                _log_hook(tb, r, -1, LOG_RECOVER, now)
            elif tb[K_ICFG][I_ALLOC] != A_PYTHON:
                _alloc_recover(tb, r)
            rob[r, STALL] += 1
            none_since[r] = now
    return cfg[C_IDLE]


@njit(cache=True, _nrt=False)
def _plan_with_goal(tb, r, now):
    """The planning event once the robot holds a goal: path, safety checks, first step."""
    rob, peer, cells, tcell, cfg, none_since = tb[K_ROB], tb[K_PEER], tb[K_CELLS], tb[K_TCELL], tb[K_CFG], tb[K_NONE]
    g = tb[K_ICFG][I_G]
    none_since[r] = np.nan
    goal = rob[r, GOAL]
    goal_cell = tcell[goal]
    if goal_cell == rob[r, CELL]:
        raise RuntimeError("compiled shell: a goal on the robot's own cell (dynamic missions only)")
    table = cells[r]
    n = peer.shape[1]
    for p in range(n):
        c = peer[r, p, SEEN]
        if c >= 0:
            table[BLOCKED, c] = 1
    for j in range(N_TEMP):
        c = rob[r, TEMP + j]
        if c >= 0:
            table[BLOCKED, c] = 1
    length = astar_masks(g, rob[r, CELL], rob[r, HEAD], goal_cell, table, tb[K_COSTS], tb[K_FWORK], tb[K_IWORK])
    for p in range(n):
        c = peer[r, p, SEEN]
        if c >= 0:
            table[BLOCKED, c] = table[STATIC, c]
    for j in range(N_TEMP):
        c = rob[r, TEMP + j]
        if c >= 0:
            table[BLOCKED, c] = table[STATIC, c]
        rob[r, TEMP + j] = -1
    if length <= 0:
        rob[r, PFAIL] += 1
        _count_goal_block(tb, r, goal, now)
        _clear_goal(rob, r)
        return cfg[C_BACKOFF]
    nxt = tb[K_IWORK][path_offset(g * g, tb[K_FWORK].shape[0])]  # the path's first cell
    if _protected(peer, r, nxt, PLOC, PNEXT):
        return _block(tb, r, nxt, now)
    return _start_step(tb, r, nxt, now)


@njit(cache=True, _nrt=False)
def _plan(tb, r, now):
    """The planning event up to the allocator call; -1.0 when the robot must decide."""
    rob, icfg = tb[K_ROB], tb[K_ICFG]
    if icfg[I_SENSE_REST] != 0 or rob[r, MOVED] != 0:
        _sense(tb, r)
        rob[r, MOVED] = 0
    goal = rob[r, GOAL]
    if goal >= 0 and not _is_valid(tb, r, goal, now):
        rob[r, GOAL] = -1
    if rob[r, GOAL] < 0:
        if icfg[I_ALLOC] != A_PYTHON:
            return _decided(tb, r, _alloc_call(tb, r, now), now)
        return -1.0
    return _plan_with_goal(tb, r, now)


@njit(cache=True, _nrt=False)
def _decided(tb, r, goal, now):
    """The rest of the planning event after the robot's allocator answered ``goal`` (-1: none)."""
    rob, tcell, g = tb[K_ROB], tb[K_TCELL], tb[K_ICFG][I_G]
    if goal < 0:
        return _idle(tb, r, now)
    rob[r, GOAL] = goal
    rob[r, GDIST] = _manhattan(rob[r, CELL], tcell[goal], g)
    return _plan_with_goal(tb, r, now)


@njit(cache=True, _nrt=False)
def _record_entry(tb, r, cell, now):
    rob, state, fstate = tb[K_ROB], tb[K_STATE], tb[K_FSTATE]
    first_time, first_robot, dups = tb[K_FIRST_T], tb[K_FIRST_R], tb[K_DUPS]
    rob[r, STEPS_] += 1
    k = tb[K_TARGET_AT][cell]
    if k < 0:
        return
    if np.isnan(first_time[k]):
        first_time[k] = now
        first_robot[k] = r
        rob[r, COMPL] += 1
        state[S_REMAIN] -= 1
        fstate[F_LASTC] = now
        return
    dups[k] += 1
    state[S_DUPV] += 1


@njit(cache=True, _nrt=False)
def _move(tb, r, now):
    rob, peer, cells, cfg, g = tb[K_ROB], tb[K_PEER], tb[K_CELLS], tb[K_CFG], tb[K_ICFG][I_G]
    nxt = rob[r, NEXT]
    if nxt < 0:  # the pending move was cancelled
        rob[r, PHASE] = PLAN
        return _plan(tb, r, now)
    if _protected(peer, r, nxt, ILOC, INEXT):
        return _block(tb, r, nxt, now)
    rob[r, CELL] = nxt
    cells[r, VISITED, nxt] = 1
    rob[r, MOVED] = 1
    rob[r, PHASE] = PLAN
    rob[r, NEXT] = -1
    rt = tb[K_RT]
    for k in range(rt.shape[1]):
        rt[r, k, GBLOCKS] = 0
    _record_entry(tb, r, nxt, now)
    # arrive(): state report, goal progress, local completion, flush (a quiet allocator sends nothing)
    _publish_state(tb, r, now)
    goal = rob[r, GOAL]
    tcell = tb[K_TCELL]
    if goal >= 0 and nxt != tcell[goal]:
        distance = _manhattan(nxt, tcell[goal], g)
        if rob[r, GDIST] >= 0 and distance < rob[r, GDIST]:
            rt[r, goal, QLEVEL] = 0
        rob[r, GDIST] = distance
    k = tb[K_TARGET_AT][nxt]
    if k >= 0 and rt[r, k, ACTIVE] != 0:
        _remove_target(tb, r, k, True, now)
    if tb[K_ICFG][I_ALLOC] != A_PYTHON:
        _alloc_flush(tb, r, now)
    motion = cfg[C_MMEAN] + cfg[C_MJIT] * (2.0 * _draw(tb[K_RAND], tb[K_RPOS], R_SHELL) - 1.0)
    return min(max(motion, cfg[C_MMIN]), cfg[C_MMAX])  # the shell divides by the speed, 1 here


@njit(cache=True, _nrt=False)
def _act(tb, r, now):
    """:meth:`Simulation.act`: complete one shell-level action; the delay to the next wake (-1: decide)."""
    rob = tb[K_ROB]
    phase = rob[r, PHASE]
    if phase == TURNING:
        rob[r, HEAD] = (rob[r, HEAD] + rob[r, TSTEP]) % 4
        rob[r, TURNS] -= 1
        if rob[r, TURNS] == 0:
            rob[r, PHASE] = ANNOUNCE
        return tb[K_CFG][C_TURN]
    if phase == ANNOUNCE:
        return _announce(tb, r, now)
    if phase == MOVE:
        return _move(tb, r, now)
    return _plan(tb, r, now)


@njit(cache=True, _nrt=False)
def _deliver_due(tb, now):
    """:meth:`Bus.deliver_due` into :meth:`Simulation.deliver`: state reports, intents, allocator messages."""
    state, bus_t, bus_i, peer, rt, target_at = tb[K_STATE], tb[K_BUS_T], tb[K_BUS_I], tb[K_PEER], tb[K_RT], tb[K_TARGET_AT]
    while state[S_BSIZE] > 0 and bus_t[0] <= now:
        recv, cat, sender = bus_i[0, B_RECV], bus_i[0, B_CAT], bus_i[0, B_SEND]
        loc, intent, mseq = bus_i[0, B_LOC], bus_i[0, B_INT], bus_i[0, B_MSEQ]
        if cat == CAT_ALLOC:  # the row goes to K_RX before the heap reuses its slot
            rx = tb[K_RX]
            for c in range(rx.shape[0]):
                rx[c] = bus_i[0, c]
        state[S_BSIZE] -= 1
        _heap_pop_root(bus_t, bus_i, state[S_BSIZE])
        if cat == CAT_STATE:
            state[S_DELIV] += 1
            if mseq > peer[recv, sender, PSEQ]:
                peer[recv, sender, PSEQ] = mseq
                peer[recv, sender, PLIVE] = loc
            k = target_at[loc]
            if k >= 0 and rt[recv, k, ACTIVE] != 0:
                _remove_target(tb, recv, k, False, now)
        elif cat == CAT_ALLOC:  # loc: the cell's target index
            state[S_DELIV] += 1
            kind = tb[K_ICFG][I_ALLOC]  # a release: CBAA's flag, PI's missing cell, the others' missing winner
            release = mseq != 0 if kind == A_CBAA else (loc < 0 if kind == A_PI else intent < 0)
            if not release and rt[recv, loc, ACTIVE] == 0:
                continue  # a record about a cell no longer active, not a release (SPEC 3.4)
            if _alloc_receive(tb, recv):  # clear_goal(robot, cancel=cfg.message_cancels_cycle)
                rob = tb[K_ROB]
                rob[recv, GOAL] = -1
                rob[recv, GDIST] = -1
                if tb[K_ICFG][I_CANCELS] != 0:
                    _cancel_pending(rob, recv)
        else:
            if mseq > peer[recv, sender, ISEEN]:
                peer[recv, sender, ISEEN] = mseq
                peer[recv, sender, ILOC] = loc
                peer[recv, sender, INEXT] = intent


@njit(cache=True, _nrt=False)
def _wake_push(tb, time_s, r):
    state, wake_t, wake_i = tb[K_STATE], tb[K_WAKE_T], tb[K_WAKE_I]
    state[S_WSEQ] += 1
    size = state[S_WSIZE]
    wake_t[size] = time_s
    wake_i[size, 0] = state[S_WSEQ]
    wake_i[size, 1] = r
    state[S_WSIZE] = size + 1
    _heap_up(wake_t, wake_i, size)


@njit(cache=True, _nrt=False)
def _after_act(tb, r, now, delay):
    """Termination, stagnation and event caps after an event; schedule the robot's next wake.
    Returns True when the trial ended."""
    state, icfg, rob, last_pos = tb[K_STATE], tb[K_ICFG], tb[K_ROB], tb[K_LAST_POS]
    if state[S_REMAIN] == 0:
        state[S_TERM] = T_ALL
        return True
    state[S_COUNTED] += 1
    same = last_pos[0] == state[S_REMAIN]
    n = rob.shape[0]
    for i in range(n):
        if last_pos[1 + i] != rob[i, CELL]:
            same = False
    if same:
        state[S_STAG] += 1
        if state[S_STAG] >= icfg[I_MAXSTAG]:
            state[S_TERM] = T_STAG
            return True
    else:
        state[S_STAG] = 0
        last_pos[0] = state[S_REMAIN]
        for i in range(n):
            last_pos[1 + i] = rob[i, CELL]
    if state[S_COUNTED] >= icfg[I_MAXEV]:
        state[S_TERM] = T_CAP
        return True
    _wake_push(tb, now + delay, r)
    return False


@njit(cache=True, _nrt=False)
def _robot_stream_short(tb, r):
    """Whether robot ``r``'s next event may quarantine a goal (a goal one block short of
    it) while its stream holds no draw for the jitter: a robot's stream is asked for only
    then (``Simulation.robot_rng`` makes a stream when first used)."""
    cfg, icfg, rt = tb[K_CFG], tb[K_ICFG], tb[K_RT]
    s = R_ROBOT + r
    if tb[K_RLEN][s] - tb[K_RPOS][s] >= 2 or not cfg[C_QJIT] > 0.0:
        return False
    for k in range(rt.shape[1]):
        if rt[r, k, GBLOCKS] >= icfg[I_BLOCKS] - 1:
            return True
    return False


@njit(cache=True, _nrt=False)
def start_robot(tb, r):
    """:meth:`Simulation.start` for robot ``r``: its first state report and idle intent."""
    _publish_state(tb, r, 0.0)
    _publish_intent(tb, r, -1, 0.0)


@njit(cache=True, _nrt=False)
def start_wakes(tb, first_wake_max_s):
    """The first wakes, spread uniformly in ``[0, first_wake_max_s]``, in id order."""
    for r in range(tb[K_ROB].shape[0]):
        _wake_push(tb, _draw(tb[K_RAND], tb[K_RPOS], R_SHELL) * first_wake_max_s, r)


@njit(cache=True, _nrt=False)
def run(tb, goal):
    """Process events until a robot must decide (:data:`DECIDE`), a buffer needs Python
    (:data:`REFILL`, :data:`FLUSH_LOG`) or the trial ends (:data:`DONE`).

    ``goal``: the answer (target index, -1 for none) of the robot whose decision is
    pending (``state[S_PENDING]``), applied first.
    """
    state, fstate, rand_len, rpos = tb[K_STATE], tb[K_FSTATE], tb[K_RLEN], tb[K_RPOS]
    wake_t, wake_i, rob = tb[K_WAKE_T], tb[K_WAKE_I], tb[K_ROB]
    n, icfg = rob.shape[0], tb[K_ICFG]
    need = icfg[I_NEED]
    logs = icfg[I_ALLOC] == A_PYTHON
    log_room = tb[K_LOG_I].shape[0] - n - 2
    room = tb[K_BUS_T].shape[0] - icfg[I_COPIES]
    while True:
        r = state[S_PENDING]
        if r >= 0:
            if _robot_stream_short(tb, r):
                state[S_WANT] = r
                return REFILL
            state[S_PENDING] = -1
            now = fstate[F_NOW]
            delay = _decided(tb, r, goal, now)
        else:
            for s in range(R_ROBOT):
                if rand_len[s] - rpos[s] < need:
                    return REFILL
            if _robot_stream_short(tb, wake_i[0, 1]):
                state[S_WANT] = wake_i[0, 1]
                return REFILL
            if logs and state[S_LOGN] + state[S_BSIZE] > log_room:
                return FLUSH_LOG
            if state[S_BSIZE] > room:  # one event's publications might not fit the bus queue
                return GROW
            now = wake_t[0]
            r = wake_i[0, 1]
            state[S_WSIZE] -= 1
            _heap_pop_root(wake_t, wake_i, state[S_WSIZE])
            fstate[F_NOW] = now
            state[S_EVENTS] += 1
            _deliver_due(tb, now)
            delay = _act(tb, r, now)
            if delay < 0.0:
                state[S_PENDING] = r
                return DECIDE
        if _after_act(tb, r, now, delay):
            return DONE


# -- the Python side --------------------------------------------------------------------------------
def _flat(cell, g: int) -> int:
    return -1 if cell is None else cell[0] * g + cell[1]


@lru_cache(maxsize=8)
def _grid_cells(g: int) -> tuple:
    """Flat index -> cell, for a ``g x g`` grid."""
    return tuple(divmod(i, g) for i in range(g * g))


@lru_cache(maxsize=1)
def _message_sizes() -> tuple[int, int]:
    """Wire bytes of a state report and of an intent (both fixed-size)."""
    return encoded_size(StateMessage(0, (0, 0), 1)), encoded_size(IntentMessage(0, (0, 0), None, 1))


def _rayleigh_thresholds(model: Rayleigh, g: int) -> np.ndarray:
    """``model.threshold`` of every cell offset of a ``g x g`` grid, by the model's own
    expression (kept per model parameters and grid: an environment runs many episodes on one)."""
    return _thresholds((model.p_sens_dbm, model.l0_db, model.eta, model.d0_m, model.cell_m, model.p_tx_dbm), g)


@lru_cache(maxsize=16)
def _thresholds(parameters: tuple, g: int) -> np.ndarray:
    model = Rayleigh(*parameters)
    table = np.empty((2 * g - 1, 2 * g - 1))
    for dx in range(-g + 1, g):
        for dy in range(-g + 1, g):
            table[dx + g - 1, dy + g - 1] = model.threshold(math.hypot(dx, dy))
    return table


class CompiledShell:
    """Drive a started :class:`Simulation` with :func:`run` (same protocol as ``Simulation.advance``).

    :meth:`advance` runs to the next decision (``None``, the robot in :attr:`paused`) or the
    end (the termination text). The deciding robot's allocator is asked through
    :meth:`decision_view` and :meth:`decide`, as the Python shell's ``call_allocator`` would.
    After every return the simulation's recorder, bus counters and clock hold the
    compiled trial's values, so ``trial_result(spec, sim)`` writes its record.
    """

    def __init__(self, sim, start: bool = False):
        """``start``: ``sim`` is not started yet and the compiled loop starts it (the same
        publications and draws as :meth:`Simulation.start`); else it was started."""
        self.sim = sim
        g, n, targets = sim.g, sim.n, sim.targets
        self.g, self.n, self.cells_of = g, n, tuple(targets)
        t_index = {c: k for k, c in enumerate(targets)}
        m = len(targets)
        cfg, bus, loss, rec = sim.cfg, sim.bus, sim.bus.loss_model, sim.recorder
        rob = np.full((n, ROB_COLS), -1, np.int64)
        none_since = np.full(n, np.nan)
        peer = np.full((n, n, 8), -1, np.int64)
        rt = np.zeros((n, m, 3), np.int64)
        quntil = np.full((n, m), np.nan)
        cells = np.empty((n,) + sim.masks[0].cells.shape, np.uint8)
        for i, mask in enumerate(sim.masks):
            cells[i] = mask.cells
        for i, robot in enumerate(sim.robots):
            if robot.phase not in (PLAN, TURNING, ANNOUNCE, MOVE):
                raise ValueError("the compiled shell cannot take over a robot that is thinking")
            row = rob[i]
            row[CELL], row[HEAD], row[GOAL] = _flat(robot.cell, g), robot.heading, t_index.get(robot.goal, -1)
            row[PHASE], row[TURNS], row[TSTEP] = robot.phase, robot.turns_left, robot.turn_step
            row[NEXT] = _flat(robot.next_cell, g)
            row[GDIST] = -1 if robot.goal_distance is None else robot.goal_distance
            row[MOVED], row[SSEQ], row[ISEQ] = int(robot.moved_since_sense), robot.state_seq, robot.intent_seq
            row[ANNSET] = robot.announced is not None
            if robot.announced is not None:
                row[ANNCELL], row[ANNINT] = _flat(robot.announced[0], g), _flat(robot.announced[1], g)
            row[STEPS_], row[COMPL], row[COLL] = rec.steps[i], rec.completions[i], rec.collision_preventions[i]
            row[QUAR], row[STALL], row[PFAIL] = rec.quarantines[i], rec.stall_recoveries[i], rec.path_failures[i]
            row[HASQ] = 0
            if len(robot.temp_blocked) > N_TEMP:
                raise ValueError("too many temporarily blocked cells")
            for j, c in enumerate(robot.temp_blocked):
                row[TEMP + j] = _flat(c, g)
            if robot.none_since is not None:
                none_since[i] = robot.none_since
            for pid in range(n):
                table = peer[i, pid]
                table[PSEQ] = robot.peer_seq.get(pid, 0)
                table[ISEEN] = robot.intent_seq_seen.get(pid, 0)
                table[PLIVE] = _flat(robot.peer_live.get(pid), g)
                table[SEEN] = _flat(robot.peer_seen.get(pid), g)
                if pid in robot.intent_live:
                    loc, nxt = robot.intent_live[pid]
                    table[ILOC], table[INEXT] = _flat(loc, g), _flat(nxt, g)
            for j, c in enumerate(sorted(robot.protected_seen)):  # membership is all that is read
                peer[i, j // 2, PLOC if j % 2 == 0 else PNEXT] = _flat(c, g)
            for c in robot.active:
                rt[i, t_index[c], ACTIVE] = 1
            for c, level in robot.quarantine_level.items():
                rt[i, t_index[c], QLEVEL] = level
            for c, count in robot.goal_blocks.items():
                rt[i, t_index[c], GBLOCKS] = count
            for c, until in robot.quarantine_until.items():
                quntil[i, t_index[c]] = until
                row[HASQ] = 1
        wake = sim.queue._heap
        wake_t = np.zeros(n + 1)
        wake_i = np.zeros((n + 1, 2), np.int64)
        for j, (time_s, seq, rid) in enumerate(wake):
            wake_t[j], wake_i[j] = time_s, (seq, rid)
        team = _compiled_team(sim.allocators)
        mode = None if team is not None else _hook_mode(sim.allocators)
        if team is None and mode is None:
            raise ValueError("the compiled shell runs quiet or silent teams and those it runs whole only "
                             "(see supports)")
        kind, options = team if team is not None else (A_PYTHON, {})
        if kind != A_PYTHON and not all(_fresh(kind, a) for a in sim.allocators):
            raise ValueError("the compiled shell takes the teams it runs whole over before their first call only")
        #: Publications one event can make: a state report, an intent and a compiled allocator's
        #: flush (one record per target at most); each sends a copy to every peer.
        publications = 2 + (m if kind not in (A_PYTHON, A_DMCHBA) else 0)
        copies = publications * (n - 1)
        self._need = max(draws_per_event(n), copies + 8)  # draws a shared stream must hold per event
        capacity = 16 * n * n + 256 + 2 * copies
        width = min(options.get("depth", 0), m)  # the longest list a message carries
        bus_t = np.empty(capacity)
        bus_i = np.empty((capacity, B_LIST + width), np.int64)
        queued = bus._queue
        if any(category == ALLOC for _, _, _, category, _ in queued):
            raise ValueError("the compiled shell cannot take over allocator messages in flight")
        if queued:
            bus_t[:len(queued)] = [copy[0] for copy in queued]
            bus_i[:len(queued), B_VAL:] = 0
            bus_i[:len(queued), :B_VAL] = [
                (seq, receiver, CAT_STATE if category == STATE else CAT_INTENT, message.sender,
                 _flat(message.loc, g), _flat(message.intent, g) if category == INTENT else -1, message.seq)
                for _, seq, receiver, category, message in queued]
        # run() flushes the log while it could not hold every queued copy; a consensus trial logs nothing
        log_capacity = 1 if kind != A_PYTHON else capacity + n + 8
        state = np.zeros(20, np.int64)
        state[S_WANT] = -1
        state[S_REMAIN], state[S_DUPV], state[S_EVENTS] = rec.remaining, rec.duplicate_visits, rec.events
        stagnant, last_key, counted = (0, (rec.remaining, tuple(sim.positions)), 0) if start else sim._stagnation
        state[S_STAG], state[S_COUNTED] = stagnant, counted
        state[S_WSIZE], state[S_WSEQ] = len(wake), sim.queue._seq
        state[S_BSIZE], state[S_BSEQ] = len(bus._queue), bus._seq
        state[S_PUB_ST], state[S_PUB_IN], state[S_PUB_AL] = bus.published[STATE], bus.published[INTENT], 0
        state[S_DELIV], state[S_DROP], state[S_PENDING] = bus.delivered, bus.dropped, -1
        last_pos = np.array([last_key[0]] + [_flat(c, g) for c in last_key[1]], np.int64)
        fstate = np.array([sim.now, rec.last_completion_s])
        model = {Ideal: M_IDEAL, Bernoulli: M_BERNOULLI, GilbertElliott: M_GE, Rayleigh: M_RAYLEIGH}[type(loss)]
        cfg_f = np.zeros(15)
        cfg_f[[C_TURN, C_SETTLE, C_MMEAN, C_MJIT, C_MMIN, C_MMAX, C_BACKOFF, C_IDLE, C_DELAY, C_DJIT, C_QJIT,
               C_STALL]] = (sim.turn_s[0], cfg.settle_s, cfg.motion_mean_s, cfg.motion_jitter_s, cfg.motion_min_s,
                            cfg.motion_max_s, cfg.backoff_s, cfg.idle_s, bus.delay_s, bus.jitter_s,
                            cfg.quarantine_jitter, cfg.stall_s)
        links = np.zeros((n, n), np.int64)
        thresholds = np.zeros((2 * g - 1, 2 * g - 1))
        if model == M_BERNOULLI:
            cfg_f[C_PDROP] = loss.p_drop
        elif model == M_GE:
            cfg_f[C_PGG], cfg_f[C_PBB] = loss.p_gg, loss.p_bb
            links[:] = np.array(loss._bad, np.int64)
        elif model == M_RAYLEIGH:
            thresholds = _rayleigh_thresholds(loss, g)
        hooks, clears = mode if mode is not None else (False, False)
        icfg = np.zeros(19, np.int64)
        icfg[[I_BLOCKS, I_MAXEV, I_MAXSTAG, I_SENSE_REST, I_MODEL, I_G, I_HOOKS, I_CLEARS, I_ALLOC, I_RELEASES,
              I_CANCELS, I_TIMED, I_NEED, I_COPIES, I_DEPTH, I_LAMPORT, I_IDENTICAL, I_RESETREL,
              I_WIDTH]] = (
            cfg.blocks_to_quarantine, cfg.max_events, cfg.max_stagnant_events, int(cfg.sense_at_rest), model, g,
            int(hooks), int(clears), kind, int(options.get("completion_releases", False)),
            int(cfg.message_cancels_cycle), int(sim.timed), self._need, copies, options.get("depth", 0),
            int(options.get("lamport_clock", False)), int(options.get("resend_identical", False)),
            int(options.get("reset_releases", False)), width)
        self.kind = kind
        self._sizes = _message_sizes()
        first_time = np.array([np.nan if t is None else t for t in rec.first_time])
        first_robot = np.array([-1 if r is None else r for r in rec.first_robot], np.int64)
        tcell = np.array([_flat(c, g) for c in targets], np.int64)
        target_at = np.full(g * g, -1, np.int64)
        target_at[tcell] = np.arange(m)
        costs = sim.cfg.planner
        work = sim.masks[0]
        self._sources = [self._buffer_source(sim.uniform), self._buffer_source(bus.uniform),
                         self._buffer_source(getattr(loss, "uniform", None))]
        self._sources += [(lambda k, rid=rid: sim.robot_rng(rid).random(k)) for rid in range(n)]
        n_streams = len(self._sources)
        al_m = m if kind != A_PYTHON else 0  # the compiled allocator's tables (empty for the other teams)
        al_i = np.zeros((n, al_m, PI_SIGCELL + 1), np.int64)  # the most fields of the kinds (PI's)
        if kind == A_CBAA:
            al_i[:, :, CB_WIN] = -1
        al_r = np.zeros((n, HR_VERSION + 1), np.int64)
        al_r[:, CBR_TASK] = -1 if kind == A_CBAA else 0
        rx = np.zeros(B_LIST + width, np.int64)
        self._calls0 = list(rec.alloc_calls)
        self._times0 = (list(rec.alloc_time_s), list(rec.alloc_entry_time_s))
        self.tables = (
            rob, none_since, peer, rt, quntil, cells,
            np.array([costs.move, costs.turn, costs.revisit, costs.target_floor], np.float64),
            np.empty_like(work.fwork), np.empty_like(work.iwork), wake_t, wake_i, bus_t, bus_i,
            np.zeros((n_streams, self._block(n))), np.zeros(n_streams, np.int64), np.zeros(n_streams, np.int64),
            state, fstate, cfg_f, icfg, np.array(cfg.quarantine_s, np.float64), links, thresholds, tcell,
            target_at, first_time, first_robot, np.array(rec.duplicates_per_target, np.int64), last_pos,
            np.empty((log_capacity, LOG_PEERS + n), np.int64), np.empty((log_capacity, 1 + m)),
            np.zeros(n, np.int64),
            al_i, np.zeros((n, al_m, 4)), al_r, np.zeros((n, 2)), np.zeros(2, np.int64),
            np.argsort(tcell, kind="stable").astype(np.int64) if kind != A_PYTHON else np.zeros(0, np.int64),
            bus_i.view(np.float64), np.zeros(max(al_m, 1), np.int64), np.zeros((n, al_m, max(width, 1)), np.int64),
            np.zeros((n, max(width, DMCHBA_DEPTH if kind == A_DMCHBA else 1) + 1), np.int64),
            np.zeros(2 + max(width, 1), np.int64),
            self._alloc_sizes(kind, width), rx, rx.view(np.float64),
            *self._kind_tables(kind, n, m, width),
        )
        self._active = [r.active_sorted for r in sim.robots]  # replayed removals keep these in step
        self._peer_views = [None] * n
        self._index = t_index
        self._cells = _grid_cells(g)  # flat index -> cell
        self._starts = tuple(r.start_cell for r in sim.robots)
        self.paused: int | None = None
        self._view = None
        #: What consumes the removal log after each compiled run: ``None`` replays it to the
        #: allocators' ``on_target_removed`` with views; a callable stands in for the allocators
        #: (:class:`mrtabench.envs.compiled_observation.CompiledObserver`), which are then not
        #: asked (:meth:`decision_view` refuses) and are answered through :meth:`decide_index`.
        self.removals = None
        if start:  # Simulation.start, robot by robot (a random buffer holds one robot's draws)
            tables = self.tables
            for rid in range(n):
                self._refill()
                start_robot(tables, rid)
            self._refill()
            start_wakes(tables, cfg.first_wake_max_s)
            sim.paused = None
            self._sync()

    @staticmethod
    def _kind_tables(kind: int, n: int, m: int, width: int) -> tuple:
        """``K_AUX`` to ``K_HS_X``: HIPC's per-robot plan keys and prediction trackers (no key
        yet, no bad counts, predictions or plans received) and its greedy's scratch; DMCHBA's
        per-robot flags and last inputs (a solve first; its route is a ``K_PATH`` row) and its
        solve's scratch, sized for the largest clone matrix (``n * ceil(m / n) < m + n`` rows); empty for the others."""
        if kind == A_DMCHBA:
            aux = np.zeros((n, _dm_offsets(n, m)[2]), np.int64)
            aux[:, DM_MUST] = 1
            cap = m + n
            return (aux, np.zeros(9 * cap, np.int64), np.zeros(cap * cap + 3 * cap), np.zeros(n, np.int64),
                    np.zeros(n), np.zeros(n, np.int64))
        if kind != A_HIPC:
            return (np.zeros((n, 1), np.int64), np.zeros(1, np.int64), np.zeros(1), np.zeros(n, np.int64),
                    np.zeros(n), np.zeros(n, np.int64))
        o_path, o_peers, o_valid, o_kbad, o_bad, o_pred, o_lplen, o_lplan, total = _hi_offsets(n, m, width)
        aux = np.zeros((n, total), np.int64)
        aux[:, o_bad:o_pred] = -1
        aux[:, o_pred:o_lplen] = NO_PREDICTION
        aux[:, o_lplen:o_lplan] = -1
        scratch = _hs_offsets(n, m, width)[4] + n
        return (aux, np.zeros(scratch, np.int64), np.zeros(m), np.zeros(n, np.int64), np.zeros(n),
                np.zeros(n, np.int64))

    @staticmethod
    def _alloc_sizes(kind: int, width: int) -> np.ndarray:
        """Wire bytes of the compiled allocator's message by its list's length + 1 (0: none),
        from the encoder itself."""
        if kind == A_CBAA:
            return np.array([encoded_size(CbaaDelta(0, (0, 0)))], np.int64)
        if kind == A_ACBBA:
            return np.array([encoded_size(AcbbaRecord(0, (0, 0)))] +
                            [encoded_size(AcbbaRecord(0, (0, 0), bundle=((0, 0),) * length))
                             for length in range(width + 1)], np.int64)
        if kind == A_PI:  # every record carries the path; the clear-path record is one of length 0
            sizes = [encoded_size(PiRecord(0, (0, 0), path=((0, 0),) * length)) for length in range(width + 1)]
            if encoded_size(PiRecord(0, None)) != sizes[0]:
                raise AssertionError("a clear-path record's size is not an empty path record's")
            return np.array([0] + sizes, np.int64)
        if kind == A_HIPC:  # every record carries the bundle (a release record an empty one)
            return np.array([0] + [encoded_size(HipcRecord(0, (0, 0), bundle=((0, 0),) * length))
                                   for length in range(width + 1)], np.int64)
        return np.zeros(1, np.int64)

    def _block(self, n: int) -> int:
        """Width of a random buffer: a block, and at least four events' worth of draws."""
        return max(RANDOM_BLOCK, 4 * self._need)

    @staticmethod
    def _buffer_source(buffer):
        """The values a :class:`UniformBuffer` hands out next, then its generator's next ones."""
        if buffer is None:
            return lambda k: np.zeros(k)
        state = {"left": buffer._values[buffer._next:]}
        buffer._next = len(buffer._values)

        def take(k):
            left = state["left"]
            if not left:  # the buffer's block is used up: the generator's next values
                return buffer._rng.random(k)
            head, state["left"] = left[:k], left[k:]
            if len(head) == k:
                return np.array(head, np.float64)
            return np.concatenate((np.array(head, np.float64), buffer._rng.random(k - len(head))))
        return take

    def _refill(self) -> None:
        """Top up the shared streams that hold less than one event's draws, and the stream of
        the robot run() asked for (``state[S_WANT]``) if it holds less than two."""
        rand, rpos, rlen = self.tables[K_RAND], self.tables[K_RPOS], self.tables[K_RLEN]
        need = self._need  # what run() asks the shared streams to hold before each event
        state = self.tables[K_STATE]
        want, state[S_WANT] = int(state[S_WANT]), -1
        lefts = (rlen - rpos).tolist()
        short = [s for s in range(R_ROBOT) if lefts[s] < need]
        if want >= 0 and lefts[R_ROBOT + want] < 2:
            short.append(R_ROBOT + want)
        for s in short:
            left = lefts[s]
            size = rand.shape[1] if s < R_ROBOT else 2 * need  # a robot's stream serves only quarantines
            rand[s, :left] = rand[s, rpos[s]:rlen[s]]
            rand[s, left:size] = self._sources[s](size - left)
            rpos[s], rlen[s] = 0, size

    # -- views ------------------------------------------------------------------------------------
    def _make_view(self, rid, now, cell, heading, goal, active_sorted, until, seen):
        """The view :meth:`Simulation.view` builds from the same local state (``active_sorted``:
        the active targets in order; ``until``: the robot's quarantine ends per target, NaN for
        none, or ``None`` when it never held one; ``seen``: perceived peer cells, -1 for
        unknown)."""
        sim, g, index = self.sim, self.g, self._index
        if until is not None and any(v == v for v in until):  # some quarantine entry (NaN is none)
            quarantined = tuple(c for c in active_sorted if until[index[c]] > now)
            valid = tuple(c for c in active_sorted if not until[index[c]] > now)
        else:
            quarantined, valid = (), active_sorted
        cells = self._cells
        view = _new_object(RobotView)
        _set_attribute(view, "__dict__", {
            "robot_id": rid, "n_robots": sim.n, "grid_size": g, "time_s": now,
            "cell": cells[cell], "heading": int(heading), "start_cell": self._starts[rid],
            "active_targets": active_sorted, "quarantined": quarantined, "valid_targets": valid,
            "peer_positions": self._peers(rid, seen),
            "current_goal": None if goal < 0 else self.cells_of[goal], "oracle": sim.oracle,
            "speed": sim.speeds[rid], "team_speeds": sim.speeds, "team_tags": sim.team_tags,
            "target_tags": sim.target_tag,
        })
        return view

    def _peers(self, rid, seen):
        """The perceived peer positions as a read-only mapping in id order, shared by the
        robot's views until the perception changes (as the Python shell's snapshot is)."""
        key = tuple(seen)
        cached = self._peer_views[rid]
        if cached is None or cached[0] != key:
            cells = self._cells
            cached = self._peer_views[rid] = (key, MappingProxyType({p: cells[c] for p, c in enumerate(seen)
                                                                     if c >= 0}))
        return cached[1]

    def _replay_removals(self) -> None:
        state, log_i, log_f = self.tables[K_STATE], self.tables[K_LOG_I], self.tables[K_LOG_F]
        count = int(state[S_LOGN])
        if not count:
            return
        rows = log_i[:count].tolist()
        allocators, work = self.sim.allocators, self.sim.work
        for i, row in enumerate(rows):
            rid, k, kind, cell, heading, goal, quarantined = row[:LOG_PEERS]
            target = None if k < 0 else self.cells_of[k]
            if target is not None:
                self._active[rid] = tuple(c for c in self._active[rid] if c != target)
            until = log_f[i, 1:].tolist() if quarantined else None
            view = self._make_view(rid, float(log_f[i, 0]), cell, heading, goal, self._active[rid], until,
                                   row[LOG_PEERS:])
            if kind == LOG_COLLISION:
                answer = bool(work(rid, allocators[rid].on_collision_event, view))
                if answer != allocators[rid].collision_clears_goal:
                    raise RuntimeError(f"robot {rid}'s {type(allocators[rid]).__name__}.on_collision_event returned "
                                       f"{answer}, not its declared collision_clears_goal")
            elif kind == LOG_RECOVER:
                work(rid, allocators[rid].recover, view)
            else:
                work(rid, allocators[rid].on_target_removed, target, kind == LOG_REMOVED_BY_SELF, view)
        state[S_LOGN] = 0

    def decision_view(self):
        """The deciding robot's view (one object per decision, as the Python shell's cache gives)."""
        if self._view is None:
            if self.removals is not None:
                raise RuntimeError("the removal log goes to a stand-in for the allocators; they see no views")
            rid = self.paused
            rob, peer, quntil = self.tables[K_ROB], self.tables[K_PEER], self.tables[K_QUNTIL]
            self._view = self._make_view(rid, float(self.tables[K_FSTATE][F_NOW]), int(rob[rid, CELL]),
                                         int(rob[rid, HEAD]), -1, self._active[rid],
                                         quntil[rid].tolist() if rob[rid, HASQ] else None,
                                         peer[rid, :, SEEN].tolist())
        return self._view

    # -- the loop ---------------------------------------------------------------------------------
    def advance(self, goal: int = -1) -> str | None:
        """Run to the next decision (``None``) or the end (the termination)."""
        while True:
            tables = self.tables  # (a grown bus queue is a new tuple)
            code = run(tables, goal)  # the goal is used once, by the pending robot (kept over refills)
            if self.removals is None:
                self._replay_removals()
            else:
                self.removals()
            if code == REFILL:
                self._refill()
                continue
            if code == FLUSH_LOG:
                continue
            if code == GROW:
                self._grow_bus()
                continue
            break
        self._sync(full=code == DONE)
        if code == DECIDE:
            self.paused = int(tables[K_STATE][S_PENDING])
            self._view = None
            return None
        self.paused = None
        return self.sim.termination

    def _grow_bus(self) -> None:
        """Double the bus queue's arrays (run() asks before an event whose copies might not fit)."""
        tables = list(self.tables)
        size = int(tables[K_STATE][S_BSIZE])
        old_t, old_i = tables[K_BUS_T], tables[K_BUS_I]
        bus_t, bus_i = np.empty(2 * old_t.shape[0]), np.empty((2 * old_t.shape[0], old_i.shape[1]), np.int64)
        bus_t[:size], bus_i[:size] = old_t[:size], old_i[:size]
        tables[K_BUS_T], tables[K_BUS_I], tables[K_BUS_F] = bus_t, bus_i, bus_i.view(np.float64)
        self.tables = tuple(tables)

    def decide(self, goal, elapsed_s: float = 0.0) -> str | None:
        """Answer the paused robot's decision with ``goal`` (a valid target cell or ``None``),
        which took ``elapsed_s`` of allocator time, and go on."""
        rid = self.paused
        self.sim.recorder.record_call(rid, elapsed_s)
        goal = checked_goal(self.sim.allocators[rid], rid, goal, self.decision_view())
        return self.advance(-1 if goal is None else self._index[goal])

    def decide_index(self, target: int, elapsed_s: float = 0.0) -> str | None:
        """:meth:`decide` by the target's index in the tables (-1: no goal), for a caller that
        checked it against the robot's valid targets itself (the compiled observer's mask)."""
        self.sim.recorder.record_call(self.paused, elapsed_s)
        return self.advance(target)

    def _sync(self, full: bool = True) -> None:
        """Write the compiled trial's counters into the simulation's recorder and bus: at a
        decision the clock, the steps and the remaining count (what the environments read),
        at the end everything the record is made of."""
        sim, t = self.sim, self.tables
        rob, state, fstate = t[K_ROB], t[K_STATE], t[K_FSTATE]
        rec, bus = sim.recorder, sim.bus
        rec.steps[:] = rob[:, STEPS_].tolist()
        rec.remaining = int(state[S_REMAIN])
        sim.now = float(fstate[F_NOW])
        sim.termination = TERMINATIONS.get(int(state[S_TERM]))
        if not full:
            return
        rec.completions[:] = rob[:, COMPL].tolist()
        rec.collision_preventions[:] = rob[:, COLL].tolist()
        rec.quarantines[:] = rob[:, QUAR].tolist()
        rec.stall_recoveries[:] = rob[:, STALL].tolist()
        rec.path_failures[:] = rob[:, PFAIL].tolist()
        rec.remaining, rec.duplicate_visits, rec.events = int(state[S_REMAIN]), int(state[S_DUPV]), int(state[S_EVENTS])
        rec.last_completion_s = float(fstate[F_LASTC])
        first_time, first_robot = t[K_FIRST_T].tolist(), t[K_FIRST_R].tolist()
        rec.first_time[:] = [None if math.isnan(v) else v for v in first_time]
        rec.first_robot[:] = [None if v < 0 else v for v in first_robot]
        rec.duplicates_per_target[:] = t[K_DUPS].tolist()
        bus.published[STATE], bus.published[INTENT] = int(state[S_PUB_ST]), int(state[S_PUB_IN])
        bus.bytes_published[STATE] = bus.published[STATE] * self._sizes[0]
        bus.bytes_published[INTENT] = bus.published[INTENT] * self._sizes[1]
        if self.kind != A_PYTHON:  # the allocators' traffic, calls and time were the loop's too
            bus.published[ALLOC] = int(state[S_PUB_AL])
            bus.bytes_published[ALLOC] = int(state[S_BYTES_AL])
            calls, atime = t[K_AL_R][:, AR_CALLS].tolist(), t[K_ATIME].tolist()
            for i in range(self.n):
                rec.alloc_calls[i] = self._calls0[i] + calls[i]
                rec.alloc_time_s[i] = self._times0[0][i] + atime[i][AT_ALL]
                rec.alloc_entry_time_s[i] = self._times0[1][i] + atime[i][AT_ENTRY]
        bus.delivered, bus.dropped = int(state[S_DELIV]), int(state[S_DROP])
        cells = self._cells
        sim.positions[:] = [cells[c] for c in rob[:, CELL].tolist()]
