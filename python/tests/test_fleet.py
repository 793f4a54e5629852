"""Fleets on Dask: 1000+ jobs on a LocalCluster of 2 workers equal the
serial run row for row, also when a worker is killed mid-run; bad jobs
record their error with their row and the rest completes; the command
line writes the table."""
import csv
import os
import signal
import subprocess
import sys
import time

import pytest

import levsim
import levsim.fleet as fleet
from conftest import REPO

distributed = pytest.importorskip("distributed")
LOGS = REPO / "data" / "logs"


def jobs_1000():
    cycles = ["ECE15", "EUDC", "UDDS", "WMTC_PART1", "HWFET", "ARTEMIS_URBAN",
              "NEDC", "WLTC_CLASS1"]
    jobs = []
    for v in levsim.presets():
        for c in cycles:
            for aux in (0, 100, 200, 300, 400):
                for kr in (0.005, 0.008, 0.011, 0.014, 0.017):
                    jobs.append({"vehicle": v, "cycle": c,
                                 "set": "aux.power_W=%g" % aux,
                                 "set.vehicle.rolling_coef": kr})
    for v in ("twizy", "quadricycle"):  # the shipped trips
        for log in ("twizy_T3_05_25_2021_1.csv", "twizy_T1_06_30_2021_1_rows1-900.csv"):
            jobs.append({"vehicle": v, "log": str(LOGS / log),
                         "mapping": str(LOGS / "twizy.map")})
    jobs.append({"vehicle": "changchun", "log": str(LOGS / "changchun_trip_022.csv"),
                 "mapping": str(LOGS / "changchun.map"), "soc0": 0.9})
    return jobs


@pytest.fixture(scope="module")
def cluster():
    from dask.distributed import Client, LocalCluster
    lc = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None)
    client = Client(lc)
    yield client
    client.close()
    lc.close()


def test_fleet_equals_serial(cluster):
    jobs = jobs_1000()
    assert len(jobs) >= 1000
    ref = fleet.serial(jobs)
    got = fleet.run(jobs, client=cluster, frame=False)
    assert got == ref
    assert sum(r["status"] == "ok" for r in ref) == len(jobs)
    df = fleet.run(jobs[:50], client=cluster)
    assert list(df.columns) == list(fleet.COLUMNS) and len(df) == 50


def test_worker_killed_mid_run(cluster):
    jobs = [{"vehicle": v, "cycle": "TWIZY_RSK_SYNTH", "dt": 0.02,
             "set.aux.power_W": a} for v in levsim.presets() for a in range(0, 400, 2)]
    ref = fleet.serial(jobs)
    workers = list(cluster.scheduler_info()["workers"])
    pid = cluster.run(os.getpid, workers=[workers[0]])[workers[0]]
    f = fleet.submit(jobs, client=cluster, batch=10)
    time.sleep(0.3)
    running = sum(not fu.done() for fu in f.futures)
    # the worker process dies as a crash would; its nanny starts another
    os.kill(pid, signal.SIGKILL)
    got = f.result()
    assert running > 0  # it was killed mid-run
    assert got == ref


def test_bad_jobs_record_their_error(tmp_path):
    jobs = [{"cycle": "ECE15"},
            {"vehicle": "no-such-car", "cycle": "ECE15"},
            {"vehicle": "twizy"},
            {"vehicle": "twizy", "cycle": "ECE15", "set": "vehicle.mass=3"},
            {"vehicle": "twizy", "cycle": "ECE15", "set.aux.power_W": "lots"},
            {"vehicle": "twizy", "log": str(tmp_path / "gone.csv")},
            {"vehicle": "twizy", "cycle": "ECE15", "cylce": "x"},
            {"vehicle": "twizy", "cycle": "ECE15", "soc0": "full"},
            {"cycle": "EUDC", "job": "last"}]
    rows = fleet.serial(jobs)
    st = [r["status"] for r in rows]
    assert st == ["ok", "error", "error", "error", "error", "error", "error",
                  "error", "ok"]
    msg = [r["message"] for r in rows]
    assert msg[1].startswith("row 2:") and "no-such-car" in msg[1]
    assert "row 3: give a cycle or a log" in msg[2]
    assert "did you mean 'mass_kg'" in msg[3]
    assert msg[4].startswith("row 5:") and "aux.power_W" in msg[4]
    assert msg[5].startswith("row 6:") and "gone.csv" in msg[5]
    assert "unknown column 'cylce'" in msg[6]
    assert "soc0" in msg[7]
    assert rows[8]["job"] == "last" and rows[0]["job"] == 1


