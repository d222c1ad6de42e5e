"""Baseline QP solvers on the recorded whole-body QP tick, for the wbc_qp bench.

Reads shared/reference/wbc_qp_atlas_tick.json, solves
    min 1/2 x'Hx + g'x  s.t.  Aeq x = beq,  lb <= x <= ub
with quadprog (cold: every call from scratch) and proxsuite (dense; warm: re-solved from
its previous solution after an update with the tick's data; also cold), times N calls each,
and prints one JSON object: per solver median/p99 in microseconds, the objective reached,
and the max |x - x_ref|.  Usage: qp_baselines.py <reference json> <samples>
"""

import json
import sys
import time

import numpy as np


def percentiles(samples_ns):
    a = np.sort(np.asarray(samples_ns, dtype=float)) / 1e3
    return float(np.median(a)), float(a[min(len(a) - 1, int(np.ceil(0.99 * len(a))) - 1)])


def main():
    path, n_samples = sys.argv[1], int(sys.argv[2])
    d = json.load(open(path))
    n, n_eq = d["n"], d["n_eq"]
    H = np.array(d["H_rowmajor"]).reshape(n, n)
    g = np.array(d["g"])
    Aeq = np.array(d["Aeq_rowmajor"]).reshape(n_eq, n)
    beq = np.array(d["beq"])
    lb, ub = np.array(d["lb"]), np.array(d["ub"])
    x_ref = np.array(d["x_ref_clarabel_tol1e-10"])

    def report(x, samples):
        med, p99 = percentiles(samples)
        return {
            "median_us": med,
            "p99_us": p99,
            "objective": float(0.5 * x @ H @ x + g @ x),
            "max_dx": float(np.max(np.abs(x - x_ref))),
            "eq_residual": float(np.max(np.abs(Aeq @ x - beq))),
            "bound_violation": float(max(np.max(lb - x), np.max(x - ub), 0.0)),
        }

    out = {"objective_ref": d["objective_ref"]}

    import quadprog

    # quadprog: min 1/2 x'Gx - a'x  s.t.  C'x >= b, the first meq rows equalities.
    C = np.vstack([Aeq, np.eye(n), -np.eye(n)]).T.copy()
    b = np.concatenate([beq, lb, -ub])
    a = -g
    samples = []
    for i in range(n_samples + 20):
        t0 = time.perf_counter_ns()
        x = quadprog.solve_qp(H, a, C, b, n_eq)[0]
        t1 = time.perf_counter_ns()
        if i >= 20:
            samples.append(t1 - t0)
    out["quadprog_cold"] = report(x, samples)

    import proxsuite

    def make_qp():
        qp = proxsuite.proxqp.dense.QP(n, n_eq, 0, True)
        qp.settings.eps_abs = 1e-9
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        return qp

    samples = []
    for i in range(n_samples + 20):
        t0 = time.perf_counter_ns()
        qp = make_qp()
        qp.init(H, g, Aeq, beq, None, None, None, lb, ub)
        qp.solve()
        t1 = time.perf_counter_ns()
        if i >= 20:
            samples.append(t1 - t0)
    out["proxsuite_cold"] = report(qp.results.x.copy(), samples)
    out["proxsuite_cold"]["iterations"] = int(qp.results.info.iter)

    qp = make_qp()
    qp.init(H, g, Aeq, beq, None, None, None, lb, ub)
    # Solve once before switching to warm starts: proxsuite 0.8.0 segfaults when the
    # first solve asks for WARM_START_WITH_PREVIOUS_RESULT.
    qp.solve()
    qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    samples = []
    for i in range(n_samples + 20):
        t0 = time.perf_counter_ns()
        qp.update(H, g, Aeq, beq, None, None, None, lb, ub)
        qp.solve()
        t1 = time.perf_counter_ns()
        if i >= 20:
            samples.append(t1 - t0)
    out["proxsuite_warm"] = report(qp.results.x.copy(), samples)
    out["proxsuite_warm"]["iterations"] = int(qp.results.info.iter)

    print(json.dumps(out))


if __name__ == "__main__":
    main()
