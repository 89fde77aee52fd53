"""De Luca's NE routine NE_alpha over a batch of states: the one place that runs the
body steps of ``nedyn.ne_steps``, with one of three drivers.

- the batch driver (``_over_batch``): numpy arrays over the batch, body by body (any
  dtype: complex states give complex-step derivatives). It is the reference.
- the compiled kernel (``_kernel``; ``pip install "nedyn[fast]"``, real float64 states):
  numba compiles the same steps for scalars. The batch is cut into chunks of ``CHUNK``
  states laid out struct-of-arrays (per body, one row per quantity, the chunk's states
  contiguous in it), and each body's step is a loop over the chunk's states, innermost:
  one loop per joint type (revolute, prismatic) and variant (plain NE, or with a
  reference velocity), with no branch inside, which the compiler vectorises (SIMD across
  states). The cosines and sines (libm's) have a loop of their own, kept scalar. Large
  batches are cut into one slice per thread, each run by the kernel without the GIL: at
  most ``threads`` (argument of ``ne_alpha``) or ``NEDYN_NUM_THREADS`` (environment)
  threads, and one thread below 2 PARALLEL_WORK body-states (batch size x n).
- the one-state kernel (``_one_state``, through ``one_state``: ``ne_alpha`` and
  ``nedyn.ne`` take it for q, qd, qdd float64 of shape (n,) or (1, n), the plain NE
  without a wrench): the same steps for one state, the robot's constants prepacked in
  one array, five arguments, no broadcasting.

Every path performs the same operations in the same order on the same numbers (no
fastmath: no fused multiply-add, no reassociation; the compiler vectorises only across
states), so all give the same numbers, bit for bit, whatever the chunking, the threads
and a state's place in its batch.

Computation is in double precision: real states of any other dtype (float32, float16,
longdouble, integers) are converted to float64 at the entry of ``ne_alpha``, so they
take the compiled kernel; complex states become complex128 and keep their imaginary
part (complex-step derivatives), on the batch driver.

``ne_alpha`` chooses between them; every model term (``nedyn.dynamics``,
``nedyn.factorisation``) calls it. Motor inertia and friction are added per joint by
``nedyn.drives.joint_force`` in every driver.
"""

from __future__ import annotations

import os
import threading
import weakref

import numpy as np

from . import drives, floating, ne_steps, trig, vec3 as v3
from .drives import DriveConstants
from .jit import AVAILABLE as COMPILED, compiled, jitable
from .ne_steps import (PACK_AXIS, PACK_AXIS_IN_PARENT, PACK_COM, PACK_INERTIA, PACK_MASS, PACK_OFFSET, PACK_P,
                       PACK_R, PACKED, Constants, constants)
from .robot import Robot

_NO_WRENCH = np.zeros((1, 6))
_IDENTITY = np.eye(4)
_FLOAT64 = np.dtype(np.float64)
_empty = np.empty

CHUNK = 64                # states per chunk of the compiled kernel (a multiple of the SIMD width)
# body-states (batch size x n) each thread must get: starting a thread and collecting its result costs ~90 us
# (measured: two threads take 1.1x less time than one from 12,288 body-states, 1.3x from 16,384, 1.7x from 49,152)
PARALLEL_WORK = 6144
THREADS_VARIABLE = "NEDYN_NUM_THREADS"


