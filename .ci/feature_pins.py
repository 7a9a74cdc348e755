#!/usr/bin/env python3
"""Checks that CI's later builds compile no dependency an earlier one compiled already.

Cargo compiles a crate again whenever its features, or those of anything below it, differ,
and a build unifies features over the packages and targets it selects. After the default
test build of all targets (clippy-driver compiles our crates in it), `.ci/run` runs the
README's test command, the same build with feature ros, the two test files that feature
adds (rosrust's tree switches on more features of shared crates, and a `--test` selection
leaves out the other crates' dev-dependencies), and the wheel's build (`python/` alone,
dev profile). crates/vw_workspace_hack pins those features in every
build. This compares the builds' unit graphs (`cargo --unit-graph`, read without
building; a nightly flag, hence RUSTC_BOOTSTRAP=1): a unit of a later build whose crate,
target and mode the earlier build also compiles must be that very unit (same features,
profile and dependencies, all the way down). Otherwise it fails, naming the lowest such
crates, which are the ones to pin.
"""

import json
import os
import subprocess
import sys

ROS = ["--features", "vw_ros/ros,vw_cli/ros"]
# Compiled again on purpose: the crates feature ros switches on, and the wheel's pyo3
# and numpy (maturin adds `extension-module`).
OWN = {"vw_ros", "vw_cli"}
WHEEL_OWN = OWN | {"pyo3", "pyo3-ffi", "pyo3-build-config", "pyo3-macros", "pyo3-macros-backend",
                   "numpy", "vertiwheel-py"}
TEST = ["test", "--workspace", "--no-run"]
TEST_ALL = [*TEST, "--all-targets"]
ROS_TEST = [*TEST, *ROS, "--test", "messages", "--test", "ros_closed_loop"]
WHEEL = ["build", "--manifest-path", "python/Cargo.toml", "--lib", "--features", "pyo3/extension-module"]


def graph(args):
    cmd = ["cargo", *args, "--locked", "-Z", "unstable-options", "--unit-graph"]
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    return json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout)["units"]


def name(u):
    """`crate@version` (registry) or `crate` (path)."""
    pkg = u["pkg_id"]
    tail = pkg.split("#")[-1]
    return tail if "@" in tail else pkg.split("#")[0].rstrip("/").split("/")[-1]


def identities(units):
    """Each unit's identity: its crate, target, mode, features, profile and platform, and
    its dependencies' identities."""
    memo = {}

    def ident(i):
        if i not in memo:
            u = units[i]
            profile = json.dumps({k: v for k, v in u["profile"].items() if k != "name"}, sort_keys=True)
            deps = tuple(sorted(ident(d["index"]) for d in u["dependencies"]))
            memo[i] = hash((name(u), u["target"]["name"], u["mode"], tuple(u["features"]), profile,
                            u.get("platform"), deps))
        return memo[i]

    return [ident(i) for i in range(len(units))]


def recompiled(earlier, later, own):
    """The lowest units of `later` that compile a crate `earlier` compiled, differently."""
    seen = set(identities(earlier))
    slots = {(name(u), u["target"]["name"], u["mode"]): u["features"] for u in earlier}
    ids = identities(later)
    again = {i for i, u in enumerate(later)
             if ids[i] not in seen and name(u).split("@")[0] not in own
             and (name(u), u["target"]["name"], u["mode"]) in slots}
    lowest = [i for i in again if not any(d["index"] in again for d in later[i]["dependencies"])]
    return [(later[i], slots[(name(later[i]), later[i]["target"]["name"], later[i]["mode"])]) for i in lowest]


def main():
    test_all = graph(TEST_ALL)
    ros_all = graph([*TEST_ALL, *ROS])
    checks = [("README's test command", test_all, graph(TEST), set()),
              ("test build with feature ros", test_all, ros_all, OWN),
              ("ros tests", ros_all, graph(ROS_TEST), set()),
              ("wheel", test_all, graph(WHEEL), WHEEL_OWN)]
    ok = True
    for what, earlier, later, own in checks:
        bad = recompiled(earlier, later, own)
        if bad:
            ok = False
            print(f"feature pins: the {what} would compile these crates (and all above them) again; "
                  "pin their features in crates/vw_workspace_hack/Cargo.toml (both tables):")
            for u, before in sorted(bad, key=lambda x: name(x[0])):
                print(f"  {name(u)} ({u['target']['name']}, {u['mode']}): {u['features']}, "
                      f"earlier build: {before}")
        else:
            print(f"feature pins: the {what} reuses every unit the earlier build compiled ({len(later)} units)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
