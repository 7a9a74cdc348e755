#!/usr/bin/env python3
"""Checks that CI's later builds compile no dependency the test build compiled already.

Cargo compiles a crate once per feature set, and a build unifies features over the
packages it selects. Two builds follow `cargo test --workspace`: the `ros` one
(`--features vw_ros/ros,vw_cli/ros`, rosrust's tree switches on a few more features of
shared crates) and the wheel's (`python/` alone, in the dev profile, without the other
crates' features). crates/vw_workspace_hack pins those features in every build, so both
reuse the test build's dependencies. This compares the builds' unit graphs (`cargo
--unit-graph`, read without building; a nightly flag, hence RUSTC_BOOTSTRAP=1) and fails,
naming the crates and the features to pin, when one would compile a shared crate again.
"""

import json
import os
import subprocess
import sys

ROS = "vw_ros/ros,vw_cli/ros"
# The crates the feature switches on itself: they are built twice on purpose.
OWN = ("vw_ros", "vw_cli")


# The wheel's own crates: pyo3 and numpy get `extension-module` there, on purpose.
WHEEL_OWN = ("pyo3", "pyo3-ffi", "pyo3-build-config", "pyo3-macros", "pyo3-macros-backend", "numpy", "vertiwheel-py")
TEST = ["test", "--workspace", "--no-run"]
WHEEL = ["build", "--manifest-path", "python/Cargo.toml", "--lib", "--features", "pyo3/extension-module"]


def units(args, features=None, own=OWN):
    cmd = ["cargo", *args, "--locked", "-Z", "unstable-options", "--unit-graph"]
    if features:
        cmd += ["--features", features]
    env = dict(os.environ, RUSTC_BOOTSTRAP="1")
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    found = {}
    for u in json.loads(out)["units"]:
        pkg = u["pkg_id"].split("#")[-1]
        name = u["pkg_id"].split("#")[0].rstrip("/").split("/")[-1] if "@" not in pkg else pkg.split("@")[0]
        if name in own:
            continue
        key = (pkg if "@" in pkg else name, u["target"]["name"], u["mode"])
        found.setdefault(key, set()).add(tuple(u["features"]))
    return found


def report(what, missing, test, other):
    """Prints the units whose feature sets differ between the test build and `what`."""
    print(f"feature pins: the {what} compiles these crates (and every crate above them) with "
          "features the test build does not use; pin the features in "
          "crates/vw_workspace_hack/Cargo.toml:")
    for k in sorted(missing):
        print(f"  {k[0]} ({k[1]}, {k[2]}): test build {sorted(test.get(k, []))}, "
              f"{what} {sorted(other.get(k, []))}")


def main():
    default, ros = units(TEST), units(TEST, ROS)
    wheel = units(WHEEL, own=OWN + WHEEL_OWN)
    ok = True
    # The ros build may compile a crate with more feature sets (a build dependency of its
    # own); it must still hold every set of the default build, or it compiles it again.
    gone = [k for k in default if not default[k] <= ros.get(k, set())]
    if gone:
        report("ros build", gone, default, ros)
        ok = False
    # The wheel must need no feature set the test build did not compile.
    extra = [k for k in wheel if not wheel[k] <= default.get(k, set())]
    if extra:
        report("wheel", extra, default, wheel)
        ok = False
    if ok:
        print(f"feature pins: the ros build holds all {len(default)} dependency units of the test "
              f"build, and the wheel's {len(wheel)} are among them")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