def ne_alpha(robot: Robot, q, qd, qdd, *, qdr=None, gravity: bool = True, wrench=None,
             wrench_frame: str | None = None, motor_inertia: bool = False, friction: bool = False,
             threads: int | None = None) -> np.ndarray:
    """Joint forces of the NE routine over a flat batch of states.

    q, qd, qdd: joint positions, velocities, accelerations, shape (B, n), rad or m (and
        per second, per second squared); real (computed in float64, whatever the input's
        precision) or complex (computed in complex128). One state may also be given as
        three arrays of shape (n,) (then u has shape (n,); with a floating base (nq,), (nv,)).
    qdr: shape (B, n) or None: the reference velocity of De Luca and Ferrajoli's modified NE,
        NEhat(q, qd, qdr, qdd) = M qdd + S(q, qd) qdr (+ g). None: the plain NE (qdr = qd).
    gravity: NE_g (the robot's gravity) or NE_0.
    wrench: shape (B, 6) or None: (f, mu), N and N m, exerted on the environment at the
        origin of ``wrench_frame`` (default ``robot.ee_frame``), expressed in that frame;
        a wrench_frame without a wrench raises ValueError.
    motor_inertia, friction: add G^2 Jm qdd, and F(qd) = G^2 B qd + |G| Tc(qd).
    threads: the most threads the compiled kernel may use (None: ``max_threads()``, from
        NEDYN_NUM_THREADS or the CPUs this process may run on); the numbers never depend
        on it.
    Returns u, shape (B, n), N m or N: float64 for real states, complex128 for complex ones.

    A floating base (``robot.floating``): q has shape (B, 7 + n), qd and qdd (B, 6 + n),
    with the base's pose, twist and its derivative first (``nedyn.floating``), and u has
    shape (B, 6 + n): the root's force and moment (about the root origin, root frame) that
    produce that motion, then the joint forces. The forward pass starts from the root's
    own velocity and acceleration, the backward pass ends with the root's wrench; qdr's
    first six are the root's reference twist (``floating.root_motion``).
    """
    if wrench is None:
        if wrench_frame is not None:
            raise ValueError("wrench_frame given without a wrench")
        if qdr is None and not robot.floating and type(q) is type(qd) is type(qdd) is np.ndarray:
            u = one_state(robot, q, qd, qdd, gravity, motor_inertia, friction)
            if u is not None:       # one state, (n,) or (1, n): the lean path (a controller's call)
                return u
    q, qd, qdd = _double(q), _double(qd), _double(qdd)
    qdr = None if qdr is None else _double(qdr)
    wrench = None if wrench is None else _double(wrench)
    if robot.floating and q.ndim == 1:      # one state, (nq,) and (nv,): as a batch of one
        q, qd, qdd, qdr, wrench = (None if x is None else x.reshape(1, -1) for x in (q, qd, qdd, qdr, wrench))
        return ne_alpha(robot, q, qd, qdd, qdr=qdr, gravity=gravity, wrench=wrench, wrench_frame=wrench_frame,
                        motor_inertia=motor_inertia, friction=friction, threads=threads)[0]
    c = constants(robot)
    drive = _drive(robot, motor_inertia, friction)
    n = robot.n
    body, T_body_frame = -1, _IDENTITY
    if wrench is not None:
        body, T_body_frame = robot.frames[wrench_frame or robot.ee_frame]
        if body < 0 and robot.floating:     # on a frame of the root link: it acts on the free root
            body = n
    if body < 0:        # no wrench, or one on a frame fixed to a fixed base: it moves no joint
        body, wrench = -1, _NO_WRENCH
    plain = qdr is None
    root = None
    if robot.floating:
        root = floating.root_motion(robot, q, qd, qdd, gravity, qdr)
        q, qd, qdd = q[:, 7:], qd[:, 6:], qdd[:, 6:]
        qdr = None if plain else qdr[:, 6:]
    if (COMPILED and q.dtype == qd.dtype == qdd.dtype == wrench.dtype == np.float64
            and (plain or qdr.dtype == np.float64)):
        contiguous = np.ascontiguousarray
        out = np.empty(q.shape)
        root_state = _NO_ROOT if root is None else contiguous(np.concatenate(root, axis=1))
        out_root = np.empty((q.shape[0] if root is not None else 1, 6))
        _over_chunks(c, drive, c.base_acceleration if gravity else _ZERO3, contiguous(q), contiguous(qd),
                     contiguous(qdd), contiguous(qd if plain else qdr), plain, body, contiguous(T_body_frame),
                     contiguous(wrench), out, root is not None, root_state, out_root, threads)
        return out if root is None else np.concatenate([out_root, out], axis=1)
    u = _over_batch(c, drive, q, qd, qdd, qdr, gravity, body, T_body_frame, wrench, root)
    if root is None:
        return u
    u, f_root, mu_root = u
    return np.concatenate([np.stack(np.broadcast_arrays(*f_root, *mu_root), axis=1).astype(u.dtype), u], axis=1)


