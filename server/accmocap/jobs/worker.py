"""The decode worker: claims a job, decodes the recording's audio, stores the frames.

Runs as a thread inside `accmocap serve` (the default) or as `accmocap worker` processes; the
database is the only thing they share. A heartbeat thread extends the lease and writes progress
while the decoder runs, so a worker that dies simply stops extending it, and another worker
takes the job when the lease runs out.
"""

from __future__ import annotations

import logging
import os
import socket
import threading
import time
import traceback
from collections.abc import Callable
from typing import TYPE_CHECKING

from sqlalchemy.orm import Session, sessionmaker

from accmocap.errors import UserError
from accmocap.jobs import queue
from accmocap.jobs.cleanup import expire_uploads, sweep_orphans
from accmocap.jsonsafe import to_json
from accmocap.settings import Settings
from accmocap.storage.blobs import LocalBlobStore, audio_key, frames_csv_key, frames_npz_key
from accmocap.storage.frames import FramesNpzWriter
from accmocap.storage.models import Board, BoardProfileRow, Recording

if TYPE_CHECKING:
    import numpy as np

    from accmocap.board_profile import BoardProfile

log = logging.getLogger("accmocap.worker")


class _Stop(Exception):
    """Raised from the progress callback to abandon a decode (lease lost, or shutting down)."""


def default_worker_id() -> str:
    return f"{socket.gethostname()}:{os.getpid()}:{threading.get_ident()}"


