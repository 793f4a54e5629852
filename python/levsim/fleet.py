"""Fleets of runs on Dask: thousands of (vehicle, cycle or trip, overrides)
jobs on a laptop's cores or a cluster, gathered into one table.

    import levsim.fleet
    table = levsim.fleet.run(jobs)            # a LocalCluster of the cores
    table = levsim.fleet.run(jobs, client)    # any dask.distributed Client

`jobs` is a list of dicts, a pandas DataFrame or the path of a CSV manifest,
one job per row, with the columns (all optional but one of cycle or log):

    job       the job's key (default: its row number, from 1)
    vehicle   a preset or a vehicle file (default quadricycle)
    cycle     a built-in cycle or a CSV cycle
    log, mapping   a logged trip and its mapping file: the run follows the
              trip's filtered speed and grade (levsim.Cycle.from_log)
    soc0      initial SOC (default 1)
    dt        step of a named cycle, s (default 1)
    set       overrides "section.key=value;section.key=value" (or a dict)
    set.KEY   one override per column, e.g. set.aux.power_W

The result has one row per job, in the jobs' order: job, status ("ok",
"depleted" or "error"), message (the library's, with file, line and key,
or the job's row for a bad job), vehicle and cycle (their names), every
number of `levsim run --json`, and for a job on a log the trip against its
log (`val_` and the columns of `levsim validate --out`: energy and SOC
errors from the log's own initial SOC).
A job that fails records its error and the others go on; a worker lost
mid-run is survived (Dask reruns its tasks) and the table is complete.

From the command line: levsim fleet --manifest jobs.csv --out results.csv
[--scheduler ADDRESS] [--workers N] [--batch N]  (python3 -m levsim.fleet).
"""
import csv
import math
import os
import sys
import tempfile

import levsim

KNOWN = ("job", "vehicle", "cycle", "log", "mapping", "soc0", "dt", "set")
COLUMNS = (("job", "status", "message", "vehicle", "cycle") + levsim.SUMMARY_KEYS +
           tuple("val_" + k for k in levsim.VALIDATION_KEYS))


def _blank(x):
    if x is None or (isinstance(x, float) and math.isnan(x)) or \
            (isinstance(x, str) and x.strip() == ""):
        return True
    try:  # pandas' missing values (pd.NA, NaT) in a DataFrame of jobs
        import pandas as pd
        return x is pd.NA or x is pd.NaT
    except ImportError:
        return False


def _overrides(job, row):
    out = {}
    s = job.get("set")
    if isinstance(s, dict):
        out.update(s)
    elif not _blank(s):
        for part in str(s).split(";"):
            part = part.strip()
            if not part:
                continue
            if "=" not in part:
                raise ValueError("row %d: set: expected section.key=value, got %r"
                                 % (row, part))
            k, v = part.split("=", 1)
            out[k.strip()] = v.strip()
    for k, v in job.items():
        if k.startswith("set.") and not _blank(v):
            out[k[4:]] = v
    return out


def _number(job, key, default, row):
    x = job.get(key)
    if _blank(x):
        return default
    try:
        return float(x)
    except (TypeError, ValueError):
        raise ValueError("row %d: %s: %r is not a number" % (row, key, x))


_VEHICLES = {}  # (vehicle, overrides) -> Vehicle, in this process


def _vehicle(spec, overrides):
    """The job's vehicle, built once per (vehicle, overrides) in a process:
    a fleet runs each variant on many trips, and a run never changes its
    vehicle.  A vehicle file is read again each time (it may change)."""
    key = None
    if spec in levsim._PRESETS:
        try:
            key = (spec, tuple(sorted((k, repr(val)) for k, val in overrides.items())))
        except TypeError:
            key = None
    v = _VEHICLES.get(key) if key is not None else None
    if v is not None:
        return v
    v = levsim.Vehicle(spec)
    for k, val in overrides.items():
        # text as --set KEY=TEXT takes it; a number directly
        if isinstance(val, str):
            v.set_text("%s=%s" % (k, val))
        else:
            v.set(k, val)
    if key is not None:
        if len(_VEHICLES) >= 256:
            _VEHICLES.clear()
        _VEHICLES[key] = v
    return v


