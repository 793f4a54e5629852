"""A seeded property test of the command line (tests/cli/props.sh): random
option vectors for run, range, cycle stats, log, filter, validate, vehicle
and plot, with outputs of every kind (new, existing, a symlink, /dev/null,
a directory, one of the command's inputs, the same path twice) and extreme
--set values.  After every run it checks the rules of the output module:

- the exit status is one of 0..4 (never a signal, never a crash);
- no input changed, and a file that is not the target is never touched (a
  symlink stays a symlink and its other files keep their bytes, /dev/null
  stays a device);
- no temporary (.NAME.XXXXXX) is left;
- an existing target either keeps its bytes or, when the command succeeded
  (or ran until the battery was empty, exit 3), holds a whole new output; a
  failed command leaves no new file;
- after exit 0 every JSON output parses and every CSV has a header and rows.

usage: python3 cli_props.py LEVSIM SOURCE_DIR WORK_DIR [RUNS [SEED]]
"""
import hashlib
import json
import os
import random
import re
import shutil
import stat
import subprocess
import sys

LEVSIM, SRC, WORK = sys.argv[1], sys.argv[2], sys.argv[3]
RUNS = int(sys.argv[4]) if len(sys.argv) > 4 else 300
SEED = int(sys.argv[5]) if len(sys.argv) > 5 else 1
rng = random.Random(SEED)

LOGS = os.path.join(SRC, "data", "logs")
TWIZY_MAP = os.path.join(LOGS, "twizy.map")
TWIZY_LOG = os.path.join(LOGS, "twizy_T3_05_25_2021_1.csv")
CH_LOG = os.path.join(LOGS, "changchun_trip_022.csv")
CH_MAP = os.path.join(LOGS, "changchun.map")

SETS = ["vehicle.mass_kg=%s", "aux.power_W=%s", "vehicle.rolling_coef=%s",
        "battery.capacity_Ah=%s", "vehicle.drag_coef=%s", "motor.peak_power_W=%s",
        "battery.soc_min=%s", "vehicle.rolling_radius_m=%s", "inverter.eff=%s",
        "vehicle.mass=%s", "thermal.enabled=%s"]
VALUES = ["1", "0", "-1", "1e308", "5e-324", "nan", "inf", "0.5", "900", "1e-9",
          "abc", "", "2", "0x10", "1e3"]
CYCLES = ["ECE15", "EUDC", "WMTC_PART1", "nope", "udds"]


def digest(path):
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    if stat.S_ISLNK(st.st_mode):
        return ("link", os.readlink(path))
    if stat.S_ISDIR(st.st_mode):
        return ("dir",)
    if stat.S_ISCHR(st.st_mode):
        return ("chr", st.st_rdev)
    with open(path, "rb") as f:
        return ("file", hashlib.sha256(f.read()).hexdigest())


def setup(d):
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    shutil.copy(TWIZY_LOG, os.path.join(d, "in.csv"))
    with open(os.path.join(d, "cyc.csv"), "w") as f:
        f.write("time_s,speed_kmh\n")
        for i in range(60):
            f.write("%d,%g\n" % (i, 30.0 * abs(((i % 20) - 10) / 10.0)))
    with open(os.path.join(d, "old.csv"), "w") as f:
        f.write("precious,contents\n1,2\n")
    with open(os.path.join(d, "real.txt"), "w") as f:
        f.write("the file a symlink points to\n")
    os.symlink("real.txt", os.path.join(d, "link.csv"))
    os.makedirs(os.path.join(d, "adir"))


def target(d, inputs):
    kind = rng.choice(["new", "new", "old", "link", "null", "dir", "input", "nodir"])
    return kind, {"new": os.path.join(d, "new%d.out" % rng.randrange(1000)),
                  "old": os.path.join(d, "old.csv"),
                  "link": os.path.join(d, "link.csv"),
                  "null": "/dev/null",
                  "dir": os.path.join(d, "adir"),
                  "input": rng.choice(inputs) if inputs else os.path.join(d, "old.csv"),
                  "nodir": os.path.join(d, "missing", "x.csv")}[kind]


