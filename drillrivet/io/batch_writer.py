"""Writing batch files chunk by chunk: CSV by pyarrow's writer (every double in its shortest
round-trip form), Parquet by row groups.

Example
-------
>>> import io, numpy as np
>>> fh = io.BytesIO(); w = BatchWriter(fh, ("x", "y"), status=True)
>>> w.write([np.array([1.0, 0.1]), np.array([2.0, 3.5])], ["ok", "failed"]); w.close()
>>> fh.getvalue().decode().splitlines()
['x,y,status', '1,2,"ok"', '0.1,3.5,"failed"']
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from drillrivet.io.batch_blocks import _pa

__all__ = ["BatchWriter"]


class BatchWriter:
    """Write float64 columns (and optionally a ``status`` string column) chunk by chunk into a
    binary file object: CSV by pyarrow's writer, or Parquet (``parquet=True``).

    The CSV header is written as before (``X,Y1,...``, unquoted); numbers are unquoted, in
    their shortest round-trip form; pyarrow quotes every string (``"ok"``).
    """

    def __init__(self, fh, columns: Sequence[str], *, parquet: bool = False, status: bool = False):
        pa = _pa()
        self.fh = fh
        self.columns = tuple(columns)
        self.status = status
        fields = [pa.field(c, pa.float64()) for c in self.columns]
        if status:
            fields.append(pa.field("status", pa.string()))
        self.schema = pa.schema(fields)
        self.parquet = parquet
        self.rows = 0
        if parquet:
            import pyarrow.parquet as pq

            # no dictionary pages for the doubles (they hardly repeat, and building one per
            # row group cost 3x the plain write: Parquet -> Parquet was 1.6-2.6x its floor);
            # the status strings keep theirs
            self._w = pq.ParquetWriter(fh, self.schema, use_dictionary=["status"] if status else False)
        else:
            import pyarrow.csv as pacsv

            fh.write((",".join(self.schema.names) + "\n").encode())
            self._w = pacsv.CSVWriter(fh, self.schema,
                                      write_options=pacsv.WriteOptions(include_header=False))

    def write(self, values: Sequence[np.ndarray], status: Sequence[str] | None = None) -> None:
        """One chunk: a float array per column (and the status strings)."""
        pa = _pa()
        arrays = [pa.array(np.asarray(v, dtype=float)) for v in values]
        if self.status:
            arrays.append(pa.array(status, type=pa.string()))
        self._w.write_batch(pa.record_batch(arrays, schema=self.schema))
        self.rows += len(arrays[0])

    def close(self) -> None:
        self._w.close()

    def abort(self) -> None:
        """Release the writer after a failure (nothing more is written; the atomic writer
        removes the temporary file): no error, and nothing left for ``__del__`` to report."""
        w, self._w = self._w, None
        if w is None:
            return
        try:
            w.close()
        except Exception:  # noqa: BLE001 - the run has already failed; its error is reported
            pass