def one_state(robot: Robot, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, gravity: bool = True,
              motor_inertia: bool = False, friction: bool = False) -> np.ndarray | None:
    """The plain NE of one state, the lean way: ``ne_alpha`` and ``nedyn.ne`` call it first for
    numpy arrays q, qd, qdd. None unless they are float64 arrays of one shape, (n,) or
    (1, n); then u of that shape, the same numbers as ``ne_alpha`` on a batch holding that
    state, bit for bit.

    The robot's constants are packed once into one array per switch setting (cached until
    the robot is collected), and the compiled kernel takes five arguments: numba's dispatch
    is short."""
    if robot.floating or not (q.dtype is qd.dtype is qdd.dtype is _FLOAT64):
        return None
    shape = q.shape
    if shape != qd.shape or shape != qdd.shape:
        return None
    entry = _PACKS.get(id(robot))
    if entry is None or entry[0]() is not robot:
        entry = _new_entry(robot)
    if shape != entry[1] and shape != entry[2]:             # (n,) or (1, n)
        return None
    if not COMPILED:        # the batch driver, on the batch of this one state
        n = shape[-1]
        u = _over_batch(constants(robot), _drive(robot, motor_inertia, friction), q.reshape(1, n), qd.reshape(1, n),
                        qdd.reshape(1, n), None, gravity, -1, _IDENTITY, _NO_WRENCH)
        return u.reshape(shape)
    packs = entry[3]
    pack = packs.get((gravity, motor_inertia, friction))
    if pack is None:
        pack = packs[gravity, motor_inertia, friction] = _one_state_pack(robot, bool(gravity), bool(motor_inertia),
                                                                          bool(friction))
    out = _empty(shape)
    _one_state(pack, q, qd, qdd, out)
    return out


# id(robot) -> (weakref to the robot, (n,), (1, n), {(gravity, motor_inertia, friction): its one-state pack}); an
# entry goes when its robot is collected, so an id is never found for another robot
_PACKS: dict = {}

# the columns of a one-state pack, after the PACKED columns of ne_steps (rows 0..n-1 the bodies, row n the base)
_ONE_PARENT, _ONE_PRISMATIC, _ONE_DRIVE = PACKED, PACKED + 1, PACKED + 2     # drive: 4 columns
_ONE_COLUMNS = PACKED + 6


def _new_entry(robot: Robot) -> tuple:
    key, n = id(robot), robot.n
    entry = _PACKS[key] = (weakref.ref(robot, lambda _, key=key: _PACKS.pop(key, None)), (n,), (1, n), {})
    return entry


def _one_state_pack(robot: Robot, gravity: bool, motor_inertia: bool, friction: bool) -> np.ndarray:
    """The robot's constants for ``_one_state`` as one array of shape (n + 1, _ONE_COLUMNS): per
    body its packed constants (``ne_steps.Constants.packed``), parent, 1 if prismatic and drive
    constants; the base acceleration in row n (zero without gravity)."""
    c = constants(robot)
    pack = np.zeros((robot.n + 1, _ONE_COLUMNS))
    pack[:-1, :PACKED] = c.packed
    pack[:-1, _ONE_PARENT:_ONE_PRISMATIC + 1] = c.topology
    pack[:-1, _ONE_DRIVE:] = _drive(robot, motor_inertia, friction).T
    if gravity:
        pack[-1, :3] = c.base_acceleration
    return pack


def _double(a) -> np.ndarray:
    """a in double precision: complex128 if complex, else float64 (a itself if it is already)."""
    a = np.asarray(a)
    dtype = np.complex128 if a.dtype.kind == "c" else np.float64
    return a if a.dtype == dtype else a.astype(dtype)


_ZERO3 = np.zeros(3)
_NO_ROOT = np.zeros((1, 12))
_DRIVES: "weakref.WeakKeyDictionary[Robot, dict]" = weakref.WeakKeyDictionary()


def _drive(robot: Robot, motor_inertia: bool, friction: bool) -> np.ndarray:
    """The robot's DriveConstants as one (4, n) array, those switched off zero (cached)."""
    per_robot = _DRIVES.setdefault(robot, {})
    found = per_robot.get((motor_inertia, friction))
    if found is None:
        found = per_robot[motor_inertia, friction] = np.ascontiguousarray(
            np.array(DriveConstants.of(robot, motor_inertia, friction)))
    return found


