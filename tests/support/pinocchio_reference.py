"""Pinocchio's u, M and g in nedyn's joint order, for the URDF tests.

Joints are mapped by name (Pinocchio may order sibling branches differently); a
continuous joint is (cos q, sin q) in Pinocchio's configuration. Pinocchio's rnea
ignores URDF damping and friction, so it is compared with ``robot.rigid_body()``.
"""

import numpy as np
import pinocchio as pin


def load_file(path):
    return pin.buildModelFromUrdf(str(path))


def load_text(xml: str):
    return pin.buildModelFromXML(xml)


def _indices(model, robot):
    joints = [model.joints[model.getJointId(name)] for name in robot.joint_names]
    missing = [name for name in robot.joint_names if not model.existJointName(name)]
    assert not missing, f"Pinocchio has no joints {missing}"
    assert model.nv == robot.n, (model.nv, robot.n)
    return joints


def configuration(model, robot, q):
    """Pinocchio's q (nq,) from nedyn's joint angles q (n,)."""
    qp = np.zeros(model.nq)
    for joint, angle in zip(_indices(model, robot), q):
        if joint.nq == 2:
            qp[joint.idx_q:joint.idx_q + 2] = np.cos(angle), np.sin(angle)
        else:
            qp[joint.idx_q] = angle
    return qp


def terms(model, robot, q, qd, qdd):
    """(u, M, g) from Pinocchio's rnea, crba and computeGeneralizedGravity, one state,
    in nedyn's joint order."""
    data = model.createData()
    v_index = np.array([joint.idx_v for joint in _indices(model, robot)])
    v, a = np.zeros(model.nv), np.zeros(model.nv)
    v[v_index], a[v_index] = qd, qdd
    qp = configuration(model, robot, q)
    u = pin.rnea(model, data, qp, v, a)[v_index]
    M = pin.crba(model, data, qp)
    M = np.triu(M) + np.triu(M, 1).T           # as returned to Python: symmetric already
    g = pin.computeGeneralizedGravity(model, data, qp)[v_index]
    return u, M[np.ix_(v_index, v_index)], g
