"""Pinocchio's own reading of MJCF files (``pinocchio.buildModelFromMJCF``): the independent
witness of nedyn's reading of MJCF, which nedyn does through MuJoCo's compiler.

Its model and nedyn's joints:

- The file's free joint is its free flyer, whose coordinates are nedyn's but for one
  thing: its joint placement is the free body's pose in the file (4.1.0: a translation,
  (0, 1, 1) on humanoid_CMU; 3.9.0: with the body's rotation, euler 90 0 0 there), and
  its q is the pose relative to that placement, where MuJoCo's qpos (and nedyn's q) is
  the body's pose in the world. The instance composes nedyn's root pose with the
  placement's inverse (as the MuJoCo adapter reorders the quaternion): with 3.9.0 and
  without it, humanoid_CMU's gravity was off by the rotation. The file's
  hinges and slides keep their names, and a body with several joints is one composite
  joint ``Composite_<first joint>`` whose coordinates are those joints' in their order.
- It reads only the first body under ``<worldbody>``: a file with other moving bodies
  of the world gets fewer degrees of freedom, and the instance is Unsupported, naming
  the bodies left out.
- Gravity is Pinocchio's, not set from nedyn's reading: it is part of what Pinocchio
  reads (and it does not read ``<option gravity>``).

What its reading does differently from MuJoCo's compiler, found on the dm_control and
gymnasium models and on small files written to isolate each (tests/engines/test_mjcf.py).
Each is an ablation (``QUIRKS``): nedyn's reading of the file edited as Pinocchio reads
it, found from the file (naming its geoms), compared with Pinocchio's answers:

- it ignores ``<compiler settotalmass>`` (cheetah: every mass 1.51 times MuJoCo's);
- it ignores a geom's ``mass`` given by a default class (the geom gets its density's
  mass: acrobot 8.4 kg where the file says 1 kg);
- it leaves geoms with ``contype="0" conaffinity="0"`` (decorations) out of the inertia;
- it ignores ``<option gravity>`` and ``<flag gravity="disable">`` (it keeps (0, 0, -9.81));
- its ``computeCoriolisMatrix`` is no factorisation of its own bias forces on composite
  joints (C v + g != nonLinearEffects, Pinocchio issue 2053): with a fixed base,
  Kawasaki's formula over its bias forces agrees with nedyn; with a floating base (where
  that formula gives no Christoffel matrix), its build with one joint per coordinate does.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Callable, NamedTuple

import numpy as np

from .base import Ablation, Unsupported
from .silence import silenced

PINOCCHIO_GRAVITY = (0.0, 0.0, -9.81)


class Quirk(NamedTuple):
    """A way Pinocchio's MJCF reader differs from MuJoCo's compiler: found(spec) says where
    the file has it (a phrase naming the elements, or None), emulate(spec) edits the spec
    as Pinocchio reads it."""

    cause: str
    found: Callable
    emulate: Callable | None    # None: the decorations, which _without_decorations takes out


def _inertia_from_geoms(spec, body) -> bool:
    """Whether the compiler takes the body's inertia from its geoms."""
    mode = spec.compiler.inertiafromgeom        # mjINERTIAFROMGEOM_FALSE, _TRUE, _AUTO
    return int(mode) == 1 or (int(mode) == 2 and not body.explicitinertial)


def _mass_geoms(spec) -> list:
    """The geoms whose mass enters their body's inertia."""
    return [g for body in spec.bodies if body is not spec.worldbody and _inertia_from_geoms(spec, body)
            for g in body.geoms]


def _default_mass_geoms(spec) -> list:
    """Geoms whose mass comes from their default class (the class sets one, the geom has it)."""
    out = []
    for g in _mass_geoms(spec):
        default = spec.find_default(g.classname.name) if g.classname else None
        mass = default.geom.mass if default is not None else math.nan
        if not math.isnan(g.mass) and not math.isnan(mass) and g.mass == mass:
            out.append(g)
    return out


def _decorations(spec) -> list:
    """Geoms that collide with nothing (contype = conaffinity = 0)."""
    return [g for g in _mass_geoms(spec) if g.contype == 0 and g.conaffinity == 0]


def _named(geoms) -> str:
    names = [repr(g.name) if g.name else f"one of body {g.parent.name!r}" for g in geoms]     # spec ids are -1
    return f"{len(names)} geom{'s' if len(names) > 1 else ''} (" + ", ".join(names[:4]) + (
        ", ..." if len(names) > 4 else "") + ")"


def _set_nan_mass(spec):
    for g in _default_mass_geoms(spec):
        g.mass = math.nan                       # the geom's density gives its mass


def _double_decorations(spec):
    """The decorations' mass doubled (their density, or their mass where the file gives one)."""
    for g in _decorations(spec):
        if math.isnan(g.mass):
            g.density *= 2.0
        else:
            g.mass *= 2.0


