"""The scan bench's yardstick: the paper's per-episode rules on `hand_pose` v3.0 files, as a
plain vectorised numpy + pyarrow script would compute them (duration, frame-index and
timestamp contiguity, non-finite values, static motion energy, spike fraction, inter-hand
distance and order, gripper spread d90 - d10). Usage: python numpy_rules.py FPS FILE...
Prints one line: frames, episodes, seconds."""

import sys
import time

import numpy as np
import pyarrow.parquet as pq

HANDS = ("left", "right")
THUMB_TIP, INDEX_TIP, MIDDLE_TIP, RING_TIP = 4, 8, 12, 16


def values(column):
    """A float32 or float32[1] column as one numpy array."""
    a = column.combine_chunks()
    return (a.flatten() if hasattr(a, "flatten") else a).to_numpy(zero_copy_only=False)


def per_episode(starts, values, how):
    """np.<how>.reduceat over episodes (rows starts[k]..starts[k+1])."""
    return getattr(np, how).reduceat(values, starts) if len(values) else values


def rules(path, fps):
    t = pq.read_table(path)
    ep = t.column("episode_index").to_numpy()
    starts = np.flatnonzero(np.r_[True, ep[1:] != ep[:-1]])
    lengths = np.diff(np.r_[starts, len(ep)])
    out = {"duration_s": lengths / fps}
    fi = t.column("frame_index").to_numpy()
    ts = t.column("timestamp").to_numpy().astype(np.float64)
    first = np.zeros(len(ep), bool)
    first[starts] = True
    expected = np.arange(len(ep)) - np.repeat(starts, lengths)
    out["frame_index_ok"] = per_episode(starts, (fi == expected).astype(np.int64), "minimum") == 1
    step_err = np.where(first, 0.0, np.abs(np.diff(ts, prepend=ts[0]) - 1.0 / fps))
    out["timestamp_step_error_s"] = per_episode(starts, step_err, "maximum")
    nonfinite = np.zeros(len(ep))
    wrists, spreads = [], []
    for h in HANDS:
        joints = t.column(f"action.hand_pose.{h}.joints_cam").combine_chunks()
        j = joints.flatten().to_numpy().reshape(len(ep), 21, 3).astype(np.float64)
        present = values(t.column(f"action.hand_pose.{h}.presence")) > 0.5
        nonfinite += (~np.isfinite(j).all(axis=(1, 2)) & present).astype(np.float64)
        wrist = j[:, 0, :]
        wrists.append(wrist)
        palm = (j[:, INDEX_TIP] + j[:, MIDDLE_TIP] + j[:, RING_TIP]) / 3.0
        d = np.linalg.norm(j[:, THUMB_TIP] - palm, axis=1)
        spreads.append(np.array([np.percentile(x, 90) - np.percentile(x, 10) for x in np.split(d, starts[1:])]))
        v = np.where(first, np.nan, np.linalg.norm(np.diff(wrist, axis=0, prepend=wrist[:1]), axis=1))
        ok = np.isfinite(v)
        n = per_episode(starts, ok.astype(np.float64), "add")
        v0 = np.where(ok, v, 0.0)
        mean = per_episode(starts, v0, "add") / np.maximum(n, 1)
        var = per_episode(starts, v0**2, "add") / np.maximum(n, 1) - mean**2
        out[f"motion_energy_{h}"] = per_episode(starts, (fps * v0) ** 2, "add") / np.maximum(n, 1)
        sd = np.sqrt(np.maximum(var, 0.0))
        z = (v0 - np.repeat(mean, lengths)) / np.repeat(np.where(sd > 0, sd, np.inf), lengths)
        out[f"spike_fraction_{h}"] = per_episode(starts, (ok & (z > 3.0)).astype(np.float64), "add") / np.maximum(n, 1)
    out["nonfinite"] = per_episode(starts, nonfinite, "add")
    gap = np.linalg.norm(wrists[0] - wrists[1], axis=1)
    out["inter_hand_median_m"] = np.array([np.median(x) for x in np.split(gap, starts[1:])])
    out["order_fraction"] = per_episode(starts, (wrists[0][:, 0] < wrists[1][:, 0]).astype(np.float64), "add") / lengths
    out["gripper_spread_m"] = np.minimum(*spreads)
    return len(ep), len(starts), out


def main():
    fps, files = float(sys.argv[1]), sys.argv[2:]
    t0 = time.perf_counter()
    frames = episodes = 0
    for f in files:
        n, e, _ = rules(f, fps)
        frames += n
        episodes += e
    print(frames, episodes, time.perf_counter() - t0)


if __name__ == "__main__":
    main()