def random_sets(n):
    out = []
    for _ in range(n):
        out += ["--set", rng.choice(SETS) % rng.choice(VALUES)]
    return out


def command(d):
    """(argv, outputs: [(option, path, kind)], inputs)"""
    cmd = rng.choice(["run", "run", "range", "cycle", "log", "filter", "validate",
                      "vehicle", "plot", "estimate", "eco"])
    cyc = rng.choice(CYCLES + [os.path.join(d, "cyc.csv")])
    inputs = [os.path.join(d, "cyc.csv"), os.path.join(d, "in.csv")]
    outs = []
    argv = [LEVSIM]
    if cmd == "run":
        argv += ["run", "--quiet", "--cycle", cyc] + random_sets(rng.randrange(3))
        for opt in ("--out", "--json"):
            if rng.random() < 0.7:
                k, p = target(d, inputs)
                outs.append((opt, p, k))
                argv += [opt, p]
        if rng.random() < 0.2:
            argv += ["--soc0", rng.choice(["0.05", "2", "nan", "0.5"])]
    elif cmd == "range":
        argv += ["range", "--quiet", "--cycle", rng.choice(["ECE15", "EUDC"]),
                 "--max-cycles", rng.choice(["3", "0", "abc", "50"])] + random_sets(rng.randrange(2))
        for opt in ("--json", "--table"):
            if rng.random() < 0.6:
                k, p = target(d, inputs)
                outs.append((opt, p, k))
                argv += [opt, p]
    elif cmd == "cycle":
        argv += ["cycle", "stats", cyc]
        if rng.random() < 0.7:
            k, p = target(d, inputs)
            outs.append(("--json", p, k))
            argv += ["--json", p]
    elif cmd == "log":
        argv += ["log", "--log", os.path.join(d, "in.csv"), "--mapping", TWIZY_MAP]
        if rng.random() < 0.8:
            k, p = target(d, inputs)
            outs.append(("--out", p, k))
            argv += ["--out", p]
    elif cmd == "filter":
        argv += ["filter", "--cycle", os.path.join(d, "cyc.csv"),
                 "--filter", rng.choice(["ma:5", "sg:7:3", "hampel:7:3", "sg:4:9", "x"])]
        if rng.random() < 0.8:
            k, p = target(d, inputs)
            outs.append(("--out", p, k))
            argv += ["--out", p]
    elif cmd == "validate":
        argv += ["validate", "--vehicle", "twizy", "--mapping", TWIZY_MAP,
                 os.path.join(d, "in.csv")] + random_sets(rng.randrange(2))
        if rng.random() < 0.8:
            k, p = target(d, inputs)
            outs.append(("--out", p, k))
            argv += ["--out", p]
    elif cmd == "estimate":
        argv += ["estimate", "--quiet", "--vehicle", "twizy", "--mapping", TWIZY_MAP,
                 os.path.join(d, "in.csv"), "--window-s", rng.choice(["60", "120", "0", "x"])]
        for opt in ("--out", "--points", "--json"):
            if rng.random() < 0.5:
                k, p = target(d, inputs)
                outs.append((opt, p, k))
                argv += [opt, p]
    elif cmd == "eco":
        argv += ["eco", "--quiet", "--cycle", cyc, "--time-budget",
                 rng.choice(["1", "1.05", "0.5", "nan", "3"])] + random_sets(rng.randrange(2))
        for opt in ("--out", "--json"):
            if rng.random() < 0.6:
                k, p = target(d, inputs)
                outs.append((opt, p, k))
                argv += [opt, p]
    elif cmd == "vehicle":
        argv += ["vehicle"] + random_sets(rng.randrange(3))
    else:
        argv += ["plot", rng.choice(["speed", "soc", "power"]), "--cycle",
                 rng.choice(["ECE15", "EUDC"])]
        k, p = target(d, inputs)
        if k == "new":
            p += rng.choice([".png", ".svg", ".csv"])
        outs.append(("--out", p, k))
        argv += ["--out", p]
    if outs and rng.random() < 0.1:  # the same output twice
        o, p, k = outs[0]
        argv += [o if o != "--out" else "--json", p]
        outs.append(("dup", p, k))
    return argv, outs, inputs


