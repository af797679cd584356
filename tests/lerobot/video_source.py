"""A hand_pose source with 640x480 AV1 video, written by the LeRobot library from a demo
source of acego-view (its frames upscaled 2x, its intrinsics column scaled with them).

Usage: python video_source.py DEMO_SOURCE_DIR OUT_DIR [EPISODES [LAG]]
DEMO_SOURCE_DIR is a source folder of `acego-view demo` (e.g. DEMO/ego_demo), whose camera
`observation.images.ego` is stored as PNG images in the data parquet. With LAG, each row's
video frame shows the step LAG rows earlier (a video that runs behind its data)."""

import glob
import io
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from PIL import Image

from lerobot.datasets.lerobot_dataset import LeRobotDataset

CAMERA = "observation.images.ego"
FLOATS = {
    "action.hand_pose.left.joints_cam": 63,
    "action.hand_pose.right.joints_cam": 63,
    "action.hand_pose.left.presence": 1,
    "action.hand_pose.right.presence": 1,
    "action.hand_pose.left.visible": 1,
    "action.hand_pose.right.visible": 1,
    "action.hand_pose.camera": 6,
}


def main() -> None:
    src, out = Path(sys.argv[1]), Path(sys.argv[2])
    wanted = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    lag = int(sys.argv[4]) if len(sys.argv) > 4 else 0
    table = pq.read_table(sorted(glob.glob(str(src / "data/*/*.parquet")))[0]).to_pydict()
    tasks = pq.read_table(src / "meta/tasks.parquet").to_pydict()
    features = {name: {"dtype": "float32", "shape": [w], "names": None} for name, w in FLOATS.items()}
    features[CAMERA] = {"dtype": "video", "shape": [480, 640, 3], "names": ["height", "width", "channels"]}
    ds = LeRobotDataset.create(repo_id="local/ego_av1", fps=30, features=features, root=out, robot_type="human", use_videos=True)
    task_of = dict(zip(tasks["task_index"], tasks.get("task", tasks.get("__index_level_0__", []))))
    episodes = sorted(set(table["episode_index"]))[:wanted]
    for e in episodes:
        rows = [i for i, x in enumerate(table["episode_index"]) if x == e]
        for k, i in enumerate(rows):
            frame = {}
            for name, w in FLOATS.items():
                v = np.asarray(table[name][i], dtype=np.float32).reshape(w)
                if name == "action.hand_pose.camera":
                    v = v * 2.0
                frame[name] = v
            shown = rows[max(k - lag, 0)]
            image = Image.open(io.BytesIO(table[CAMERA][shown]["bytes"])).convert("RGB")
            frame[CAMERA] = np.asarray(image.resize((640, 480), Image.BILINEAR))
            frame["task"] = task_of.get(table["task_index"][i], "pick up the red cube")
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()


if __name__ == "__main__":
    main()
