"""Rewrite an acego-view demo source through the LeRobot library (v3.0, its own writer and
its own per-episode statistics), keeping every float feature and the narrations and leaving
the cameras out. Usage: python rewrite.py SOURCE_DIR OUT_DIR"""

import glob
import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from lerobot.datasets.lerobot_dataset import LeRobotDataset


def main() -> None:
    src, out = Path(sys.argv[1]), Path(sys.argv[2])
    info = json.loads((src / "meta/info.json").read_text())
    floats = {k: f for k, f in info["features"].items() if f["dtype"] in ("float32", "float64")}
    floats.pop("timestamp", None)
    table = {}
    for path in sorted(glob.glob(str(src / "data/*/*.parquet"))):
        for k, v in pq.read_table(path).to_pydict().items():
            table.setdefault(k, []).extend(v)
    tasks = pq.read_table(src / "meta/tasks.parquet").to_pydict()
    task_of = dict(zip(tasks["task_index"], tasks.get("task", tasks.get("__index_level_0__", []))))
    features = {k: {"dtype": "float32", "shape": f["shape"], "names": None} for k, f in floats.items()}
    ds = LeRobotDataset.create(repo_id="local/rewrite", fps=info["fps"], features=features, root=out, robot_type=info.get("robot_type"), use_videos=False)
    for e in sorted(set(table["episode_index"])):
        for i in (i for i, x in enumerate(table["episode_index"]) if x == e):
            frame = {k: np.asarray(table[k][i], dtype=np.float32).reshape(f["shape"]) for k, f in floats.items()}
            frame["task"] = task_of[table["task_index"][i]]
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()


if __name__ == "__main__":
    main()
