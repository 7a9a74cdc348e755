"""Rerun recordings (``.rrd``) of Vertiwheel episodes.

``vw eval --record``, ``vw sim drive --record`` and ``vw replay`` write each episode as an
episode file (``.vwep``: the terrain, the nine bodies' poses at every control step, the
crops the policy saw, actions, reward terms, roll, pitch and the termination; the layout
is documented in ``crates/vw_record/src/episode_file.rs``) and run this module, compiled
into ``vw``, as ``python -c <source> convert IN.vwep OUT.rrd [IN OUT ...]`` to turn them
into rerun recordings. It needs only numpy and the pinned rerun SDK (``RERUN_SDK``), whose
wheel also carries the matching viewer: ``rerun OUT.rrd`` (native) or
``rerun --web-viewer OUT.rrd`` (in a browser).

The recording (entity paths):

- ``world/terrain``: the terrain as a triangle mesh coloured by height (viridis), static;
- ``world/start``, ``world/goal`` (and its success circle), static;
- ``world/vehicle/<body>``: each body's pose (``Transform3D``) at every control step,
  the chassis as a box, the wheels as ellipsoids;
- ``world/path``: the chassis path so far;
- ``policy/crop``: the 64 x 64 crop the policy saw (float32 heights in metres);
- ``action/speed``, ``action/steering``, ``reward/total``, ``reward/<term>``,
  ``attitude/roll_deg``, ``attitude/pitch_deg``: time series;
- ``termination``: how the episode ended (a text log at the last step).

Timelines: ``step`` (control steps, 0 = the reset) and ``time`` (episode seconds).
Works without the native ``vertiwheel`` core (only this file is run by ``vw``).
"""

from __future__ import annotations

import json
import struct
import sys
from pathlib import Path

import numpy as np

#: The rerun SDK (and viewer) version recordings are written and read with; pinned with
#: the ``record`` extra in pyproject.toml and in crates/vw_record/src/convert.rs.
RERUN_SDK = "0.46.1"
MAGIC = b"VWEP0001"

_VIRIDIS = np.array(
    [
        [68, 1, 84],
        [71, 44, 122],
        [59, 81, 139],
        [44, 113, 142],
        [33, 144, 141],
        [39, 173, 129],
        [92, 200, 99],
        [170, 220, 50],
        [253, 231, 37],
    ],
    dtype=np.float64,
)


def _rerun():
    """The rerun module, checked against the pinned version."""
    try:
        import rerun as rr
    except ImportError as e:
        raise RuntimeError(
            f"rerun-sdk is not installed here ({sys.executable}): "
            f"pip install rerun-sdk=={RERUN_SDK}"
        ) from e
    if rr.__version__ != RERUN_SDK:
        raise RuntimeError(
            f"rerun-sdk {rr.__version__} is installed; recordings are pinned to "
            f"{RERUN_SDK} (pip install rerun-sdk=={RERUN_SDK})"
        )
    return rr


def read_episode(path: str | Path) -> tuple[dict, dict[str, np.ndarray]]:
    """Reads an episode file: its header and its arrays (float32, by name)."""
    data = Path(path).read_bytes()
    if len(data) < 16 or data[:8] != MAGIC:
        raise ValueError(f"{path} is not an episode file (no {MAGIC.decode()} magic)")
    (length,) = struct.unpack_from("<Q", data, 8)
    if 16 + length > len(data):
        raise ValueError(f"{path}: header runs past the end of the file")
    header = json.loads(data[16 : 16 + length].decode("utf-8"))
    arrays: dict[str, np.ndarray] = {}
    offset = 16 + length
    for spec in header["arrays"]:
        shape = tuple(spec["shape"])
        n = int(np.prod(shape)) if shape else 1
        end = offset + 4 * n
        if end > len(data):
            raise ValueError(f"{path}: array {spec['name']!r} runs past the end of the file")
        # A copy: the file's arrays need not be 4-byte aligned, and arrow (in rerun)
        # refuses unaligned buffers.
        values = np.frombuffer(data, dtype="<f4", count=n, offset=offset)
        arrays[spec["name"]] = values.astype(np.float32).reshape(shape)
        offset = end
    if offset != len(data):
        raise ValueError(f"{path}: {len(data) - offset} bytes after the last array")
    return header, arrays


