#!/usr/bin/env python3
"""Commission the digital twin over bc-server's REST API alone (Python standard library only).

Steps: model (GET /api/model) -> LQR design (POST /api/designs) -> simulated lift-up
(POST /api/simulations/liftup) -> activate + lift-up on the rig (POST /api/rig/liftup) ->
wait for levitation -> land -> show the stored run.

usage: commission_twin.py --url http://127.0.0.1:8080 --token <operator token>
                          [--steps model,design,simulate,liftup,land]
Exit codes: 0 success, 1 a step failed (the server's problem detail is printed), 2 bad usage.
"""
import argparse
import json
import sys
import time
import urllib.error
import urllib.request

ALL_STEPS = ["model", "design", "simulate", "liftup", "land"]


class ApiFailure(Exception):
    pass


class Client:
    def __init__(self, url, token):
        self.url = url.rstrip("/")
        self.token = token

    def call(self, method, path, body=None, expect=(200, 201, 202)):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method)
        req.add_header("Authorization", "Bearer " + self.token)
        if data is not None:
            req.add_header("Content-Type", "application/json")
        try:
            with urllib.request.urlopen(req, timeout=120) as res:
                status, text = res.status, res.read().decode()
        except urllib.error.HTTPError as e:
            status, text = e.code, e.read().decode()
        if status not in expect:
            try:
                problem = json.loads(text)
                detail = f"{problem.get('status')} {problem.get('title')}: {problem.get('detail')}"
            except ValueError:
                detail = f"{status}: {text[:200]}"
            raise ApiFailure(f"{method} {path} -> {detail}")
        return json.loads(text) if text else {}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="http://127.0.0.1:8080")
    parser.add_argument("--token", required=True, help="operator token")
    parser.add_argument("--steps", default=",".join(ALL_STEPS))
    parser.add_argument("--levitate-timeout-s", type=float, default=10.0)
    parser.add_argument("--observer-factor", type=float, default=4.0)
    args = parser.parse_args()
    steps = args.steps.split(",")
    for s in steps:
        if s not in ALL_STEPS:
            parser.error(f"unknown step '{s}' (steps: {','.join(ALL_STEPS)})")
    api = Client(args.url, args.token)
    try:
        api.call("POST", "/api/control/take", {})
        print("control taken")
        gainset_id = None
        if "model" in steps:
            model = api.call("GET", "/api/model")
            unstable = [p for p in model["open_loop_poles"] if p["re"] > 0]
            print(f"model {model['id']} v{model['version']}: {len(unstable)} unstable open-loop poles, "
                  f"max {max(p['re'] for p in unstable):.1f} rad/s")
        if "design" in steps:
            # Observer 4x faster than the loop (the low end of the paper's 4-10x): the twin has a
            # non-collocated 600 Hz bending mode that the rigid-model LQR with a 10x observer
            # destabilises (currents chatter at the limit, the rotor never lifts; docs/realtime.md).
            gs = api.call("POST", "/api/designs",
                          {"method": "lqr", "m_n": 25e-6, "u_max_a": 2.0, "integral_weight": 1e6,
                           "observer_factor": args.observer_factor})
            gainset_id = gs["id"]
            radius = max(abs(complex(p["re"], p["im"])) for p in gs["closed_loop_poles"])
            print(f"gain set {gainset_id}: stable={gs['stable']}, closed-loop spectral radius {radius:.5f}")
            if not gs["stable"]:
                raise ApiFailure("the LQR design is not stable")
        if "simulate" in steps:
            sim = api.call("POST", "/api/simulations/liftup", {"gainset_id": gainset_id})
            print(f"simulated lift-up: run {sim['run_id']}, passed={sim.get('passed')}, metrics {json.dumps(sim.get('metrics'))}")
            if not sim.get("passed", False):
                raise ApiFailure("simulated lift-up did not meet the requirements")
        run_id = None
        if "liftup" in steps:
            state = api.call("GET", "/api/rig/state")
            if state["state"] == "tripped":
                print(f"rig was tripped ({state.get('last_trip')}); resetting")
                api.call("POST", "/api/rig/reset", {})
            api.call("POST", f"/api/gainsets/{gainset_id}/activate", {})
            lift = api.call("POST", "/api/rig/liftup", {"gainset_id": gainset_id, "profile": "ramp", "ramp_s": 0.2})
            run_id = lift.get("run_id")
            deadline = time.time() + args.levitate_timeout_s
            while True:
                state = api.call("GET", "/api/rig/state")
                if state["state"] == "levitating":
                    break
                if state["state"] == "tripped" or time.time() > deadline:
                    raise ApiFailure(f"lift-up did not reach levitation (state {state['state']}, last trip {state.get('last_trip')})")
                time.sleep(0.1)
            print(f"levitating; recording run {run_id}")
            time.sleep(0.5)
        if "land" in steps:
            api.call("POST", "/api/rig/land", {})
            deadline = time.time() + args.levitate_timeout_s
            while api.call("GET", "/api/rig/state")["state"] != "landed":
                if time.time() > deadline:
                    raise ApiFailure("landing did not finish")
                time.sleep(0.1)
            print("landed")
            if run_id is not None:
                # The recorder closes the run when it sees the landed event: wait for that.
                deadline = time.time() + 10
                run = api.call("GET", f"/api/runs/{run_id}")
                while run["status"] == "running" and time.time() < deadline:
                    time.sleep(0.1)
                    run = api.call("GET", f"/api/runs/{run_id}")
                if run["status"] != "completed":
                    raise ApiFailure(f"run {run_id} ended {run['status']}: {run.get('status_detail')}")
                print(f"stored run {run_id}: kind {run['kind']}, status {run['status']}, "
                      f"{run['sample_count']} samples, metrics {json.dumps(run['metrics'])}")
        api.call("POST", "/api/control/release", {})
        print("done")
        return 0
    except ApiFailure as e:
        print(f"commissioning failed: {e}", file=sys.stderr)
        return 1
    except (urllib.error.URLError, ConnectionError) as e:
        print(f"cannot reach the server at {args.url}: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