def run_job(job, row=1):
    """One job (a dict) -> one result row (a dict with COLUMNS)."""
    key = job.get("job")
    out = {c: None for c in COLUMNS}
    out["job"] = row if _blank(key) else key
    try:
        if None in job:
            raise ValueError("row %d: more fields than the manifest's header has"
                             % row)
        unknown = [k for k in job if not isinstance(k, str) or
                   (k not in KNOWN and not k.startswith("set."))]
        if unknown:
            raise ValueError("row %d: unknown column%s %s (known: %s, set.KEY)"
                             % (row, "s" if len(unknown) > 1 else "",
                                ", ".join(repr(u) for u in unknown), ", ".join(KNOWN)))
        has_cycle, has_log = not _blank(job.get("cycle")), not _blank(job.get("log"))
        if has_cycle == has_log:
            raise ValueError("row %d: give a cycle or a log, %s" % (
                row, "not both" if has_cycle else "neither is given"))
        dt = _number(job, "dt", 1.0, row)
        soc0 = _number(job, "soc0", 1.0, row)
        vehicle = job.get("vehicle")
        v = _vehicle("quadricycle" if _blank(vehicle) else str(vehicle),
                     _overrides(job, row))
        if has_log:
            mapping = job.get("mapping")
            c = levsim.Cycle.from_log(str(job["log"]),
                                      None if _blank(mapping) else str(mapping))
        else:
            c = levsim._named_cycle(str(job["cycle"]), dt)
        r = levsim.run(v, c, soc0=soc0, steps=False)
        out.update(r.summary)
        if has_log:
            # the trip against its log, from the log's own initial SOC
            t = levsim.validate(v, [str(job["log"])], None if _blank(job.get("mapping"))
                                else str(job["mapping"]), threads=1, frame=False)
            if t["status"][0] != "ok":
                raise levsim.InvalidValue(1, t["message"][0])
            for k in levsim.VALIDATION_KEYS:
                x = t[k][0]
                out["val_" + k] = None if isinstance(x, float) and x != x else (
                    float(x) if not isinstance(x, str) else x)
        out["job"] = row if _blank(key) else key
        out["status"] = r.status
        out["message"] = ""
    except levsim.Error as e:
        out["status"] = "error"
        out["message"] = "row %d: %s" % (row, e.message)
    except Exception as e:  # a job's fault is its row's, never the fleet's
        out["status"] = "error"
        text = str(e) or type(e).__name__
        out["message"] = text if text.startswith("row ") else "row %d: %s" % (row, text)
    out.pop("levsim_version", None)
    if out["vehicle"] is None:
        out["vehicle"] = None if _blank(job.get("vehicle")) else str(job.get("vehicle"))
    if out["cycle"] is None:
        src = job.get("cycle") if not _blank(job.get("cycle")) else job.get("log")
        out["cycle"] = None if _blank(src) else str(src)
    return out


def run_batch(batch):
    """[(row, job), ...] -> [result row, ...]: the unit a Dask task runs.
    Each row travels back as a tuple in COLUMNS' order (a dict would carry
    every key's name with every row)."""
    return [tuple(r[c] for c in COLUMNS) for r in
            (run_job(job, row) for row, job in batch)]


def read_manifest(path):
    """A CSV manifest -> a list of job dicts (empty fields left out)."""
    with open(path, newline="", encoding="utf-8-sig") as f:  # a BOM is not a name
        rd = csv.DictReader(f)
        if rd.fieldnames is None:
            raise ValueError("%s: empty manifest (no header row)" % path)
        # fields beyond the header stay under the key None: a row error
        return [{k: v for k, v in r.items() if k is None or not _blank(v)}
                for r in rd]


def _as_jobs(jobs):
    if isinstance(jobs, (str, os.PathLike)):
        return read_manifest(jobs)
    if hasattr(jobs, "to_dict") and hasattr(jobs, "columns"):  # a DataFrame
        return [{k: v for k, v in r.items() if not _blank(v)}
                for r in jobs.to_dict("records")]
    return [dict(j) for j in jobs]


def _duplicates(jobs):
    """Row numbers (1-based) whose job key another row already has."""
    seen, dup = set(), set()
    for i, j in enumerate(jobs, start=1):
        key = str(i) if _blank(j.get("job")) else str(j["job"])
        if key in seen:
            dup.add(i)
        seen.add(key)
    return dup


def _mark_duplicates(jobs, rows):
    for i in _duplicates(jobs):
        r = rows[i - 1]
        r.update({c: None for c in COLUMNS if c not in ("job", "vehicle", "cycle")})
        r["status"] = "error"
        r["message"] = "row %d: job key %r is also another row's" % (i, r["job"])
    return rows


def serial(jobs):
    """The fleet in this process, one job after another (the reference)."""
    jobs = _as_jobs(jobs)
    return _mark_duplicates(jobs, [run_job(j, i + 1) for i, j in enumerate(jobs)])


class Fleet:
    """Jobs submitted to a Dask client; .result() gathers the table."""

    def __init__(self, futures, client, own_cluster, jobs):
        self.futures = futures
        self.client = client
        self._own = own_cluster
        self.jobs = jobs
        self.n = len(jobs)

    def result(self):
        try:
            batches = self.client.gather(self.futures)
            rows = [dict(zip(COLUMNS, row)) for b in batches for row in b]
        finally:
            if self._own is not None:
                self.client.close()
                self._own.close()
        assert len(rows) == self.n
        return _mark_duplicates(self.jobs, rows)


