"""The Python layer's cost and a fleet's throughput.

    python3 python/bench.py [overhead|fleet|all]

overhead: WMTC part 1 (600 steps) run by lev_run and lev_summary_values
through cffi with a model and cycle prepared once (the C library's own
time) against levsim.run with a Vehicle and a Cycle prepared once, and
against levsim.run by names; best of 15 interleaved batches.
fleet: 1000 jobs (and 8000 and 4000 with more vehicle variants) serially in
this process, then on a LocalCluster of 1 and 2 workers: jobs/s, simulated
steps/s and the ratio of 2 workers over 1.
"""
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import levsim  # noqa: E402
from levsim import ABI, ffi, lib  # noqa: E402


def best(fn, n, batches=7):
    out = []
    for _ in range(batches):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t) / n)
    return min(out)


def interleaved(fns, n, batches):
    best_t = [float("inf")] * len(fns)
    for _ in range(batches):
        for k, fn in enumerate(fns):
            t = time.perf_counter()
            for _ in range(n):
                fn()
            best_t[k] = min(best_t[k], (time.perf_counter() - t) / n)
    return best_t


def overhead():
    v = levsim.Vehicle("twizy")
    c = levsim.Cycle("WMTC_PART1")
    model = v._model()
    o = ffi.new("lev_run_options *")
    lib.lev_run_options_default(o)
    steps = ffi.new("char[]", ABI.step * len(c))
    sumbuf = ffi.new("char[]", ABI.summary)
    err = ffi.new("lev_error *")

    def c_only():
        lib.lev_run(ffi.cast("lev_model *", model), c._c, o,
                    ffi.cast("lev_step *", steps), ffi.cast("lev_summary *", sumbuf), err)

    def c_fresh():
        buf = ffi.new("char[]", ABI.step * len(c))  # calloc, as np.zeros
        lib.lev_run(ffi.cast("lev_model *", model), c._c, o,
                    ffi.cast("lev_step *", buf), ffi.cast("lev_summary *", sumbuf), err)

    def c_nosteps():
        lib.lev_run(ffi.cast("lev_model *", model), c._c, o, ffi.NULL,
                    ffi.cast("lev_summary *", sumbuf), err)

    # what levsim.run asks of the library: the run, then the summary's
    # values (the numbers of levsim run --json) into a caller's array
    nsum = levsim._NSUM
    vals = ffi.new("double[]", nsum)

    def c_values(buf):
        lib.lev_run(ffi.cast("lev_model *", model), c._c, o,
                    ffi.cast("lev_step *", buf) if buf is not None else ffi.NULL,
                    ffi.cast("lev_summary *", sumbuf), err)
        lib.lev_summary_values(ffi.cast("lev_summary *", sumbuf), v._v, c._c, o,
                               vals, nsum)

    def c_ready_values():
        c_values(steps)

    def c_fresh_values():
        c_values(ffi.new("char[]", ABI.step * len(c)))

    def c_nosteps_values():
        c_values(None)

    n = 300
    # the batches of every variant interleaved, so that a machine whose
    # speed drifts moves them all alike
    t_c, t_cf, t_cn, t_crv, t_cfv, t_cnv, t_obj, t_obj_nosteps, t_names = interleaved(
        [c_only, c_fresh, c_nosteps, c_ready_values, c_fresh_values, c_nosteps_values,
         lambda: levsim.run(v, c), lambda: levsim.run(v, c, steps=False),
         lambda: levsim.run("twizy", "WMTC_PART1")], n, batches=15)
    print("WMTC part 1, 600 steps (twizy): best of 15 interleaved batches of %d runs" % n)
    print("  lev_run through cffi (model, cycle, buffers ready)  %8.1f us" % (1e6 * t_c))
    print("  lev_run through cffi, a new step buffer per run    %8.1f us" % (1e6 * t_cf))
    print("  lev_run through cffi, no steps                     %8.1f us" % (1e6 * t_cn))
    print("  the same + lev_summary_values, buffers ready       %8.1f us" % (1e6 * t_crv))
    print("  the same + lev_summary_values, a new step buffer   %8.1f us" % (1e6 * t_cfv))
    print("  the same + lev_summary_values, no steps            %8.1f us" % (1e6 * t_cnv))
    print("  levsim.run(Vehicle, Cycle)                         %8.1f us  (+%.1f %% on the C calls it makes"
          " with a new zeroed step buffer, +%.1f %% on a buffer ready)"
          % (1e6 * t_obj, 100 * (t_obj / t_cfv - 1), 100 * (t_obj / t_crv - 1)))
    print("  levsim.run(Vehicle, Cycle, steps=False)            %8.1f us  (+%.1f %% on the C calls it makes)"
          % (1e6 * t_obj_nosteps, 100 * (t_obj_nosteps / t_cnv - 1)))
    print("  levsim.run('twizy', 'WMTC_PART1')                  %8.1f us  (+%.1f %% on the C calls it makes)"
          % (1e6 * t_names, 100 * (t_names / t_cfv - 1)))


def fleet(dt=1.0, mult=1):
    import levsim.fleet as F
    from dask.distributed import Client, LocalCluster
    cycles = ["ECE15", "EUDC", "UDDS", "WMTC_PART1", "HWFET", "ARTEMIS_URBAN",
              "NEDC", "WLTC_CLASS1"]
    # mult > 1: as many more variants (the aux power 1 W apart), each a
    # vehicle of its own
    jobs = [{"vehicle": v, "cycle": c, "dt": dt, "set.aux.power_W": a + m,
             "set.vehicle.rolling_coef": k}
            for m in range(mult) for v in levsim.presets() for c in cycles
            for a in (0, 100, 200, 300, 400) for k in (0.005, 0.008, 0.011, 0.014, 0.017)]
    t = time.perf_counter()
    ref = F.serial(jobs)
    t_serial = time.perf_counter() - t
    steps = sum(r["steps"] for r in ref)
    print("%d jobs at a %g s step, %d simulated steps" % (len(jobs), dt, steps))
    print("  serial, this process      %7.2f s  %8.0f jobs/s  %6.2f M steps/s"
          % (t_serial, len(jobs) / t_serial, steps / t_serial / 1e6))
    t_w = {}
    for nw in (1, 2):
        lc = LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                          dashboard_address=None)
        cl = Client(lc)
        F.run(jobs[:20], client=cl, frame=False)  # warm the workers
        ts = []
        for _ in range(3):
            t = time.perf_counter()
            got = F.run(jobs, client=cl, frame=False)
            ts.append(time.perf_counter() - t)
        assert got == ref
        tb = min(ts)
        t_w[nw] = tb
        print("  Dask, %d worker%s          %7.2f s  %8.0f jobs/s  %6.2f M steps/s"
              % (nw, " " if nw == 1 else "s", tb, len(jobs) / tb, steps / tb / 1e6))
        cl.close()
        lc.close()
    print("  2 workers over 1: %.2fx" % (t_w[1] / t_w[2]))


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    if what in ("overhead", "all"):
        overhead()
    if what in ("fleet", "all"):
        fleet(1.0)
        fleet(0.1)
        fleet(1.0, mult=8)
        fleet(0.1, mult=4)
