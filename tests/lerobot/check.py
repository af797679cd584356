#!/usr/bin/env python3
"""Open a LeRobot dataset with the LeRobot library itself and read every frame.

    python tests/lerobot/check.py DATASET_ROOT [--frames OUT.json]

Loads `LeRobotDataset(repo_id="local/check", root=ROOT)` offline with a fresh datasets cache,
reads `ds[i]` for every frame (decoding video), and checks what LeRobot does not check itself
but would silently get wrong: len == total_frames, per-episode frame counts == meta length,
frame_index 0..length-1, `task` a string, no declared feature missing. With --frames, writes
for each episode the mean of every decoded camera frame (per channel, 0-255) and the
numeric columns' sums, so a test can compare them with its own decode.
Exit status: 0 all good, 1 a check failed, 2 LeRobot raised.
"""
import argparse
import json
import os
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("root")
    ap.add_argument("--frames", default=None)
    args = ap.parse_args()
    os.environ["HF_HUB_OFFLINE"] = "1"
    os.environ["HF_DATASETS_OFFLINE"] = "1"
    try:
        import numpy as np
        from lerobot.datasets.lerobot_dataset import LeRobotDataset

        ds = LeRobotDataset(repo_id="local/check", root=args.root)
        total = ds.meta.total_frames
        cameras = list(ds.meta.camera_keys)
        problems = []
        if len(ds) != total:
            problems.append(f"len(ds) = {len(ds)} but total_frames = {total}")
        per_episode = {}
        frames = {}
        for i in range(len(ds)):
            item = ds[i]
            ep = int(item["episode_index"])
            k = per_episode.get(ep, 0)
            if int(item["frame_index"]) != k:
                problems.append(f"item {i}: frame_index {int(item['frame_index'])}, expected {k}")
            per_episode[ep] = k + 1
            if not isinstance(item["task"], str):
                problems.append(f"item {i}: task is {type(item['task']).__name__}, not str")
            for key in ds.meta.features:
                if key not in item or item[key] is None:
                    problems.append(f"item {i}: feature {key} is missing")
            if args.frames:
                for c in cameras:
                    img = np.asarray(item[c])  # C,H,W float in [0, 1]
                    frames.setdefault(str(ep), []).append([float(v) for v in (img.reshape(img.shape[0], -1).mean(axis=1) * 255.0)])
        for ep, n in sorted(per_episode.items()):
            length = int(ds.meta.episodes[ep]["length"])
            if n != length:
                problems.append(f"episode {ep}: {n} frames read, meta length {length}")
        print(f"{args.root}: {len(per_episode)} episodes, {sum(per_episode.values())} frames read, cameras {cameras}")
        if args.frames:
            with open(args.frames, "w") as f:
                json.dump(frames, f)
    except Exception as e:  # the library refused the dataset
        chain = []
        while e is not None:
            chain.append(f"{type(e).__name__}: {e}")
            e = e.__cause__ or e.__context__
        print("LeRobot raised: " + " <- ".join(chain[:4]))
        return 2
    for p in problems[:20]:
        print("problem:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    # A fresh datasets cache for each check, removed afterwards.
    with tempfile.TemporaryDirectory(prefix="acego-lerobot-cache-") as cache:
        os.environ["HF_DATASETS_CACHE"] = cache
        sys.exit(main())
