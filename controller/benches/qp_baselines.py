"""Baseline QP solvers on the recorded whole-body QP tick, for the wbc_qp bench.

Solves shared/reference/wbc_qp_atlas_tick.json,
    min 1/2 x'Hx + g'x  s.t.  Aeq x = beq,  lb <= x <= ub,
with quadprog (cold: every call from scratch), proxsuite dense warm (updated with the
tick's data and re-solved from its previous solution) and proxsuite cold (set up and
solved every call).

    qp_baselines.py <reference json> <samples>   one JSON object: per solver median/p99 (µs),
                                                 objective, max |x - x_ref|, residuals
    qp_baselines.py --serve <reference json>     for the bench: prints "ready", then for each
                                                 stdin line "run K" prints one JSON line of
                                                 K timings (ns) per solver, and for "result"
                                                 the accuracy of each solver's last solution
"""

import json
import sys
import time

import numpy as np
import proxsuite
import quadprog

SOLVERS = ("quadprog_cold", "proxsuite_warm", "proxsuite_cold")


class Baselines:
    def __init__(self, path):
        d = json.load(open(path))
        n, n_eq = d["n"], d["n_eq"]
        self.n, self.n_eq = n, n_eq
        self.H = np.array(d["H_rowmajor"]).reshape(n, n)
        self.g = np.array(d["g"])
        self.Aeq = np.array(d["Aeq_rowmajor"]).reshape(n_eq, n)
        self.beq = np.array(d["beq"])
        self.lb, self.ub = np.array(d["lb"]), np.array(d["ub"])
        self.x_ref = np.array(d["x_ref_clarabel_tol1e-10"])
        self.objective_ref = d["objective_ref"]
        # quadprog: min 1/2 x'Gx - a'x  s.t.  C'x >= b, the first meq rows equalities.
        self.C = np.vstack([self.Aeq, np.eye(n), -np.eye(n)]).T.copy()
        self.b = np.concatenate([self.beq, self.lb, -self.ub])
        self.a = -self.g
        self.warm = self.make_proxsuite()
        self.warm.init(self.H, self.g, self.Aeq, self.beq, None, None, None, self.lb, self.ub)
        # Solve once before switching to warm starts: proxsuite 0.8.0 segfaults when the
        # first solve asks for WARM_START_WITH_PREVIOUS_RESULT.
        self.warm.solve()
        self.warm.settings.initial_guess = (
            proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        )
        self.x = {}
        self.iterations = {}

    def make_proxsuite(self):
        qp = proxsuite.proxqp.dense.QP(self.n, self.n_eq, 0, True)
        qp.settings.eps_abs = 1e-9
        qp.settings.eps_rel = 0.0
        qp.settings.verbose = False
        return qp

    def quadprog_cold(self):
        self.x["quadprog_cold"] = quadprog.solve_qp(self.H, self.a, self.C, self.b, self.n_eq)[0]

    def proxsuite_warm(self):
        qp = self.warm
        qp.update(self.H, self.g, self.Aeq, self.beq, None, None, None, self.lb, self.ub)
        qp.solve()
        self.x["proxsuite_warm"] = qp.results.x
        self.iterations["proxsuite_warm"] = qp.results.info.iter

    def proxsuite_cold(self):
        qp = self.make_proxsuite()
        qp.init(self.H, self.g, self.Aeq, self.beq, None, None, None, self.lb, self.ub)
        qp.solve()
        self.x["proxsuite_cold"] = qp.results.x
        self.iterations["proxsuite_cold"] = qp.results.info.iter

    def run(self, k):
        out = {}
        for name in SOLVERS:
            solve = getattr(self, name)
            samples = []
            for _ in range(k):
                t0 = time.perf_counter_ns()
                solve()
                samples.append(time.perf_counter_ns() - t0)
            out[name] = samples
        return out

    def result(self):
        out = {"objective_ref": self.objective_ref}
        for name in SOLVERS:
            x = np.array(self.x[name])
            out[name] = {
                "objective": float(0.5 * x @ self.H @ x + self.g @ x),
                "max_dx": float(np.max(np.abs(x - self.x_ref))),
                "eq_residual": float(np.max(np.abs(self.Aeq @ x - self.beq))),
                "bound_violation": float(max(np.max(self.lb - x), np.max(x - self.ub), 0.0)),
                "iterations": int(self.iterations.get(name, -1)),
            }
        return out


def percentiles(samples_ns):
    a = np.sort(np.asarray(samples_ns, dtype=float)) / 1e3
    return float(np.median(a)), float(a[min(len(a) - 1, int(np.ceil(0.99 * len(a))) - 1)])


def main():
    if sys.argv[1] == "--serve":
        b = Baselines(sys.argv[2])
        b.run(5)
        print("ready", flush=True)
        for line in sys.stdin:
            cmd = line.split()
            if cmd and cmd[0] == "run":
                print(json.dumps(b.run(int(cmd[1]))), flush=True)
            elif cmd and cmd[0] == "result":
                print(json.dumps(b.result()), flush=True)
        return
    b = Baselines(sys.argv[1])
    b.run(20)
    samples = b.run(int(sys.argv[2]))
    out = b.result()
    for name in SOLVERS:
        out[name]["median_us"], out[name]["p99_us"] = percentiles(samples[name])
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