TMP_RE = re.compile(r"^\..+\.[A-Za-z0-9]{6}$")


def main():
    d = os.path.join(WORK, "props")
    failures = []
    counts = {}
    for run in range(RUNS):
        setup(d)
        argv, outs, _ = command(d)
        # the files this command reads: its arguments that are not outputs
        out_paths = {o[1] for o in outs}
        inputs = [a for a in argv[1:] if a.startswith(d) and a not in out_paths]
        watched = [os.path.join(d, n) for n in os.listdir(d)] + ["/dev/null"]
        before = {p: digest(p) for p in watched}
        p = subprocess.run(argv, capture_output=True, timeout=120,
                           env=dict(os.environ, LC_ALL="C"))
        st = p.returncode
        counts[st] = counts.get(st, 0) + 1
        problems = []
        if st < 0 or st > 4:
            problems.append("exit status %d" % st)
        targets = {os.path.realpath(o[1]) for o in outs}
        for path in watched:
            now = digest(path)
            if path == "/dev/null":
                if now is None or now[0] != "chr":
                    problems.append("/dev/null is no longer a device")
                continue
            rp = os.path.realpath(path)
            is_target = rp in targets or path in {o[1] for o in outs}
            if path in inputs and now != before[path]:
                problems.append("input %s changed" % os.path.basename(path))
            elif before[path] and before[path][0] == "link" and now != before[path]:
                problems.append("the symlink %s was replaced" % os.path.basename(path))
            elif not is_target and now != before[path]:
                problems.append("%s, not a target, changed" % os.path.basename(path))
            elif is_target and st not in (0, 3) and now != before[path] and path not in inputs:
                problems.append("failed command (%d) changed its target %s"
                                % (st, os.path.basename(path)))
        for name in os.listdir(d):
            if TMP_RE.match(name):
                problems.append("temporary %s left" % name)
            full = os.path.join(d, name)
            if full not in before and st not in (0, 3) and not os.path.isdir(full):
                problems.append("failed command (%d) left a new file %s" % (st, name))
        if st == 0:
            for opt, path, kind in outs:
                if kind in ("null", "dir", "nodir", "input") or opt == "dup":
                    continue
                # an option given again later: the last one is the output
                at = max(i for i, a in enumerate(argv) if a == opt)
                if argv[at + 1] != path:
                    continue
                real = os.path.realpath(path)
                if not os.path.isfile(real):
                    problems.append("exit 0 but no output %s" % path)
                    continue
                data = open(real, "rb").read()
                if opt == "--json":
                    try:
                        json.loads(data.decode("utf-8"))
                    except ValueError as e:
                        problems.append("%s does not parse: %s" % (path, e))
                elif real.endswith((".csv", ".out")) and opt != "--json":
                    lines = data.decode("utf-8", "replace").splitlines()
                    if len(lines) < 2 and not real.endswith(".out"):
                        problems.append("%s has no rows" % path)
        if problems:
            failures.append((run, " ".join(argv), st, problems,
                             p.stderr.decode("utf-8", "replace")[-300:]))
    print("cli_props: %d runs (seed %d), exit statuses %s" % (
        RUNS, SEED, ", ".join("%d: %d" % kv for kv in sorted(counts.items()))))
    for run, cmd, st, problems, err in failures[:15]:
        print("FAIL run %d (exit %d): %s\n  %s\n  stderr: %s" % (run, st, cmd,
                                                               "; ".join(problems), err))
    print("cli_props: %d passed, %d failed" % (RUNS - len(failures), len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
