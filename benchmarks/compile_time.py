"""Trace and compile time of the quadrature's value, gradient and Hessian programs (float64).

For `f = lambda x: effective_specularity(x[0], x[1], **kw)` and each `kw` of CASES, the
programs `jit(vmap(f))`, `jit(vmap(grad(f)))` and `jit(vmap(hessian(f)))` on 64 points are
traced (`.lower`) and compiled (`.compile`), each in a fresh process (no cache of JAX's or
XLA's is shared), `--repeats` times; the medians are printed with the HLO text's size and the
machine's load (1-minute average) beside them: compile times on a shared CPU vary with it;
the CPU time of the process (`time.process_time`) much less.
What a user waits for on a first call of a derivative; the run time after it is not measured
here (benchmarks/method_speed.py). The program's size (jaxpr equations, nested ones included,
and the HLO text's length) does not depend on the load: the evidence where timings are noisy.
No persistent compilation cache is read (`JAX_COMPILATION_CACHE_DIR` is dropped from the
children's environment).

Usage: python benchmarks/compile_time.py [--repeats 3] [--cases wu,wu_full,rigid]
[--orders value,grad,hessian]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

CASES = {
    "wu": dict(method="quadrature", law="wu"),
    "wu_full": dict(method="quadrature", law="wu", kinematics="full"),
    "rigid": dict(method="quadrature"),
}
ORDERS = ("value", "grad", "hessian")


def _equations(jaxpr) -> int:
    """Equations of a jaxpr, those of the jaxprs nested in its equations included."""
    from jax.extend.core import ClosedJaxpr, Jaxpr

    n = 0
    for eqn in jaxpr.eqns:
        n += 1
        for param in eqn.params.values():
            for p in param if isinstance(param, (tuple, list)) else (param,):
                if isinstance(p, ClosedJaxpr):
                    n += _equations(p.jaxpr)
                elif isinstance(p, Jaxpr):
                    n += _equations(p)
    return n


def child(case: str, order: str) -> None:
    """Trace and compile one program; print its times as JSON."""
    import jax

    jax.config.update("jax_enable_x64", True)
    import numpy as np

    import jaxbc

    kw = CASES[case]
    f = lambda x: jaxbc.effective_specularity(x[0], x[1], **kw)  # noqa: E731
    g = {"value": f, "grad": jax.grad(f), "hessian": jax.hessian(f)}[order]
    x = np.stack([np.linspace(0.0, 10.0, 64), np.linspace(0.01, 3.0, 64)], -1)
    load = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    lowered = jax.jit(jax.vmap(g)).lower(x)
    t1, c1 = time.perf_counter(), time.process_time()
    compiled = lowered.compile()
    t2, c2 = time.perf_counter(), time.process_time()
    jax.block_until_ready(compiled(x))
    eqns = _equations(jax.make_jaxpr(jax.vmap(g))(x).jaxpr)
    out = dict(trace=t1 - t0, trace_cpu=c1 - c0, compile=t2 - t1, compile_cpu=c2 - c1)
    out.update(hlo=len(lowered.as_text()), eqns=eqns, load=load)
    print(json.dumps(out))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--cases", default=",".join(CASES))
    p.add_argument("--orders", default=",".join(ORDERS))
    p.add_argument("--child", nargs=2, metavar=("CASE", "ORDER"), help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.child:
        child(*a.child)
        return
    print(f"load before: {os.getloadavg()[0]:.1f} ({os.cpu_count()} CPUs)", flush=True)
    head = f"{'case':8s} {'program':8s} {'trace s':>8s} {'(CPU s)':>8s} {'compile s':>10s}"
    head += f" {'(CPU s)':>8s}"
    head += f" {'HLO MB':>7s}"
    print(head + f" {'eqns':>6s} {'load':>5s}")
    env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
    for case in a.cases.split(","):
        for order in a.orders.split(","):
            runs = []
            for _ in range(a.repeats):
                out = subprocess.run(
                    [sys.executable, __file__, "--child", case, order],
                    check=True,
                    capture_output=True,
                    text=True,
                    env=env,
                )
                runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
            med = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
            print(
                f"{case:8s} {order:8s} {med['trace']:8.2f} {med['trace_cpu']:8.2f}"
                f" {med['compile']:10.2f}"
                f" {med['compile_cpu']:8.2f}"
                f" {med['hlo'] / 1e6:7.2f} {med['eqns']:6.0f} {med['load']:5.1f}",
                flush=True,
            )
    print(f"load after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