def _colors(heights: np.ndarray) -> np.ndarray:
    lo, hi = float(heights.min()), float(heights.max())
    t = (heights - lo) / max(hi - lo, 1e-6) * (len(_VIRIDIS) - 1)
    i = np.clip(t.astype(np.int64), 0, len(_VIRIDIS) - 2)
    f = (t - i)[..., None]
    return (_VIRIDIS[i] * (1 - f) + _VIRIDIS[i + 1] * f).astype(np.uint8)


def terrain_mesh(header: dict, heights: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, triangles and vertex colours of the terrain grid (row 0 at minimum y),
    thinned to about 2 cm between vertices."""
    grid = header["grid"]
    nx, ny = grid["nx"], grid["ny"]
    x0, y0 = grid["min_corner"]
    ex, ey = grid["extent"]
    xs = x0 + ex * np.arange(nx) / (nx - 1)
    ys = y0 + ey * np.arange(ny) / (ny - 1)
    # At most one vertex per ~2 cm (the wheels' collider grid): a quarter of the data of a
    # 1 cm map, and the recording is cheaper to write and to draw.
    step = max(1, int(round(0.02 / (ex / (nx - 1)))))
    keep_x = np.unique(np.append(np.arange(0, nx, step), nx - 1))
    keep_y = np.unique(np.append(np.arange(0, ny, step), ny - 1))
    xs, ys = xs[keep_x], ys[keep_y]
    heights = heights[np.ix_(keep_y, keep_x)]
    nx, ny = len(xs), len(ys)
    gx, gy = np.meshgrid(xs, ys)
    vertices = np.stack([gx, gy, heights], axis=-1).reshape(-1, 3).astype(np.float32)
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    triangles = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)]).astype(np.uint32)
    return vertices, triangles, _colors(heights.reshape(-1))


def _log_static(rec, rr, header: dict, arrays: dict[str, np.ndarray]) -> None:
    vertices, triangles, colors = terrain_mesh(header, arrays["terrain"])
    rec.log(
        "world/terrain",
        rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles, vertex_colors=colors),
        static=True,
    )
    z_at = float(arrays["bodies"][0, 0, 2])
    sx, sy, _ = header["start"]
    rec.log("world/start", rr.Points3D([[sx, sy, z_at]], radii=0.04, colors=[255, 255, 255]), static=True)
    if header.get("goal") is not None:
        gx, gy = header["goal"]
        r = header["goal_radius"]
        ring = [[gx + r * np.cos(a), gy + r * np.sin(a), z_at] for a in np.linspace(0, 2 * np.pi, 49)]
        rec.log("world/goal", rr.Points3D([[gx, gy, z_at]], radii=0.04, colors=[255, 80, 80]), static=True)
        rec.log("world/goal/radius", rr.LineStrips3D([ring], colors=[255, 80, 80]), static=True)
    vehicle = header["vehicle"]
    rec.log(
        "world/vehicle/chassis",
        rr.Boxes3D(half_sizes=[vehicle["chassis_half_extents"]], colors=[230, 120, 40], fill_mode="solid"),
        static=True,
    )
    r, w = vehicle["wheel_radius"], vehicle["wheel_width"]
    for name in header["body_names"]:
        if name.startswith("wheel"):
            rec.log(
                _body_path(name),
                rr.Ellipsoids3D(half_sizes=[[r, w / 2, r]], colors=[40, 40, 40], fill_mode="solid"),
                static=True,
            )


def _body_path(name: str) -> str:
    return "world/vehicle/" + name.replace(" ", "_")


def _log_series(rec, rr, header: dict, arrays: dict[str, np.ndarray]) -> None:
    """Per-step time series as columns (one chunk each)."""
    steps = arrays["actions"].shape[0]
    times = arrays["time"]
    index = [rr.TimeColumn("step", sequence=np.arange(1, steps + 1)), rr.TimeColumn("time", duration=times[1:])]
    series = {
        "action/speed": arrays["actions"][:, 0],
        "action/steering": arrays["actions"][:, 1],
    }
    if header["source"] == "eval":
        series["reward/total"] = arrays["rewards"]
        for k, name in enumerate(header["term_names"]):
            series[f"reward/{name}"] = arrays["terms"][:, k]
    for path, values in series.items():
        rec.send_columns(path, indexes=index, columns=rr.Scalars.columns(scalars=values.astype(np.float64)))
    frames = len(times)
    findex = [rr.TimeColumn("step", sequence=np.arange(frames)), rr.TimeColumn("time", duration=times)]
    attitude = np.degrees(arrays["attitude"][:, :2].astype(np.float64))
    for k, name in enumerate(["roll_deg", "pitch_deg"]):
        rec.send_columns(f"attitude/{name}", indexes=findex, columns=rr.Scalars.columns(scalars=attitude[:, k]))


def _log_frames(rec, rr, header: dict, arrays: dict[str, np.ndarray]) -> None:
    """Per-frame poses, path and crops as columns: a handful of calls per episode."""
    bodies = arrays["bodies"]
    times = arrays["time"]
    frames = len(times)
    index = [rr.TimeColumn("step", sequence=np.arange(frames)), rr.TimeColumn("time", duration=times)]
    for b, name in enumerate(header["body_names"]):
        rec.send_columns(
            _body_path(name),
            indexes=index,
            columns=rr.Transform3D.columns(translation=bodies[:, b, :3], quaternion=bodies[:, b, 3:]),
        )
    chassis = bodies[:, 0, :3]
    rec.log("world/path", rr.LineStrips3D.from_fields(colors=[220, 30, 30], radii=0.008), static=True)
    rec.send_columns(
        "world/path", indexes=index, columns=rr.LineStrips3D.columns(strips=[chassis[: k + 1] for k in range(frames)])
    )
    crops = arrays.get("crops")
    if crops is not None:
        n = header["crop_size"]
        fmt = rr.components.ImageFormat(width=n, height=n, color_model="L", channel_datatype="F32")
        rec.log("policy/crop", rr.Image.from_fields(format=fmt), static=True)
        buffers = np.ascontiguousarray(crops, dtype="<f4").reshape(frames, -1).view(np.uint8)
        rec.send_columns("policy/crop", indexes=index, columns=rr.Image.columns(buffer=buffers))
    rec.set_time("step", sequence=frames - 1)
    rec.set_time("time", duration=float(times[-1]))
    rec.log("termination", rr.TextLog(f"{header['termination']} (success: {header['success']})"))


def blueprint(rr, header: dict):
    """The default layout: the 3D world large, beside the crop and the time series."""
    rrb = rr.blueprint
    series = [
        rrb.TimeSeriesView(origin="attitude", name="roll / pitch (deg)"),
        rrb.TimeSeriesView(origin="action", name="action"),
    ]
    if header["source"] == "eval":
        series.append(rrb.TimeSeriesView(origin="reward", name="reward terms"))
    side = [rrb.Spatial2DView(origin="policy/crop", name="crop the policy saw")] if header["crop_size"] else []
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="episode"),
            rrb.Vertical(*side, *series),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def episode_to_rrd(episode: str | Path, rrd: str | Path) -> None:
    """Converts one episode file into a rerun recording."""
    rr = _rerun()
    header, arrays = read_episode(episode)
    name = f"stage{header['stage']}_{header['approach']}_{header['index']:02d}"
    rec = rr.RecordingStream("vertiwheel", recording_id=name)
    rec.save(str(rrd), default_blueprint=blueprint(rr, header))
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    _log_static(rec, rr, header, arrays)
    _log_series(rec, rr, header, arrays)
    _log_frames(rec, rr, header, arrays)
    rec.flush()
    rec.disconnect()


def main(argv: list[str]) -> int:
    """``convert IN OUT [IN OUT ...]``, or ``stream``: one ``IN<TAB>OUT`` pair a line on
    stdin, each converted as it arrives (``vw eval --record`` converts while it evaluates)."""
    if argv == ["stream"]:
        pairs = (line.rstrip("\n").split("\t") for line in sys.stdin if line.strip())
    elif len(argv) >= 3 and argv[0] == "convert" and len(argv) % 2 == 1:
        pairs = zip(argv[1::2], argv[2::2])
    else:
        print("usage: recording.py convert IN.vwep OUT.rrd [IN OUT ...] | stream", file=sys.stderr)
        return 2
    try:
        _rerun()
        for episode, rrd in pairs:
            episode_to_rrd(episode, rrd)
    except (RuntimeError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
