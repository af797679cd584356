"""What a Ray worker runs for `acego.ray_scan`: importable by name (a function defined in
`python -m`'s `__main__` does not unpickle on a worker)."""

import functools

from ._acego import Mixture


@functools.lru_cache(maxsize=4)
def opened(path):
    """The mixture at `path`, opened once per worker process."""
    return Mixture(path)


def scan_block(row, path, video):
    part = opened(path).scan(int(row["source"]), int(row["start"]), int(row["end"]), video)
    return {"block": row["block"], "part": part}
