"""Fresh Pinocchio reference values on the project's Atlas model at random states.

Usage: python pinocchio_live.py <urdf> <seed> <count>
Prints JSON {"vectors": [...]} in the layout of shared/reference/pinocchio_atlas_vectors.json
(row-major matrices; LOCAL_WORLD_ALIGNED foot Jacobians), plus quantities that file
lacks: ABA, RNEA with external forces, LOCAL Jacobians and J̇v of the feet.
"""
import json
import sys

import numpy as np
import pinocchio as pin


def main():
    urdf, seed, count = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    # A fresh Data per call: some Pinocchio functions read fields that earlier calls
    # left behind (computeCentroidalMapTimeVariation after rnea with forces, e.g.).
    fresh = model.createData
    rng = np.random.default_rng(seed)
    lo = np.maximum(model.lowerPositionLimit[7:], -3.0)
    hi = np.minimum(model.upperPositionLimit[7:], 3.0)
    LWA, LOCAL = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
    out = []
    for _ in range(count):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = np.concatenate([rng.uniform(-1, 1, 3), quat, rng.uniform(lo, hi)])
        v = rng.uniform(-2, 2, model.nv)
        a = rng.uniform(-5, 5, model.nv)
        tau_in = rng.uniform(-50, 50, model.nv)
        fext = [pin.Force.Zero()] + [pin.Force(rng.uniform(-20, 20, 3), rng.uniform(-2, 2, 3)) for _ in range(model.njoints - 1)]
        rec = {"q": q.tolist(), "v": v.tolist(), "a": a.tolist(), "tau_in": tau_in.tolist()}
        rec["fext"] = [np.concatenate([f.linear, f.angular]).tolist() for f in fext[1:]]
        rec["rnea_tau"] = pin.rnea(model, fresh(), q, v, a).tolist()
        rec["rnea_fext_tau"] = pin.rnea(model, fresh(), q, v, a, fext).tolist()
        rec["nonlinear_effects"] = pin.nonLinearEffects(model, fresh(), q, v).tolist()
        rec["gravity_torque"] = pin.computeGeneralizedGravity(model, fresh(), q).tolist()
        M = pin.crba(model, fresh(), q)
        M = np.triu(M) + np.triu(M, 1).T
        rec["mass_matrix_rowmajor_nvxnv"] = M.flatten().tolist()
        rec["aba_ddq"] = pin.aba(model, fresh(), q, v, tau_in).tolist()
        data = fresh()
        pin.computeCentroidalMapTimeVariation(model, data, q, v)
        rec["centroidal_map_Ag_rowmajor_6xnv"] = data.Ag.flatten().tolist()
        rec["centroidal_momentum_h"] = (data.Ag @ v).tolist()
        rec["dAg_times_v"] = (data.dAg @ v).tolist()
        data = fresh()
        rec["com"] = pin.centerOfMass(model, data, q, v).tolist()
        rec["vcom"] = data.vcom[0].tolist()
        data = fresh()
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.computeJointJacobians(model, data, q)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.updateFramePlacements(model, data)
        feet = {}
        for name in ("l_foot", "r_foot", "l_sole", "r_sole"):
            fid = model.getFrameId(name)
            M_f = data.oMf[fid]
            feet[name] = {
                "translation": M_f.translation.tolist(),
                "rotation_rowmajor": M_f.rotation.flatten().tolist(),
                "jacobian_local_world_aligned_rowmajor_6xnv": pin.getFrameJacobian(model, data, fid, LWA).flatten().tolist(),
                "jacobian_local_rowmajor_6xnv": pin.getFrameJacobian(model, data, fid, LOCAL).flatten().tolist(),
                "jdot_v_local_world_aligned": (pin.getFrameJacobianTimeVariation(model, data, fid, LWA) @ v).tolist(),
                "jdot_v_local": (pin.getFrameJacobianTimeVariation(model, data, fid, LOCAL) @ v).tolist(),
            }
        rec["feet"] = feet
        out.append(rec)
    print(json.dumps({"generator": f"pinocchio_live.py (Pinocchio {pin.__version__})", "vectors": out}))


if __name__ == "__main__":
    main()