def _without_decorations(read, robot):
    """nedyn's reading without the decorations' inertia, 2 A - B from the reading A and the
    reading B with their mass doubled: mass, first moment and the inertia about each body's
    origin are linear in the geoms' masses. (Deleting the geoms would leave bodies without
    mass, which MuJoCo's compiler refuses; Pinocchio gives them none.)"""
    a, b = read([]), read([_double_decorations])
    parts = [_moments(a.mass, a.com, a.inertia_com), _moments(b.mass, b.com, b.inertia_com)]
    mass, com, inertia = _inertials(*(2 * x - y for x, y in zip(*parts)))
    root = [_moments(r.root_mass, r.root_com, r.root_inertia_com) for r in (a, b)]
    root_mass, root_com, root_inertia = _inertials(*(2 * x - y for x, y in zip(*root)))
    return dataclasses.replace(a, mass=mass, com=com, inertia_com=inertia, root_mass=float(root_mass),
                               root_com=root_com, root_inertia_com=root_inertia)


def _moments(mass, com, inertia):
    """(mass, first moment m c, inertia about the body origin), for arrays of bodies or one."""
    mass, com = np.asarray(mass, dtype=float), np.asarray(com, dtype=float)
    cc = np.einsum("...i,...j->...ij", com, com)
    shift = mass[..., None, None] * (np.einsum("...ii", cc)[..., None, None] * np.eye(3) - cc)
    return mass, mass[..., None] * com, np.asarray(inertia) + shift


def _inertials(mass, first_moment, inertia_origin):
    """(mass, com, inertia about the com) back from ``_moments``' form; a body left without
    mass has its com at the origin."""
    safe = np.where(np.abs(mass) > 0, mass, 1.0)
    com = np.where(np.abs(mass)[..., None] > 0, first_moment / safe[..., None], 0.0)
    back = _moments(mass, com, np.zeros_like(inertia_origin))[2]
    return np.where(np.abs(mass) > 1e-300, mass, 0.0), com, inertia_origin - back


def _no_total_mass(spec):
    spec.compiler.settotalmass = -1.0


def _gravity_disabled(spec) -> bool:
    import mujoco
    return bool(spec.option.disableflags & mujoco.mjtDisableBit.mjDSBL_GRAVITY)


def _gravity_read(spec) -> str | None:
    """What the file says of gravity that Pinocchio does not read, or None."""
    if _gravity_disabled(spec):
        return 'flag gravity="disable"'
    if tuple(spec.option.gravity) != PINOCCHIO_GRAVITY:
        return f"gravity {' '.join(f'{x:g}' for x in spec.option.gravity)}"
    return None


def _default_gravity(spec):
    import mujoco
    spec.option.gravity = PINOCCHIO_GRAVITY
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)


QUIRKS = (
    Quirk("Pinocchio's MJCF reader ignores <compiler settotalmass>",
          lambda spec: f"settotalmass {spec.compiler.settotalmass:g} kg" if spec.compiler.settotalmass > 0 else None,
          _no_total_mass),
    Quirk("Pinocchio's MJCF reader ignores a geom mass given by a default class (the geom's density gives it)",
          lambda spec: _named(_default_mass_geoms(spec)) if _default_mass_geoms(spec) else None, _set_nan_mass),
    Quirk("Pinocchio's MJCF reader leaves geoms with contype = conaffinity = 0 out of the inertia",
          lambda spec: _named(_decorations(spec)) if _decorations(spec) else None, None),
    Quirk("Pinocchio's MJCF reader ignores <option gravity> and <flag gravity> (it keeps (0, 0, -9.81))",
          _gravity_read, _default_gravity),
)


COMPOSITE_CORIOLIS = ("Pinocchio's computeCoriolisMatrix is not a factorisation of its own bias forces on composite "
                      "joints (C v + g != nonLinearEffects, Pinocchio issue 2053)")


#: the composite-joint ablations explain Pinocchio's Coriolis matrix, nothing else
CORIOLIS_ONLY = frozenset({"coriolis_matrix"})


