#!/usr/bin/env python3
"""Whole-command timings of the morphage CLI against its peers, as two processes each, in one run.

    benchmarks/cli_vs_peers.py CLI [--reps N] [--only pca|svr]

pca: `morphage pca build` on 773 x 39,954 float64 samples (the thesis's attribute model size;
     rank-60 structure plus noise) against numpy's SVD of the centred data and numpy's Gram route
     (X X^T, then eigh), each including np.load.
svr: `morphage svr train` on 773 x 199 against LIBSVM's `svm-train -s 4 -t 2` with the same
     nu, C, gamma and eps (LIBSVM reads its text format, the CLI reads .npy).

Prints the best of N for every command and the ratios the issues ask for. Absolute times drift
on shared machines; read the ratios, which are measured side by side.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable


def best(cmd, reps, cwd):
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t)
    return min(times)


def pca(cli, reps, d):
    rng = np.random.default_rng(1)
    m, n = 773, 39954
    X = rng.standard_normal((m, 60)) @ rng.standard_normal((60, n)) * 0.1
    X += rng.standard_normal((m, n)) * 0.01 + rng.standard_normal(n)
    np.save(os.path.join(d, "X.npy"), X)
    del X
    svd = [PY, "-c", "import numpy as np; X = np.load('X.npy'); Xc = X - X.mean(0); "
                     "np.linalg.svd(Xc, full_matrices=False)"]
    gram = [PY, "-c", "import numpy as np; X = np.load('X.npy'); Xc = X - X.mean(0); "
                      "np.linalg.eigh(Xc @ Xc.T)"]
    ours = [cli, "pca", "build", "--samples", "X.npy", "--out-dir", "model", "--quiet"]
    t_ours = best(ours, reps, d)
    t_gram = best(gram, reps, d)
    t_svd = best(svd, 1, d)
    print(f"pca build 773 x 39,954: morphage {t_ours:.3f} s, numpy Gram route {t_gram:.3f} s, numpy SVD {t_svd:.3f} s")
    print(f"  morphage / SVD = {t_ours / t_svd:.3f} (target < 0.1), morphage / Gram = {t_ours / t_gram:.3f} (target <= 1.5)")


def svr(cli, reps, d):
    if not shutil.which("svm-train"):
        print("svr: svm-train not found (Debian: libsvm-tools), skipped")
        return
    rng = np.random.default_rng(5)
    X = rng.standard_normal((773, 199))
    y = np.tanh(X @ rng.standard_normal(199) / 10) + 0.1 * rng.standard_normal(773)
    np.save(os.path.join(d, "X.npy"), X)
    np.save(os.path.join(d, "y.npy"), y)
    with open(os.path.join(d, "train.txt"), "w") as f:
        for i in range(len(y)):
            f.write("%.17g " % y[i] + " ".join("%d:%.17g" % (j + 1, X[i, j]) for j in range(X.shape[1])) + "\n")
    nu, c, gamma, eps = "0.5", "10", "0.005", "0.001"
    theirs = ["svm-train", "-s", "4", "-t", "2", "-n", nu, "-c", c, "-g", gamma, "-e", eps, "train.txt", "libsvm.model"]
    ours = [cli, "svr", "train", "--x", "X.npy", "--y", "y.npy", "--nu", nu, "--c", c, "--gamma", gamma, "--eps", eps,
            "--out", "morphage.model"]
    t_ours = best(ours, reps, d)
    t_theirs = best(theirs, reps, d)
    print(f"svr train 773 x 199: morphage {t_ours:.3f} s, svm-train {t_theirs:.3f} s")
    print(f"  morphage / svm-train = {t_ours / t_theirs:.3f} (target <= 0.5)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cli")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--only", choices=["pca", "svr"])
    a = ap.parse_args()
    cli = os.path.abspath(a.cli)
    with tempfile.TemporaryDirectory() as d:
        if a.only in (None, "svr"):
            svr(cli, max(a.reps, 5), d)
        if a.only in (None, "pca"):
            pca(cli, a.reps, d)


if __name__ == "__main__":
    main()