def test_command_line(tmp_path):
    man = tmp_path / "jobs.csv"
    with open(man, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["job", "vehicle", "cycle", "set.aux.power_W", "soc0"])
        w.writerow(["a", "twizy", "ECE15", "100", ""])
        w.writerow(["b", "changchun", "UDDS", "", "0.9"])
        w.writerow(["c", "nope", "UDDS", "", ""])
    out = tmp_path / "res.csv"
    env = dict(os.environ, PYTHONPATH=str(REPO / "python"))
    p = subprocess.run([sys.executable, "-m", "levsim.fleet", "--manifest", str(man),
                        "--out", str(out), "--workers", "1"],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 2, p.stderr  # one job failed
    assert "row 3" in p.stderr and "3 jobs, 2 ok, 0 depleted, 1 failed" in p.stdout
    rows = list(csv.DictReader(open(out)))
    assert [r["job"] for r in rows] == ["a", "b", "c"]
    want = levsim.run("twizy", "ECE15", set={"aux.power_W": 100}).summary
    assert float(rows[0]["battery_Wh_per_km"]) == float("%.10g" % want["battery_Wh_per_km"])
    # the manifest is never the output
    p = subprocess.run([sys.executable, "-m", "levsim.fleet", "--manifest", str(man),
                        "--out", str(man), "--serial"], capture_output=True, text=True,
                       env=env)
    assert p.returncode == 1 and "would be replaced" in p.stderr
    assert "job,vehicle" in man.read_text()


def test_levsim_fleet_command(tmp_path):
    from conftest import LEVSIM_CLI
    man = tmp_path / "jobs.csv"
    man.write_text("vehicle,cycle,set\ntwizy,ECE15,aux.power_W=150;vehicle.rolling_coef=0.01\n")
    out = tmp_path / "r.csv"
    p = subprocess.run([LEVSIM_CLI, "fleet", "--manifest", str(man), "--out", str(out),
                        "--workers", "2"], capture_output=True, text=True,
                       env=dict(os.environ, LEVSIM_PYTHON=sys.executable))
    assert p.returncode == 0, p.stderr
    row = next(csv.DictReader(open(out)))
    want = levsim.run("twizy", "ECE15", set={"aux.power_W": 150,
                                             "vehicle.rolling_coef": 0.01}).summary
    assert row["status"] == "ok" and float(row["final_soc"]) == float("%.10g" % want["final_soc"])
    p = subprocess.run([LEVSIM_CLI, "fleet", "--manifest", str(man)],
                       capture_output=True, text=True,
                       env=dict(os.environ, LEVSIM_PYTHON=sys.executable))
    assert p.returncode == 1 and "--out are needed" in p.stderr


def test_trip_jobs_carry_their_validation():
    log, mp = str(LOGS / "twizy_T3_05_25_2021_1.csv"), str(LOGS / "twizy.map")
    row = fleet.run_job({"vehicle": "twizy", "log": log, "mapping": mp})
    t = levsim.validate("twizy", [log], mapping=mp, frame=False)
    assert row["status"] == "ok"
    assert row["val_dsoc_error_pct"] == t["dsoc_error_pct"][0]
    assert row["val_soc0_source"] == "log"
    cyc = fleet.run_job({"vehicle": "twizy", "cycle": "ECE15"})
    assert cyc["val_dsoc_error_pct"] is None


def test_manifest_and_job_faults(tmp_path):
    man = tmp_path / "jobs.csv"
    man.write_bytes(b"\xef\xbb\xbfjob,vehicle,cycle\na,twizy,ECE15\nb,twizy,ECE15,aux.power_W=900\n"
                    b"a,twizy,EUDC\n")
    rows = fleet.serial(man)
    assert rows[0]["status"] == "ok" and rows[0]["job"] == "a"      # the BOM is not a name
    assert rows[1]["status"] == "error" and "more fields" in rows[1]["message"]
    assert rows[2]["status"] == "error" and "also another row's" in rows[2]["message"]
    odd = fleet.serial([{"vehicle": "twizy", "cycle": "ECE15", "set.aux.power_W": 10 ** 400},
                        {"vehicle": "twizy", "cycle": "ECE15", 3: "x"},
                        {"vehicle": "twizy", "cycle": "ECE15", "set": "gearbox.eff_ratio=[1.5];gearbox.eff=[0.9]"}])
    assert [r["status"] for r in odd] == ["error", "error", "ok"]
    assert odd[0]["message"].startswith("row 1:")
