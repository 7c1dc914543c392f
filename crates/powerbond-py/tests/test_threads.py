"""The GIL is released while solving: other Python threads run, and two simulations in
two threads finish sooner than one after the other (the machine has two cores)."""

import os
import threading
import time

import pytest

import powerbond as pb
from conftest import ROOT

SHAKER = ROOT / "examples" / "shaker" / "models" / "simplified.toml"


def _compiled():
    # a sine reference keeps the solver busy: about 0.3 s of solving per run
    return pb.load(SHAKER).compile(params={"r_amp": "0.02 m", "f_ref": "5 Hz"})


def _work(c):
    c.simulate(t_end=8.0, dt_out=1e-3, rtol=1e-8)


def _count_while(action):
    """How often another Python thread increments a counter while ``action`` runs, and
    how long it ran (s)."""
    done = threading.Event()
    ticks = [0]

    def count():
        while not done.is_set():
            ticks[0] += 1

    t = threading.Thread(target=count)
    t.start()
    try:
        time.sleep(0.05)
        start, t0 = ticks[0], time.perf_counter()
        action()
        return ticks[0] - start, time.perf_counter() - t0
    finally:
        done.set()
        t.join()


def test_python_runs_while_a_simulation_solves():
    m = _compiled()
    _work(m)
    n_sim, s_sim = _count_while(lambda: [_work(m) for _ in range(3)])
    # the same thread's rate while the main thread sleeps (which releases the GIL)
    n_sleep, s_sleep = _count_while(lambda: time.sleep(s_sim))
    rate_sim, rate_sleep = n_sim / s_sim, n_sleep / s_sleep
    # with the GIL held through each solve the counter would stand still during it
    assert rate_sim > 0.3 * rate_sleep, (rate_sim, rate_sleep)


def test_two_simulations_in_two_threads_overlap():
    cs = [_compiled(), _compiled()]
    spans = [None, None]

    def run(k):
        t0 = time.perf_counter()
        _work(cs[k])
        spans[k] = (t0, time.perf_counter())

    ths = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for th in ths:
        th.start()
    for th in ths:
        th.join()
    (a0, a1), (b0, b1) = spans
    overlap = min(a1, b1) - max(a0, b0)
    # holding the GIL, the second call could only start when the first returned
    assert overlap > 0.5 * min(a1 - a0, b1 - b0), spans


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_two_threads_are_faster_than_serial():
    cs = [_compiled(), _compiled()]
    _work(cs[0])  # warm up
    best = None
    for _ in range(3):
        t0, c0 = time.perf_counter(), time.process_time()
        _work(cs[0])
        _work(cs[1])
        serial, cpu = time.perf_counter() - t0, time.process_time() - c0
        if cpu < 0.7 * serial:
            pytest.skip(
                f"the machine is busy: one run got {cpu / serial:.0%} of a core, so a second "
                "core cannot be measured"
            )
        threads = [threading.Thread(target=_work, args=(c,)) for c in cs]
        t0, c0 = time.perf_counter(), time.process_time()
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        parallel, cpu_par = time.perf_counter() - t0, time.process_time() - c0
        if cpu_par < 1.4 * parallel:
            # the two threads together got less than 1.4 cores: another process holds the
            # second core, so the speed-up cannot be measured (the GIL's release is checked
            # by the two tests above, which do not need a free core)
            pytest.skip(
                f"the machine is busy: the two threads got {cpu_par / parallel:.2f} cores in all"
            )
        ratio = parallel / serial
        best = ratio if best is None else min(best, ratio)
        if best < 0.8:
            break
    assert best < 0.8, f"parallel / serial = {best:.2f}"


def test_one_model_in_two_threads_gives_the_same_result():
    m = pb.load(SHAKER)
    out = [None, None]

    def run(k):
        out[k] = m.simulate(t_end=0.2)

    ths = [threading.Thread(target=run, args=(k,)) for k in range(2)]
    for th in ths:
        th.start()
    for th in ths:
        th.join()
    assert (out[0].values == out[1].values).all()