def ablations(robot) -> list:
    """The quirks this MJCF file has, each an Ablation comparing Pinocchio with nedyn's
    reading of the file edited as Pinocchio reads it, then all of them together; with
    composite joints, the Coriolis matrix by Kawasaki's formula over Pinocchio's bias forces
    (with the quirks' reading, if any)."""
    from nedyn.mjcf import read_spec

    spec = read_spec(robot.path)
    found = [(quirk, where) for quirk in QUIRKS if (where := quirk.found(spec)) is not None]
    out = [Ablation(f"{quirk.cause}: {where}", {}, "native", _reading(robot, [quirk]), "engine")
           for quirk, where in found]
    every = "; ".join(f"{quirk.cause}: {where}" for quirk, where in found)
    if len(found) > 1:
        out.append(Ablation(every, {}, "native", _reading(robot, [quirk for quirk, _ in found]), "engine"))
    composites = [b for b in dict.fromkeys(robot.description.joint_bodies)
                  if robot.description.joint_bodies.count(b) > 1]
    if composites:
        bodies = f"the bodies {', '.join(map(repr, composites[:4]))}"
        if robot.floating:              # Kawasaki's polarisation gives no Christoffel C for a body twist
            out.append(Ablation(f"{COMPOSITE_CORIOLIS}; its build with one joint per coordinate (the canonical "
                                f"build) agrees: {bodies}", {}, "canonical", None, "engine", CORIOLIS_ONLY))
        else:
            out.append(Ablation(f"{COMPOSITE_CORIOLIS}; Kawasaki's formula over its bias forces agrees: {bodies}"
                                + (f"; {every}" if every else ""), {"kawasaki_coriolis": True}, "native",
                                _reading(robot, [quirk for quirk, _ in found]) if found else None, "engine",
                                CORIOLIS_ONLY))
    return out


def _reading(robot, quirks: list) -> Callable:
    """robot -> nedyn's reading of its file edited by the quirks, as Pinocchio is compared
    with it (without friction)."""
    from nedyn import ModelError
    from nedyn.mjcf import read_spec, robot_from_spec

    def read(extra):
        spec = read_spec(robot.path)
        for edit in [q.emulate for q in quirks if q.emulate] + extra:
            edit(spec)
        try:
            return robot_from_spec(spec, robot.path, base=robot.base_type)
        except ModelError as e:        # the edit leaves a body MuJoCo's compiler refuses
            raise Unsupported(f"nedyn cannot read {robot.path} as Pinocchio does: {e}") from None

    def variant(_):
        decorations = any(q.emulate is None for q in quirks)
        return (_without_decorations(read, robot) if decorations else read([])).without_friction()
    return variant


def instance(engine, pin, robot):
    """Pinocchio's instance of its own reading of the robot's MJCF file."""
    from .pinocchio_adapter import PinocchioInstance

    path = str(robot.path)
    try:
        with silenced():                # its MJCF reader prints what it skips
            model = pin.buildModelFromMJCF(path)
    except Exception as e:              # Pinocchio raises ValueError/RuntimeError with its reason
        raise Unsupported(f"Pinocchio refuses {path}: {' '.join(str(e).split())}") from None
    if model.nv != robot.nv:
        left_out = _left_out(robot, model)
        raise Unsupported(f"Pinocchio's MJCF reader gives {robot.name!r} {model.nv} degrees of freedom, the file "
                          f"{robot.nv}" + (f": it reads only the first body under <worldbody>, and leaves out "
                                           f"{left_out}" if left_out else ""))
    return PinocchioInstance(engine, robot, "native", pin, model, columns=_columns(model, robot))


def _left_out(robot, model) -> str:
    """The MuJoCo bodies of the robot's joints that Pinocchio's model has no joint of."""
    names = set(model.names)
    bodies = list(dict.fromkeys(b for b, j in zip(robot.description.joint_bodies, robot.joint_names)
                                if j not in names and f"Composite_{j}" not in names))
    shown = ", ".join(repr(b) for b in bodies[:4])
    return shown + (f" and {len(bodies) - 4} more bodies" if len(bodies) > 4 else "")


def _columns(model, robot) -> tuple:
    """(v index per dof, (q index, nq) per joint) of nedyn's joints in Pinocchio's MJCF
    model, a composite joint's coordinates being its body's joints' in their order."""
    where = {}
    bodies, names = robot.description.joint_bodies, robot.joint_names
    for jid in range(1, model.njoints):
        joint, name = model.joints[jid], model.names[jid]
        if joint.shortname() == "JointModelFreeFlyer":
            continue
        if name.startswith("Composite_") and name[len("Composite_"):] in names:
            first = names.index(name[len("Composite_"):])
            members = [i for i in range(robot.n) if bodies[i] == bodies[first]]
            if joint.nq != joint.nv or len(members) != joint.nv:
                raise Unsupported(f"Pinocchio's composite joint {name!r} of {robot.name!r} has {joint.nv} "
                                  f"coordinates, the file's body {bodies[first]!r} {len(members)} joints")
            for k, i in enumerate(members):
                where[names[i]] = (joint.idx_v + k, (joint.idx_q + k, 1))
        elif name in names:
            where[name] = (joint.idx_v, (joint.idx_q, joint.nq))
    missing = [j for j in names if j not in where]
    if missing:
        raise Unsupported(f"Pinocchio's MJCF model of {robot.name!r} has no joint {', '.join(map(repr, missing[:4]))}")
    base = list(range(6)) if robot.floating else []
    return np.array(base + [where[j][0] for j in names]), [where[j][1] for j in names]
