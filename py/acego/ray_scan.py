"""Scan a mixture on a Ray cluster and write its statistics table.

    python -m acego.ray_scan MIXTURE --out STATS [--block N] [--no-video] [--address ADDR]

The mixture's episodes are split into blocks (`Mixture.blocks`); Ray Data runs one task per
block, each scanning its episodes into statistics rows; the rows are merged in the
mixture's order into STATS/stats.parquet, the same file `acego-view scan --out STATS`
writes. Every worker opens the mixture once (the path must be readable on every node)."""

import argparse
import sys

import ray

from . import Mixture
from ._worker import scan_block


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m acego.ray_scan", description=__doc__.splitlines()[0])
    p.add_argument("mixture", help="LeRobot folder or mixture TOML")
    p.add_argument("--out", required=True, help="the statistics table's folder")
    p.add_argument("--block", type=int, default=16, help="episodes per task (default 16)")
    p.add_argument("--no-video", action="store_true", help="skip the video checks")
    p.add_argument("--address", default=None, help="a running Ray cluster (default: start a local one)")
    p.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local cluster")
    args = p.parse_args(argv)
    video = not args.no_video
    mixture = Mixture(args.mixture)
    mixture.check_out(args.out)
    blocks = mixture.blocks(args.block)
    if not ray.is_initialized():
        ray.init(address=args.address, num_cpus=args.num_cpus, include_dashboard=False, log_to_driver=False)
    items = [{"block": i, "source": s, "start": a, "end": b} for i, (s, a, b) in enumerate(blocks)]
    rows = (
        ray.data.from_items(items, override_num_blocks=max(1, len(items)))
        .map(scan_block, fn_kwargs={"path": args.mixture, "video": video})
        .take_all()
    )
    parts = [bytes(r["part"]) for r in sorted(rows, key=lambda r: r["block"])]
    written = mixture.write_table(parts, args.out, video)
    print(f"{len(blocks)} tasks, {sum(b - a for _, a, b in blocks)} episodes: wrote {written}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
