"""Time Pinocchio (pin from PyPI) on the same Atlas model and state as benches/dynamics.rs.

Usage: python pinocchio_timing.py <urdf> <state.json> <samples> <batch>
Prints one JSON object: {name: {"median_us": .., "p99_us": .., "samples": ..}, "version": ..}.
Each sample times `batch` back-to-back calls and divides, as the Rust side does.
Python call overhead is included (it is part of calling Pinocchio from Python).
"""
import json
import sys
import time

import numpy as np
import pinocchio as pin


def main():
    urdf, state_path, samples, batch = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    data = model.createData()
    st = json.load(open(state_path))
    q, v, a = (np.array(st[k], dtype=float) for k in ("q", "v", "a"))
    lf, rf = model.getFrameId("l_foot"), model.getFrameId("r_foot")
    LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def feet():
        pin.computeFrameJacobian(model, data, q, lf, LWA)
        pin.computeFrameJacobian(model, data, q, rf, LWA)

    cases = {
        "rnea": lambda: pin.rnea(model, data, q, v, a),
        "crba": lambda: pin.crba(model, data, q),
        "centroidal_map_and_bias": lambda: pin.computeCentroidalMapTimeVariation(model, data, q, v),
        "foot_jacobians": feet,
        "forward_kinematics": lambda: pin.forwardKinematics(model, data, q),
        "compute_all_terms": lambda: pin.computeAllTerms(model, data, q, v),
        "aba": lambda: pin.aba(model, data, q, v, a),
    }
    out = {"version": pin.__version__}
    for name, fn in cases.items():
        for _ in range(batch * 5):
            fn()
        per_call = []
        for _ in range(samples):
            t0 = time.perf_counter_ns()
            for _ in range(batch):
                fn()
            per_call.append((time.perf_counter_ns() - t0) / batch / 1000.0)
        per_call.sort()
        out[name] = {
            "median_us": per_call[len(per_call) // 2],
            "p99_us": per_call[min(len(per_call) - 1, int(0.99 * len(per_call)))],
            "samples": samples,
        }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