def _over_batch(c: Constants, drive, q, qd, qdd, qdr, gravity: bool, wrench_body: int, T_body_frame, wrench,
                root=None):
    """The batch driver: each body step once, on arrays over the batch (any dtype).

    root: None for a fixed base; for a floating one the root's (w, wr, wd, a_origin), each
    (B, 3), root frame (``floating.root_motion``): then it returns (u, f_root, mu_root),
    the root's force and moment (3-tuples of arrays), else u. wrench_body n: the wrench
    acts on the root."""
    plain = qdr is None
    qdr = qd if plain else qdr
    theta = q + c.joint_offset
    n = len(c.bodies)
    if root is None:
        base = (v3.ZERO, v3.ZERO, v3.ZERO, v3.const(c.base_acceleration) if gravity else v3.ZERO)
    else:
        base = tuple(tuple(x[:, k] for k in range(3)) for x in root)        # (w, wr, wd, a)
    w, wr, wd, a, rcs = [None] * n, [None] * n, [None] * n, [None] * n, [None] * n
    # forward pass: velocities and accelerations, base to leaves
    for i, b in enumerate(c.bodies):
        p = b.parent
        parent = base if p < 0 else (w[p], wr[p], wd[p], a[p])
        rcs[i] = ne_steps.joint_motion(b.prismatic, b.p_parent_joint, b.axis_in_parent, theta[:, i])
        w[i], wr[i], wd[i], a[i] = ne_steps.forward_step(b.prismatic, b.R_parent_joint, b.axis, *rcs[i], qd[:, i],
                                                         qdd[:, i], qdr[:, i], plain, *parent)
    # backward pass: forces and moments, leaves to base (entry n: the root's children)
    f_children, mu_children = [v3.ZERO] * (n + 1), [v3.ZERO] * (n + 1)
    if wrench_body >= 0:
        f_children[wrench_body], mu_children[wrench_body] = ne_steps.wrench_in_body(
            v3.const_matrix(T_body_frame[:3, :3]), v3.const(T_body_frame[:3, 3]),
            (wrench[:, 0], wrench[:, 1], wrench[:, 2]), (wrench[:, 3], wrench[:, 4], wrench[:, 5]))
    u = np.empty(q.shape, dtype=np.result_type(q, qd, qdd, qdr, wrench, float))
    for i in range(n - 1, -1, -1):
        b = c.bodies[i]
        u[:, i], f, mu = ne_steps.body_force(b.prismatic, b.axis, b.mass, b.com, b.inertia_com, plain,
                                             w[i], wr[i], wd[i], a[i], f_children[i], mu_children[i])
        if b.parent >= 0 or root is not None:
            r, cos, sin = rcs[i]
            f_p, mu_p = ne_steps.to_parent(b.prismatic, b.R_parent_joint, b.axis, cos, sin, r, f, mu)
            p = b.parent if b.parent >= 0 else n
            f_children[p] = v3.add(f_children[p], f_p)
            mu_children[p] = v3.add(mu_children[p], mu_p)
    u = drives.joint_force(u, qd, qdd, *drive)
    if root is None:
        return u
    r = c.root
    _, f_root, mu_root = ne_steps.body_force(False, r.axis, r.mass, r.com, r.inertia_com, plain, *base,
                                             f_children[n], mu_children[n])
    return u, f_root, mu_root


# -- threads ------------------------------------------------------------------------

