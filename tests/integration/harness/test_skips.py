#!/usr/bin/env python3
"""A test that cannot run on this machine skips, and BC_REQUIRE_ALL_TESTS=1 (.ci/run) turns that skip
into a failure. Checked on a machine that refuses: the tests run inside a user namespace whose
limits allow no further user or network namespace (user.max_user_namespaces and
user.max_net_namespaces = 0 there) and which cannot mount; the rest of the machine is untouched.
For each test that needs namespaces or a mount: without the variable it must skip (GoogleTest
"[  SKIPPED ]" and exit 0, or exit 77 for a script), with it it must fail. The browser tests'
stand-in for a missing node must do the same. Python standard library only."""
import argparse
import os
import subprocess
import sys

REFUSE = ("echo 0 > /proc/sys/user/max_user_namespaces && echo 0 > /proc/sys/user/max_net_namespaces && "
          "exec \"$@\"")
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what, flush=True)
    if not cond:
        failures.append(what)


def on_refusing_machine(argv, require_all):
    env = dict(os.environ)
    env.pop("BC_REQUIRE_ALL_TESTS", None)
    if require_all:
        env["BC_REQUIRE_ALL_TESTS"] = "1"
    return subprocess.run(["unshare", "--user", "--map-root-user", "sh", "-c", REFUSE, "sh"] + argv,
                          env=env, capture_output=True, text=True, timeout=300)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--gtest", action="append", default=[], help="binary:filter of a GoogleTest that needs namespaces")
    ap.add_argument("--script", action="append", default=[], help="command line of a script test (exit 77 = skip)")
    ap.add_argument("--missing-prerequisite", required=True, help="tests/support/missing_prerequisite.sh")
    args = ap.parse_args()

    probe = subprocess.run(["unshare", "--user", "--map-root-user", "sh", "-c", REFUSE + " true", "sh"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        reason = f"cannot make the refusing user namespace here: {probe.stderr.strip()}"
        if os.environ.get("BC_REQUIRE_ALL_TESTS") == "1":
            print(f"FAIL: {reason}, and BC_REQUIRE_ALL_TESTS=1 forbids skipping")
            return 1
        print(f"skipped: {reason}")
        return 77

    for spec in args.gtest:
        binary, gtest_filter = spec.rsplit(":", 1)
        name = f"{os.path.basename(binary)} {gtest_filter}"
        argv = [binary, f"--gtest_filter={gtest_filter}"]
        skipped = on_refusing_machine(argv, require_all=False)
        check(skipped.returncode == 0 and "[  SKIPPED ]" in skipped.stdout and "[  FAILED  ]" not in skipped.stdout,
              f"{name}: skips where namespaces are refused (exit {skipped.returncode})")
        failed = on_refusing_machine(argv, require_all=True)
        check(failed.returncode != 0 and "BC_REQUIRE_ALL_TESTS=1 forbids skipping" in failed.stdout,
              f"{name}: fails there under BC_REQUIRE_ALL_TESTS=1 (exit {failed.returncode})")
    for spec in args.script:
        argv = spec.split()
        name = os.path.basename(argv[1] if len(argv) > 1 else argv[0])
        skipped = on_refusing_machine(argv, require_all=False)
        check(skipped.returncode == 77, f"{name}: skips (exit 77) where it cannot mount (exit {skipped.returncode}: "
                                        f"{skipped.stdout.strip()[-200:]})")
        failed = on_refusing_machine(argv, require_all=True)
        check(failed.returncode not in (0, 77) and "BC_REQUIRE_ALL_TESTS=1 forbids skipping" in failed.stdout,
              f"{name}: fails there under BC_REQUIRE_ALL_TESTS=1 (exit {failed.returncode})")
    stand_in = ["sh", args.missing_prerequisite, "node not found"]
    skipped = on_refusing_machine(stand_in, require_all=False)
    failed = on_refusing_machine(stand_in, require_all=True)
    check(skipped.returncode == 77 and failed.returncode == 1,
          f"a browser test without node skips (exit {skipped.returncode}) and fails under BC_REQUIRE_ALL_TESTS=1 "
          f"(exit {failed.returncode})")
    print(f"{len(failures)} failures" if failures else "all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
