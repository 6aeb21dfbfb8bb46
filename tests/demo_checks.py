"""Checks shared by the tests that run the whole demo (tests/demo_runs.sh): each prints
"ok:" or "FAIL:" and a line saying what, and finish() the ctest verdict.

  checks = DemoChecks(work)
  reference = checks.report("reference")
"""
import json
import os
import re
import sys


class DemoChecks:
    def __init__(self, work):
        self.work = work
        self.ok = True

    def check(self, condition, what):
        print(("ok:   " if condition else "FAIL: ") + what)
        self.ok = self.ok and bool(condition)
        return condition

    def text(self, name):
        """A file of the work folder, e.g. "crashed.log"."""
        return open(f"{self.work}/{name}").read()

    def report(self, run):
        """The run's report.json; a run without one ends the test."""
        path = f"{self.work}/{run}/report.json"
        if not self.check(os.path.exists(path), f"{run} run wrote its report (log: {self.work}/{run}.log)"):
            self.finish()
        return json.load(open(path))

    def lines(self, run, robot, name):
        """The lines of trajectories/<robot>_<name>.tum."""
        return open(f"{self.work}/{run}/trajectories/{robot}_{name}.tum").read().splitlines()

    def same_maps(self, run, reference, levels, indent=""):
        for level in levels:
            a = open(f"{self.work}/{reference}/map_level_{level}.pgm", "rb").read()
            b = open(f"{self.work}/{run}/map_level_{level}.pgm", "rb").read()
            self.check(a == b, f"{indent}merged map level {level} equals the run without crashes cell for cell")

    def kills(self, run, node, times):
        """The kill log printed; the node killed `times` times and back as often."""
        kills = self.text(f"{run}_kills.log")
        print("      " + kills.strip().replace("\n", "\n      "))
        return self.check(kills.count(f"killed {node}") == times and kills.count("is back") == times,
                          f"{node} was killed {times} times and came back as often")

    def resumes(self, run, pattern, times, what):
        found = re.findall(pattern, self.text(f"{run}.log"))
        print("      " + "\n      ".join(found))
        return self.check(len(found) == times, what)

    def moved_aside(self, run, robot, checkpoint, queue, queue_what):
        """The run found `checkpoint` (a path in the work folder) unusable: named in an error,
        moved to .old, and the link queue folder `queue` to .old beside it."""
        name = re.escape(os.path.basename(checkpoint))
        self.check(re.search(rf"{robot}: checkpoint unusable: \S+{name}: ", self.text(f"{run}.log")) is not None,
                   f"a {robot} checkpoint that is not one: an error naming it")
        self.check(os.path.exists(f"{self.work}/{checkpoint}.old") and
                   os.path.exists(f"{self.work}/{queue}.old/next_seq"),
                   f"  and it is moved aside, with {queue_what}")

    def finish(self):
        print("1 passed, 0 failed" if self.ok else "0 passed, 1 failed")
        sys.exit(0 if self.ok else 1)
