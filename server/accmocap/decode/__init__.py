"""Batch demultiplexer (DESIGN.md sections 1-2): stereo WAV in, one frame per cycle out.

The public surface the CLI, the server and the benchmarks use:

- ``decode_file(path, progress=None) -> DecodeResult`` (streams the file in blocks)
- ``decode_array(audio, sample_rate_hz, progress=None) -> DecodeResult``
- ``DecodeResult``: ``t_s`` (n,), ``values`` (n, 15), ``flags`` (n,), ``report`` (dict)
- ``DecodeError``: a message a person can act on; never a traceback.
"""

from accmocap.decode.errors import DecodeError
from accmocap.decode.result import DecodeResult, read_frames_csv, write_frames_csv
from accmocap.decode.stream import decode_array, decode_file

__all__ = [
    "DecodeError",
    "DecodeResult",
    "decode_array",
    "decode_file",
    "read_frames_csv",
    "write_frames_csv",
]
