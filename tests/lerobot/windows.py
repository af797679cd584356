"""Broken-window variants of the shared datasets (written by the LeRobot library), for the
`sync.window` tests. Usage: python windows.py SHARED_LEROBOT_DIR OUT_DIR

Writes OUT_DIR/<case>/ for each case and OUT_DIR/cases.json: case -> the (episode, camera)
pairs the check must name. Metadata edits go through pyarrow (LeRobot's own parquet stack);
the v2.1 -> v3.0 case runs LeRobot's converter on a copy of the v2.1 dataset."""

import glob
import json
import shutil
import sys
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

CAMERA = "observation.images.cam_high"
FPS = 30.0


def copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def edit_episodes(root: Path, edit) -> None:
    """Apply edit(columns) to meta/episodes (one file here) and write it back."""
    (path,) = glob.glob(str(root / "meta/episodes/*/*.parquet"))
    table = pq.read_table(path)
    cols = {name: table.column(name).to_pylist() for name in table.column_names}
    edit(cols)
    arrays = [pa.array(cols[name], type=table.schema.field(name).type) for name in table.column_names]
    pq.write_table(pa.Table.from_arrays(arrays, schema=table.schema), path)


def main() -> None:
    shared, out = Path(sys.argv[1]), Path(sys.argv[2])
    v30, v21 = shared / "synthetic_bimanual_v30", shared / "synthetic_bimanual_v21"
    frm, to = f"videos/{CAMERA}/from_timestamp", f"videos/{CAMERA}/to_timestamp"
    cases = {}

    # Episode 1 starts 3 frames late: a gap after episode 0, 3 frames short.
    root = copy(v30, out / "shifted_start")
    edit_episodes(root, lambda c: c[frm].__setitem__(1, c[frm][1] + 3 / FPS))
    cases["shifted_start"] = [[0, CAMERA], [1, CAMERA]]

    # The last episode's window runs 10 frames past the end of its file.
    root = copy(v30, out / "past_file_end")
    edit_episodes(root, lambda c: c[to].__setitem__(2, c[to][2] + 10 / FPS))
    cases["past_file_end"] = [[2, CAMERA]]

    # Episode 1's window moved 5 frames earlier: it overlaps episode 0 and leaves a gap to 2.
    def overlap(c):
        c[frm][1] -= 5 / FPS
        c[to][1] -= 5 / FPS

    root = copy(v30, out / "overlap")
    edit_episodes(root, overlap)
    cases["overlap"] = [[0, CAMERA], [1, CAMERA], [2, CAMERA]]

    # v2.1: episode 1's mp4 replaced by episode 0's (a merge that copied the wrong file).
    root = copy(v21, out / "copied_video")
    videos = root / "videos/chunk-000" / CAMERA
    shutil.copy(videos / "episode_000000.mp4", videos / "episode_000001.mp4")
    cases["copied_video"] = [[1, CAMERA]]

    # LeRobot's own v2.1 -> v3.0 conversion: every window must check out.
    from lerobot.scripts.convert_dataset_v21_to_v30 import convert_dataset

    root = copy(v21, out / "converted")
    convert_dataset(repo_id="local/converted", root=str(root), push_to_hub=False, force_conversion=True)
    converted = out / "converted_v30"
    if converted.is_dir() and not (root / "meta/episodes").is_dir():
        shutil.rmtree(root)
        converted.rename(root)
    shutil.rmtree(out / "converted_old", ignore_errors=True)
    cases["converted"] = []

    (out / "cases.json").write_text(json.dumps(cases, indent=1))


if __name__ == "__main__":
    main()
