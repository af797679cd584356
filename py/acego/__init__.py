"""acego-view's QC scan for Python: a mixture's episodes scanned into statistics rows
(Arrow record batches, one row per episode, the columns of acego-view's statistics table),
and `python -m acego.ray_scan`, which scans a mixture on a Ray cluster and writes the table
that `acego-view qc`, `report` and the GUI open."""

import pyarrow as pa
import pyarrow.parquet as pq

from ._acego import STATS_FILE, Mixture, __version__

__all__ = ["Mixture", "STATS_FILE", "__version__", "scan_batches"]


def scan_batches(mixture, source, start, end, video=True):
    """Statistics rows of positions start..end of source `source` of `mixture` (a Mixture or
    a path), as a list of pyarrow.RecordBatch."""
    if not isinstance(mixture, Mixture):
        mixture = Mixture(str(mixture))
    # One thread: pyarrow 26.0.1's threaded read of an in-memory buffer aborts the
    # interpreter at exit ("terminate called without an active exception").
    table = pq.read_table(pa.BufferReader(mixture.scan(source, start, end, video)), use_threads=False)
    return table.to_batches()