def max_threads() -> int:
    """The most threads the compiled kernel uses: NEDYN_NUM_THREADS if set (a positive
    integer), else the number of CPUs this process may run on."""
    value = os.environ.get(THREADS_VARIABLE, "").strip()
    if value:
        try:
            count = int(value)
        except ValueError:
            raise ValueError(f"{THREADS_VARIABLE} must be a positive integer, got {value!r}") from None
        if count < 1:
            raise ValueError(f"{THREADS_VARIABLE} must be a positive integer, got {value!r}")
        return count
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def thread_count(batch: int, n: int, threads: int | None = None) -> int:
    """How many threads the compiled kernel uses for a batch of ``batch`` states of n
    joints: at most ``threads`` (None: ``max_threads()``), each with at least
    PARALLEL_WORK body-states (below that, starting threads costs more than it saves)."""
    if threads is not None and (int(threads) != threads or threads < 1):
        raise ValueError(f"threads must be a positive integer, got {threads!r}")
    most = (batch * n) // PARALLEL_WORK
    if most < 2:
        return 1
    return max(1, min(max_threads() if threads is None else int(threads), most, -(-batch // CHUNK)))


_POOL = {"pid": None, "executor": None, "size": 0}
_POOL_LOCK = threading.Lock()


def _executor(workers: int):
    """A thread pool of at least ``workers`` threads (made again after a fork, whose child
    has none of the parent's threads)."""
    from concurrent.futures import ThreadPoolExecutor

    with _POOL_LOCK:
        if _POOL["pid"] != os.getpid() or _POOL["size"] < workers:
            old = _POOL["executor"] if _POOL["pid"] == os.getpid() else None
            _POOL.update(pid=os.getpid(), size=workers,
                         executor=ThreadPoolExecutor(workers, thread_name_prefix="nedyn-ne"))
            if old is not None:
                old.shutdown(wait=False)
        return _POOL["executor"]


def _over_chunks(c: Constants, drive, a_base, Q, QD, QDD, QDR, plain: bool, wrench_body: int, T_body_frame, W, out,
                 floating_root: bool, ROOT, out_root, threads: int | None) -> None:
    """The compiled kernel over the batch: one slice of states per thread, cut at multiples
    of CHUNK (the numbers do not depend on the cut). One slice per thread, not pieces
    taken in turn: a thread that takes a piece needs the GIL, and on a machine where
    waking a thread costs tens of microseconds the threads then queue for it."""
    B, n = Q.shape
    count = thread_count(B, n, threads)
    args = (c.topology, c.packed, drive, a_base, Q, QD, QDD, QDR, plain, wrench_body, T_body_frame, W, out,
            floating_root, ROOT, c.root_packed, out_root)
    if count == 1:
        _kernel(*args, 0, B)
        return
    chunks = -(-B // CHUNK)
    cuts = [min(B, (chunks * t // count) * CHUNK) for t in range(count + 1)]
    pool = _executor(count - 1)
    futures = [pool.submit(_kernel, *args, cuts[t], cuts[t + 1]) for t in range(1, count)]
    try:
        _kernel(*args, cuts[0], cuts[1])
    finally:
        for future in futures:
            future.result()


# -- the compiled kernels -----------------------------------------------------------
#
# A chunk's state is one array S of shape (n + 1, _ROWS * CHUNK): row i holds body i's
# quantities, each as CHUNK consecutive values (one per state of the chunk), at the
# offsets below times CHUNK; row n is the base (w = wr = wd = 0, a = a_base; its f, mu are
# a sink for the bodies hanging from the base). A body's loop reads and writes its own
# row and its parent's, at offsets the compiler knows, so that it proves the accesses
# independent with one check and vectorises the loop.

_W, _WR, _WD, _A = 0, 3, 6, 9          # angular velocity, reference one, angular acceleration, origin acceleration
_F, _MU = 12, 15                       # force and moment from the children (and a wrench)
_U = 18                                # the joint force
_THETA, _QD, _QDD, _QDR = 19, 20, 21, 22
_R, _COS, _SIN = 23, 26, 27            # the body origin in the parent frame (prismatic joints); cos, sin (revolute)
_ROWS = 28


@jitable
def _vec(b, i, j):
    """(b[i, j], b[i, j + 1], b[i, j + 2]): a 3-vector of a packed row."""
    return (b[i, j], b[i, j + 1], b[i, j + 2])


@jitable
def _mat(b, i, j):
    """A 3x3 matrix stored row-major from b[i, j], as three row 3-vectors."""
    return (_vec(b, i, j), _vec(b, i, j + 3), _vec(b, i, j + 6))


@jitable
def _ix(j, k):
    """The index of offset j, state k, in a body's row: unsigned, so that numba emits no
    negative-index wraparound (which would keep the compiler from vectorising)."""
    return np.uint64(j * CHUNK + k)


@jitable
def _get(row, j, k):
    """The 3-vector at offset j of state k, in a body's row of a chunk's state."""
    return (row[_ix(j, k)], row[_ix(j + 1, k)], row[_ix(j + 2, k)])


@jitable
def _set(row, j, k, v):
    """Store the 3-vector v at offset j of state k."""
    row[_ix(j, k)] = v[0]
    row[_ix(j + 1, k)] = v[1]
    row[_ix(j + 2, k)] = v[2]


@jitable(inline=True)
def _forward(prismatic, plain, m, own, par, R, axis, r_joint, axis_in_parent):
    """The forward step of a body (its row own, its parent's par) for the m states of a
    chunk; prismatic and plain are constants of each caller, so the loops have no branch."""
    if prismatic:
        for k in range(m):
            r, c, s = ne_steps.joint_motion(True, r_joint, axis_in_parent, own[_ix(_THETA, k)])
            _set(own, _R, k, r)
    else:
        # cos and sin by nedyn.trig (as joint_motion has them), vectorised; then libm's for
        # the rare angles outside the reduction's range
        for k in range(m):
            s, c = trig.sincos_reduced(own[_ix(_THETA, k)])
            own[_ix(_COS, k)] = c
            own[_ix(_SIN, k)] = s
        for k in range(m):
            s, c = trig.sincos_fixup(own[_ix(_THETA, k)], own[_ix(_SIN, k)], own[_ix(_COS, k)])
            own[_ix(_COS, k)] = c
            own[_ix(_SIN, k)] = s
    for k in range(m):
        if prismatic:
            r, c, s = _get(own, _R, k), 1.0, 0.0
        else:
            r, c, s = r_joint, own[_ix(_COS, k)], own[_ix(_SIN, k)]
        w_p = _get(par, _W, k)
        wr_p = w_p if plain else _get(par, _WR, k)
        w, wr, wd, a = ne_steps.forward_step(prismatic, R, axis, r, c, s, own[_ix(_QD, k)],
                                             own[_ix(_QDD, k)], own[_ix(_QDR, k)], plain, w_p, wr_p,
                                             _get(par, _WD, k), _get(par, _A, k))
        _set(own, _W, k, w)
        if not plain:
            _set(own, _WR, k, wr)
        _set(own, _WD, k, wd)
        _set(own, _A, k, a)
        _set(own, _F, k, (0.0, 0.0, 0.0))     # the children's force and moment, summed in the backward pass
        _set(own, _MU, k, (0.0, 0.0, 0.0))


@jitable(inline=True)
def _backward(prismatic, plain, m, own, par, R, axis, mass, com, inertia, r_joint, d0, d1, d2, d3):
    """The backward step of a body for the m states of a chunk: its joint force, and its
    force and moment added to its parent's."""
    for k in range(m):
        w = _get(own, _W, k)
        wr = w if plain else _get(own, _WR, k)
        rigid, f, mu = ne_steps.body_force(prismatic, axis, mass, com, inertia, plain, w, wr, _get(own, _WD, k),
                                           _get(own, _A, k), _get(own, _F, k), _get(own, _MU, k))
        own[_ix(_U, k)] = drives.joint_force(rigid, own[_ix(_QD, k)], own[_ix(_QDD, k)], d0, d1, d2, d3)
        if prismatic:
            r, c, s = _get(own, _R, k), 1.0, 0.0
        else:
            r, c, s = r_joint, own[_ix(_COS, k)], own[_ix(_SIN, k)]
        f_p, mu_p = ne_steps.to_parent(prismatic, R, axis, c, s, r, f, mu)
        _set(par, _F, k, v3.add(_get(par, _F, k), f_p))
        _set(par, _MU, k, v3.add(_get(par, _MU, k), mu_p))


def _specialise(prismatic: bool, plain: bool) -> tuple:
    """``_forward`` and ``_backward`` for one joint type and one variant, prismatic and
    plain closure variables, so constants of the compiled code.

    Each closure gets a qualified name of its own ("forward_prismatic_plain", ...). numba
    names the machine code of a function by its qualified name, a counter of the process
    that compiled it and its argument types (numba issue 10486). Under one shared name,
    a kernel loaded from numba's disk cache, compiled by a process that had counted
    differently, could call the machine code of another variant already in this process.
    Measured, with a cache grown over many sessions and one test order: a prismatic
    joint's wrench went through the revolute steps (J^T w off by as much as w itself).
    Distinct names cannot be linked in place of each other."""

    def forward(m, own, par, R, axis, r_joint, axis_in_parent):
        _forward(prismatic, plain, m, own, par, R, axis, r_joint, axis_in_parent)

    def backward(m, own, par, R, axis, mass, com, inertia, r_joint, d0, d1, d2, d3):
        _backward(prismatic, plain, m, own, par, R, axis, mass, com, inertia, r_joint, d0, d1, d2, d3)

    variant = ("prismatic" if prismatic else "revolute") + ("_plain" if plain else "_reference")
    for step in (forward, backward):
        step.__name__ = step.__qualname__ = f"{step.__name__}_{variant}"
    return jitable(forward), jitable(backward)


_FORWARD_RP, _BACKWARD_RP = _specialise(False, True)      # revolute, plain NE
_FORWARD_R, _BACKWARD_R = _specialise(False, False)       # revolute, with a reference velocity qdr
_FORWARD_PP, _BACKWARD_PP = _specialise(True, True)       # prismatic, plain NE
_FORWARD_P, _BACKWARD_P = _specialise(True, False)        # prismatic, with qdr


if COMPILED:
    @compiled(v3, drives, ne_steps, trig, nogil=True)
    def _kernel(topology, packed, drive, a_base, Q, QD, QDD, QDR, plain, wrench_body, T_body_frame, W, out,
                floating_root, ROOT, root_packed, out_root, start, stop):
        """The compiled kernel: states start..stop-1 of the batch, CHUNK at a time. With
        floating_root, ROOT[k] holds the root's (w, wr, wd, a_origin) at state k (the base
        row's motion) and out_root[k] receives the root's (f, mu)."""
        n = Q.shape[1]
        S = np.empty((n + 1, _ROWS * CHUNK))     # every value is written before it is read, but the base's
        base = S[n]
        for k in range(CHUNK):
            _set(base, _W, k, (0.0, 0.0, 0.0))
            _set(base, _WR, k, (0.0, 0.0, 0.0))
            _set(base, _WD, k, (0.0, 0.0, 0.0))
            _set(base, _A, k, (a_base[0], a_base[1], a_base[2]))
        p_frame = (T_body_frame[0, 3], T_body_frame[1, 3], T_body_frame[2, 3])
        for k0 in range(start, stop, CHUNK):
            m = min(CHUNK, stop - k0)
            if floating_root:       # the root's motion, per state; its children's force and moment from zero
                for k in range(m):
                    state = np.uint64(k0 + k)
                    _set(base, _W, k, (ROOT[state, 0], ROOT[state, 1], ROOT[state, 2]))
                    _set(base, _WR, k, (ROOT[state, 3], ROOT[state, 4], ROOT[state, 5]))
                    _set(base, _WD, k, (ROOT[state, 6], ROOT[state, 7], ROOT[state, 8]))
                    _set(base, _A, k, (ROOT[state, 9], ROOT[state, 10], ROOT[state, 11]))
                    _set(base, _F, k, (0.0, 0.0, 0.0))
                    _set(base, _MU, k, (0.0, 0.0, 0.0))
            for i in range(n):      # the chunk's joint values, transposed into the rows
                row, offset = S[i], packed[i, PACK_OFFSET]
                for k in range(m):
                    state = np.uint64(k0 + k)
                    row[_ix(_THETA, k)] = Q[state, i] + offset
                    row[_ix(_QD, k)] = QD[state, i]
                    row[_ix(_QDD, k)] = QDD[state, i]
                    row[_ix(_QDR, k)] = QDR[state, i]
            # forward pass: velocities and accelerations, base to leaves
            for i in range(n):
                own, par = S[i], S[topology[i, 0] if topology[i, 0] >= 0 else n]
                R, axis, r_joint = _mat(packed, i, PACK_R), _vec(packed, i, PACK_AXIS), _vec(packed, i, PACK_P)
                axis_in_parent = _vec(packed, i, PACK_AXIS_IN_PARENT)
                if topology[i, 1]:
                    if plain:
                        _FORWARD_PP(m, own, par, R, axis, r_joint, axis_in_parent)
                    else:
                        _FORWARD_P(m, own, par, R, axis, r_joint, axis_in_parent)
                elif plain:
                    _FORWARD_RP(m, own, par, R, axis, r_joint, axis_in_parent)
                else:
                    _FORWARD_R(m, own, par, R, axis, r_joint, axis_in_parent)
            if wrench_body >= 0:    # T_body_frame is 4x4: its top-left 3x3 block is the rotation
                own = S[wrench_body]
                for k in range(m):
                    state = np.uint64(k0 + k)
                    f_w, mu_w = ne_steps.wrench_in_body(T_body_frame, p_frame, (W[state, 0], W[state, 1], W[state, 2]),
                                                        (W[state, 3], W[state, 4], W[state, 5]))
                    _set(own, _F, k, f_w)
                    _set(own, _MU, k, mu_w)
            # backward pass: forces and moments, leaves to base
            for i in range(n - 1, -1, -1):
                own, par = S[i], S[topology[i, 0] if topology[i, 0] >= 0 else n]
                R, axis, r_joint = _mat(packed, i, PACK_R), _vec(packed, i, PACK_AXIS), _vec(packed, i, PACK_P)
                mass, com, inertia = packed[i, PACK_MASS], _vec(packed, i, PACK_COM), _mat(packed, i, PACK_INERTIA)
                d0, d1, d2, d3 = drive[0, i], drive[1, i], drive[2, i], drive[3, i]
                if topology[i, 1]:
                    if plain:
                        _BACKWARD_PP(m, own, par, R, axis, mass, com, inertia, r_joint, d0, d1, d2, d3)
                    else:
                        _BACKWARD_P(m, own, par, R, axis, mass, com, inertia, r_joint, d0, d1, d2, d3)
                elif plain:
                    _BACKWARD_RP(m, own, par, R, axis, mass, com, inertia, r_joint, d0, d1, d2, d3)
                else:
                    _BACKWARD_R(m, own, par, R, axis, mass, com, inertia, r_joint, d0, d1, d2, d3)
            for i in range(n):
                row = S[i]
                for k in range(m):
                    out[np.uint64(k0 + k), i] = row[_ix(_U, k)]
            if floating_root:       # the root body's own force and moment, its children's added
                com, inertia = _vec(root_packed, 0, PACK_COM), _mat(root_packed, 0, PACK_INERTIA)
                for k in range(m):
                    w = _get(base, _W, k)
                    wr = w if plain else _get(base, _WR, k)
                    _, f, mu = ne_steps.body_force(False, (0.0, 0.0, 1.0), root_packed[0, PACK_MASS], com, inertia,
                                                   plain, w, wr, _get(base, _WD, k), _get(base, _A, k),
                                                   _get(base, _F, k), _get(base, _MU, k))
                    state = np.uint64(k0 + k)
                    out_root[state, 0], out_root[state, 1], out_root[state, 2] = f
                    out_root[state, 3], out_root[state, 4], out_root[state, 5] = mu

    @compiled(v3, drives, ne_steps, trig, nogil=True, forceinline=True)   # the steps inlined: no calls
    def _one_state(pack, q, qd, qdd, out):
        """The plain NE of one state with drives: q, qd, qdd, out hold n values each (any
        shape); pack is a one-state pack (``_one_state_pack``)."""
        n = pack.shape[0] - 1
        q, qd, qdd, u = q.ravel(), qd.ravel(), qdd.ravel(), out.ravel()
        S = np.empty((n + 1, _ROWS))       # row i: body i's quantities at the offsets of the chunks (one state)
        for j in range(_A):
            S[n, j] = 0.0
        S[n, _A], S[n, _A + 1], S[n, _A + 2] = pack[n, 0], pack[n, 1], pack[n, 2]
        for i in range(n):
            p, prismatic = int(pack[i, _ONE_PARENT]), pack[i, _ONE_PRISMATIC] != 0.0
            p = p if p >= 0 else n
            R, axis, r_joint = _mat(pack, i, PACK_R), _vec(pack, i, PACK_AXIS), _vec(pack, i, PACK_P)
            r, c, s = ne_steps.joint_motion(prismatic, r_joint, _vec(pack, i, PACK_AXIS_IN_PARENT),
                                            q[i] + pack[i, PACK_OFFSET])
            w_p = _vec(S, p, _W)
            w, wr, wd, a = ne_steps.forward_step(prismatic, R, axis, r, c, s, qd[i], qdd[i], qd[i], True, w_p, w_p,
                                                 _vec(S, p, _WD), _vec(S, p, _A))
            S[i, _W], S[i, _W + 1], S[i, _W + 2] = w
            S[i, _WD], S[i, _WD + 1], S[i, _WD + 2] = wd
            S[i, _A], S[i, _A + 1], S[i, _A + 2] = a
            S[i, _R], S[i, _R + 1], S[i, _R + 2] = r
            S[i, _COS], S[i, _SIN] = c, s
            for j in range(_F, _MU + 3):
                S[i, j] = 0.0
        for i in range(n - 1, -1, -1):
            p, prismatic = int(pack[i, _ONE_PARENT]), pack[i, _ONE_PRISMATIC] != 0.0
            p = p if p >= 0 else n
            R, axis, w = _mat(pack, i, PACK_R), _vec(pack, i, PACK_AXIS), _vec(S, i, _W)
            rigid, f, mu = ne_steps.body_force(prismatic, axis, pack[i, PACK_MASS], _vec(pack, i, PACK_COM),
                                               _mat(pack, i, PACK_INERTIA), True, w, w, _vec(S, i, _WD),
                                               _vec(S, i, _A), _vec(S, i, _F), _vec(S, i, _MU))
            u[i] = drives.joint_force(rigid, qd[i], qdd[i], pack[i, _ONE_DRIVE], pack[i, _ONE_DRIVE + 1],
                                      pack[i, _ONE_DRIVE + 2], pack[i, _ONE_DRIVE + 3])
            f_p, mu_p = ne_steps.to_parent(prismatic, R, axis, S[i, _COS], S[i, _SIN], _vec(S, i, _R), f, mu)
            f_p, mu_p = v3.add(_vec(S, p, _F), f_p), v3.add(_vec(S, p, _MU), mu_p)
            S[p, _F], S[p, _F + 1], S[p, _F + 2] = f_p
            S[p, _MU], S[p, _MU + 1], S[p, _MU + 2] = mu_p
