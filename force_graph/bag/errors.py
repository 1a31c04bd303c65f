"""Errors raised by the bag package.

Every failure a user can cause by pointing a tool at a bad path, a corrupt or
truncated file, or a malformed ``metadata.yaml`` is a :class:`BagError` with a
one-line, human-readable message; the CLI prints it instead of a traceback.
"""


class BagError(Exception):
    """A bag (rosbag2 folder or ``.mcap`` file) cannot be read or written as asked."""


class TruncatedBagError(BagError):
    """An MCAP file has no footer/summary (recorder killed or power lost).

    The data up to the last complete chunk is recoverable with
    ``fgraph bag reindex``.
    """
