"""Decode progress for server-sent event streams: one poller per job, shared by every stream
that watches it, and a cap on the streams one process serves.

A stream costs a socket and a small coroutine; the database sees one read per job every
``events_poll_s`` however many streams watch it (500 streams of one take were 500 polls every
half second, enough to exhaust the connection pool).
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable

from fastapi.concurrency import run_in_threadpool

from accmocap.api.errors import ApiError
from accmocap.api.models import JobEvent

ReadJob = Callable[[str], JobEvent | None]  # None: the recording is gone
FINAL = ("done", "failed")


class _Watch:
    def __init__(self, first: JobEvent | None) -> None:
        self.current = first
        self.changed = asyncio.Event()
        self.subscribers = 0
        self.task: asyncio.Task | None = None

    def publish(self, event: JobEvent | None) -> None:
        self.current = event
        old, self.changed = self.changed, asyncio.Event()
        old.set()


class EventHub:
    def __init__(self, read_job: ReadJob, poll_s: float, max_streams: int) -> None:
        self.read_job = read_job
        self.poll_s = poll_s
        self.max_streams = max_streams
        self.streams = 0
        self._watches: dict[str, _Watch] = {}

    async def _poll(self, recording_id: str, watch: _Watch) -> None:
        while watch.subscribers > 0:
            await asyncio.sleep(self.poll_s)
            event = await run_in_threadpool(self.read_job, recording_id)
            if event != watch.current:
                watch.publish(event)
            if event is None or event.status in FINAL:
                return

    def check_capacity(self) -> None:
        """Called before a stream's answer starts (a refusal cannot come later)."""
        if self.streams >= self.max_streams:
            raise ApiError(
                503,
                f"this server already serves {self.streams} progress streams: "
                "retry in a few seconds",
                {"Retry-After": "5"},
            )

    @contextlib.asynccontextmanager
    async def watch(self, recording_id: str, first: JobEvent) -> AsyncIterator[_Watch]:
        self.streams += 1
        watch = self._watches.get(recording_id)
        if watch is None or watch.task is None or watch.task.done():
            watch = self._watches[recording_id] = _Watch(first)
        watch.subscribers += 1
        if watch.task is None and first.status not in FINAL:
            watch.task = asyncio.create_task(self._poll(recording_id, watch))
        try:
            yield watch
        finally:
            self.streams -= 1
            watch.subscribers -= 1
            if watch.subscribers == 0 and self._watches.get(recording_id) is watch:
                del self._watches[recording_id]
                if watch.task is not None:
                    watch.task.cancel()


def _event(name: str, data: dict, event_id: int) -> str:
    import json

    return f"id: {event_id}\nevent: {name}\ndata: {json.dumps(data)}\n\n"


async def stream_events(
    hub: EventHub, recording_id: str, first: JobEvent, keepalive_s: float
) -> AsyncIterator[str]:
    """``progress`` events, then ``done`` or ``failed`` (a deleted recording: ``failed``)."""
    async with hub.watch(recording_id, first) as watch:
        yield "retry: 2000\n\n"
        event_id = 0
        last: JobEvent | None = None
        while True:
            current = watch.current
            if current is None:
                event_id += 1
                gone = {"status": "failed", "progress": 0.0, "error": "the recording was deleted"}
                yield _event("failed", gone, event_id)
                return
            if current != last:
                event_id += 1
                name = current.status if current.status in FINAL else "progress"
                yield _event(name, current.model_dump(), event_id)
                last = current
                if current.status in FINAL:
                    return
            changed = watch.changed
            try:
                await asyncio.wait_for(changed.wait(), timeout=keepalive_s)
            except TimeoutError:
                yield ": keepalive\n\n"