def submit(jobs, client=None, batch=None, workers=2, retries=3):
    """Submits the jobs in batches (default: about 8 per worker, at most 200
    jobs each) and returns a Fleet; without a client, starts a LocalCluster
    of `workers` single-threaded worker processes (closed with .result())."""
    from dask.distributed import Client, LocalCluster
    jobs = _as_jobs(jobs)
    own = None
    if client is None:
        own = LocalCluster(n_workers=workers, threads_per_worker=1,
                           processes=True, dashboard_address=None)
        client = Client(own)
    nw = max(1, len(client.scheduler_info().get("workers", {})) or workers)
    if batch is None:
        batch = max(1, min(200, math.ceil(len(jobs) / (8 * nw))))
    rows = list(enumerate(jobs, start=1))
    batches = [rows[i:i + batch] for i in range(0, len(rows), batch)]
    futures = client.map(run_batch, batches, retries=retries, pure=False)
    return Fleet(futures, client, own, jobs)


def run(jobs, client=None, batch=None, workers=2, retries=3, frame=True):
    """The fleet's table: a pandas DataFrame (frame=True and pandas
    installed) or a list of dicts, one row per job in the jobs' order."""
    rows = submit(jobs, client, batch, workers, retries).result()
    if frame:
        try:
            import pandas as pd
        except ImportError:
            return rows
        return pd.DataFrame(rows, columns=list(COLUMNS))
    return rows


def write_table(rows, path):
    """Writes result rows as CSV, whole or not at all (a temporary file
    beside the target, renamed over it)."""
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".levsim-fleet-", dir=d)
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(COLUMNS)
            for r in rows:
                w.writerow(["" if r.get(c) is None else
                            ("%.10g" % r[c] if isinstance(r[c], float) else r[c])
                            for c in COLUMNS])
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


USAGE = """usage: levsim fleet --manifest JOBS.csv --out RESULTS.csv
                    [--scheduler ADDRESS] [--workers N] [--batch N] [--serial]

Runs every job of the manifest (one per row: job, vehicle, cycle or log and
mapping, soc0, dt, set, set.KEY; docs/python.md) on Dask and writes one row
per job: job, status, message and every key of `levsim run --json`.
  --scheduler ADDRESS  a running Dask scheduler (tcp://host:8786); default:
                       a local cluster of --workers processes (default 2)
  --batch N            jobs per task (default about 8 tasks per worker)
  --serial             run in this process, without Dask
Exit status: 0 all jobs ran, 2 some job failed (its row says why), 1 usage.
"""


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    opts = {"--manifest": None, "--out": None, "--scheduler": None,
            "--workers": "2", "--batch": None}
    serial_run = False
    i = 0
    while i < len(argv):
        a = argv[i]
        if a in ("-h", "--help"):
            sys.stdout.write(USAGE)
            return 0
        if a == "--serial":
            serial_run = True
            i += 1
            continue
        if "=" in a and a.split("=", 1)[0] in opts:
            a, val = a.split("=", 1)
            opts[a] = val
            i += 1
            continue
        if a in opts and i + 1 < len(argv):
            opts[a] = argv[i + 1]
            i += 2
            continue
        sys.stderr.write("levsim fleet: unknown option or missing value %r "
                         "(see levsim fleet --help)\n" % a)
        return 1
    if not opts["--manifest"] or not opts["--out"]:
        sys.stderr.write("levsim fleet: --manifest and --out are needed "
                         "(see levsim fleet --help)\n")
        return 1
    try:
        workers = int(opts["--workers"])
        batch = None if opts["--batch"] is None else int(opts["--batch"])
        if workers < 1 or (batch is not None and batch < 1):
            raise ValueError
    except ValueError:
        sys.stderr.write("levsim fleet: --workers and --batch take a whole "
                         "number >= 1\n")
        return 1
    if os.path.abspath(opts["--out"]) == os.path.abspath(opts["--manifest"]):
        sys.stderr.write("levsim fleet: --out is the manifest: it would be "
                         "replaced\n")
        return 1
    try:
        jobs = read_manifest(opts["--manifest"])
    except (OSError, ValueError, UnicodeDecodeError) as e:
        sys.stderr.write("levsim fleet: %s\n" % e)
        return 2
    if serial_run:
        rows = serial(jobs)
    else:
        client = None
        if opts["--scheduler"]:
            from dask.distributed import Client
            client = Client(opts["--scheduler"])
        try:
            rows = run(jobs, client=client, batch=batch, workers=workers, frame=False)
        finally:
            if client is not None:
                client.close()
    write_table(rows, opts["--out"])
    failed = [r for r in rows if r["status"] == "error"]
    for r in failed[:20]:
        sys.stderr.write("levsim fleet: %s\n" % r["message"])
    if len(failed) > 20:
        sys.stderr.write("levsim fleet: ... and %d more failed jobs\n"
                         % (len(failed) - 20))
    sys.stdout.write("levsim fleet: %d jobs, %d ok, %d depleted, %d failed; "
                     "wrote %s\n" % (len(rows),
                                     sum(r["status"] == "ok" for r in rows),
                                     sum(r["status"] == "depleted" for r in rows),
                                     len(failed), opts["--out"]))
    return 2 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