class Worker:
    def __init__(
        self,
        settings: Settings,
        sessions: sessionmaker[Session],
        blobs: LocalBlobStore,
        worker_id: str | None = None,
    ) -> None:
        self.settings = settings
        self.sessions = sessions
        self.blobs = blobs
        self.worker_id = worker_id or default_worker_id()
        self.stop_event = threading.Event()
        self._thread: threading.Thread | None = None
        self._next_cleanup = 0.0  # monotonic s

    # -- the loop -------------------------------------------------------------------------
    def run_forever(self) -> None:
        log.info("decode worker %s started", self.worker_id)
        while not self.stop_event.is_set():
            if self.settings.worker_alive_file is not None:
                self.settings.worker_alive_file.touch()
            try:
                worked = self.run_once()
            except Exception:  # the database went away for a moment: log, wait, go on
                log.exception("decode worker %s: error in the loop", self.worker_id)
                worked = False
            if not worked:
                self.stop_event.wait(self.settings.worker_poll_s)
        log.info("decode worker %s stopped", self.worker_id)

    def run_once(self) -> bool:
        """Take and run one job; False when there was none."""
        s = self.settings
        if time.monotonic() >= self._next_cleanup:
            self._next_cleanup = time.monotonic() + s.cleanup_every_s
            expire_uploads(self.sessions, self.blobs, s.upload_expire_s, s.failed_upload_expire_s)
            sweep_orphans(self.sessions, self.blobs, s.orphan_blob_age_s)
        queue.fail_exhausted(self.sessions, s.job_max_attempts)
        claim = queue.claim(self.sessions, self.worker_id, s.job_lease_s, s.job_max_attempts)
        if claim is None:
            return False
        self.process(claim)
        return True

    def start_thread(self) -> threading.Thread:
        self._thread = threading.Thread(target=self.run_forever, name="decode-worker", daemon=True)
        self._thread.start()
        return self._thread

    def stop(self, timeout_s: float = 5.0) -> None:
        self.stop_event.set()
        if self._thread is not None:
            self._thread.join(timeout_s)

    # -- one job --------------------------------------------------------------------------
    def process(self, claim: queue.Claim) -> None:
        s = self.settings
        log.info(
            "job %s: decoding recording %s (attempt %d)",
            claim.job_id,
            claim.recording_id,
            claim.attempts,
        )
        latest = {"progress": 0.0}
        lost = threading.Event()
        done = threading.Event()

        def beat() -> None:
            while not done.wait(s.job_heartbeat_s):
                if s.worker_alive_file is not None:
                    s.worker_alive_file.touch()
                try:
                    if not queue.heartbeat(self.sessions, claim, s.job_lease_s, latest["progress"]):
                        lost.set()
                        return
                except Exception:
                    log.exception("job %s: heartbeat failed", claim.job_id)

        def progress(fraction: float) -> None:
            latest["progress"] = float(fraction)
            if lost.is_set() or self.stop_event.is_set():
                raise _Stop()

        beater = threading.Thread(target=beat, name=f"heartbeat-{claim.job_id}", daemon=True)
        beater.start()
        try:
            self._decode(claim, progress)
        except _Stop:
            if lost.is_set():
                log.warning("job %s: lease lost, another worker has it", claim.job_id)
            else:
                queue.release(self.sessions, claim)
                log.info("job %s: given back to the queue (shutting down)", claim.job_id)
        except UserError as exc:
            queue.finish(self.sessions, claim, error=_one_line(str(exc)))
            log.info("job %s: failed: %s", claim.job_id, exc)
        except MemoryError:
            queue.finish(
                self.sessions,
                claim,
                error=("the decoder ran out of memory: split the recording into shorter files"),
            )
        except Exception as exc:  # noqa: BLE001 - any decoder bug ends the job, not the worker
            log.error("job %s: decoder crashed:\n%s", claim.job_id, traceback.format_exc())
            queue.finish(
                self.sessions,
                claim,
                error=(
                    f"the decoder failed unexpectedly ({type(exc).__name__}): please report this "
                    "recording to the accmocap developers"
                ),
            )
        finally:
            done.set()
            beater.join(5.0)

    def _decode(self, claim: queue.Claim, progress: Callable[[float], None]) -> None:
        # imported late: the heavy numpy layer
        from accmocap.decode.result import FramesCsvWriter
        from accmocap.decode.stream import decode_stream

        rec_id = claim.recording_id
        board, profile_id = self._board_profile(rec_id)
        # frames.npz and frames.csv written as the frames come: the worker holds none of them,
        # so its memory is flat in the recording's length (issue 9 item 8)
        with (
            self.blobs.writing(frames_npz_key(rec_id)) as npz_tmp,
            self.blobs.writing(frames_csv_key(rec_id)) as csv_tmp,
            open(csv_tmp, "wb") as csv_fh,
        ):
            npz = FramesNpzWriter(npz_tmp)
            csv = FramesCsvWriter(csv_fh)

            def sink(t_s: np.ndarray, values: np.ndarray, flags: np.ndarray) -> None:
                npz(t_s, values, flags)
                csv.write(t_s, values, flags)

            try:
                report = to_json(
                    decode_stream(self.blobs.local_path(audio_key(rec_id)), sink, progress, board)
                )
            except BaseException:
                npz.discard()
                raise
            npz.close()

        def store(db: Session) -> None:
            rec = db.get(Recording, rec_id)
            if rec is not None:
                # which profile these frames came from: a change of the board's profile
                # decodes them again (queries.redecode_for_profile)
                rec.report = {**report, "board_profile_id": profile_id}
                rec.frame_count = npz.count

        if not queue.finish(self.sessions, claim, on_done=store):
            log.warning("job %s: finished after its lease was lost; result dropped", claim.job_id)

    def _board_profile(self, rec_id: str) -> tuple[BoardProfile | None, str | None]:
        """The profile of the recording's board (issue 9 item 3), as ``decode --board`` takes
        it, and its id: the data polarity and the start edge of a still take follow from it.
        None when the recording has no board or its board no profile (the decoder then decides
        from the signal alone)."""
        from accmocap.board_profile import board_from_dict

        with self.sessions() as db:
            rec = db.get(Recording, rec_id)
            board = db.get(Board, rec.board_id) if rec is not None and rec.board_id else None
            row = db.get(BoardProfileRow, board.profile_id) if board and board.profile_id else None
            data = row.profile if row is not None else None
            profile_id = row.id if row is not None else None
        return (board_from_dict(data, "the board's stored profile") if data else None), profile_id


def _one_line(message: str) -> str:
    return " ".join(message.split()) or "the recording could not be decoded"


def wait_for_database(settings: Settings, timeout_s: float = 60.0) -> None:
    """Block until the database answers (docker-compose starts PostgreSQL alongside)."""
    from accmocap.storage.db import make_engine

    deadline = time.monotonic() + timeout_s
    engine = make_engine(settings.sqlalchemy_url)
    try:
        while True:
            try:
                queue.ping(engine)
                return
            except Exception as exc:
                if time.monotonic() > deadline:
                    raise UserError(f"the database at DATABASE_URL does not answer: {exc}") from exc
                time.sleep(1.0)
    finally:
        engine.dispose()
