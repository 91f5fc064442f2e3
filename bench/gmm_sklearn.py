#!/usr/bin/python3
"""Reference side of `crowdctl bench gmm`: scikit-learn's GaussianMixture on the same data.

Usage: /usr/bin/python3 bench/gmm_sklearn.py POINTS.csv INIT.json

POINTS.csv: one sample per line, "x y" (whitespace separated).
INIT.json:  {"tol", "reg_covar", "max_iter", "repeats",
             "fit": {"k", "weights", "means", "covariances"},
             "sweep": [{"k", "weights", "means", "covariances"}, ...]}
The initial parameters are crowdctl's own k-means++ initial models, passed through
weights_init / means_init / precisions_init so both implementations run EM from the same start
and converge to the same optimum. fit() is timed internally with time.perf_counter over
`repeats` runs (loading and the conversion of the initial covariances to precisions are not
timed). Prints one JSON object on stdout; on a problem prints {"error": "..."} and exits 2.
"""
import json
import sys
import time


def fail(msg):
    print(json.dumps({"error": msg}))
    sys.exit(2)


def main():
    if len(sys.argv) != 3:
        fail("usage: gmm_sklearn.py POINTS.csv INIT.json")
    try:
        import numpy as np
        import sklearn
        from sklearn.mixture import GaussianMixture
    except Exception as e:  # noqa: BLE001 - report any import problem to the caller
        fail("scikit-learn is not available in %s: %s" % (sys.executable, e))
    try:
        X = np.loadtxt(sys.argv[1], dtype=np.float64, ndmin=2)
        with open(sys.argv[2]) as f:
            cfg = json.load(f)
    except Exception as e:  # noqa: BLE001
        fail("cannot read the inputs: %s" % e)

    tol, reg, max_iter = float(cfg["tol"]), float(cfg["reg_covar"]), int(cfg["max_iter"])
    repeats = max(1, int(cfg["repeats"]))

    def make(init):
        covs = np.asarray(init["covariances"], dtype=np.float64)
        precs = np.linalg.inv(covs)
        return GaussianMixture(
            n_components=int(init["k"]), covariance_type="full", tol=tol, reg_covar=reg,
            max_iter=max_iter, n_init=1, init_params="random_from_data", random_state=0,
            weights_init=np.asarray(init["weights"], dtype=np.float64),
            means_init=np.asarray(init["means"], dtype=np.float64), precisions_init=precs)

    out = {"sklearn_version": sklearn.__version__, "numpy_version": np.__version__,
           "n": int(X.shape[0]), "dim": int(X.shape[1])}

    # Fit.
    times, gm = [], None
    for _ in range(repeats):
        gm = make(cfg["fit"])
        t0 = time.perf_counter()
        gm.fit(X)
        times.append((time.perf_counter() - t0) * 1e3)
    out["fit"] = {"ms_median": float(np.median(times)), "ms_min": float(np.min(times)),
                  "ms_all": times, "loglik": float(gm.score(X)), "n_iter": int(gm.n_iter_),
                  "converged": bool(gm.converged_)}

    # BIC sweep over the given k values.
    times, bics, logliks, iters = [], [], [], []
    models = [make(init) for init in cfg["sweep"]]
    for r in range(repeats):
        fresh = [make(init) for init in cfg["sweep"]]
        t0 = time.perf_counter()
        for m in fresh:
            m.fit(X)
        times.append((time.perf_counter() - t0) * 1e3)
        models = fresh
    for m in models:
        bics.append(float(m.bic(X)))
        logliks.append(float(m.score(X)))
        iters.append(int(m.n_iter_))
    best = int(np.argmin(bics))
    out["sweep"] = {"ms_median": float(np.median(times)), "ms_min": float(np.min(times)),
                    "ks": [int(i["k"]) for i in cfg["sweep"]], "bic": bics, "loglik": logliks,
                    "n_iter": iters, "best_k": int(cfg["sweep"][best]["k"]),
                    "best_loglik": logliks[best]}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
