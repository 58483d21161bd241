"""`accmocap worker`: a decode worker process, for deployments with several of them."""

from __future__ import annotations

import argparse
import logging
import signal
from pathlib import Path

HELP = "run a decode worker: take queued decode jobs from the database until stopped"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data",
        type=Path,
        default=None,
        help="the server's data folder (default ./data, or ACCMOCAP_DATA_DIR)",
    )
    parser.add_argument(
        "--once",
        action="store_true",
        help="run the queued jobs, then exit (0 when the queue is empty)",
    )
    parser.add_argument(
        "--log-level", default="info", choices=["critical", "error", "warning", "info", "debug"]
    )


def run(args: argparse.Namespace) -> int:
    from accmocap.commands.serve import check_data_dir
    from accmocap.errors import UserError
    from accmocap.jobs.worker import Worker, wait_for_database
    from accmocap.settings import Settings
    from accmocap.storage.blobs import LocalBlobStore
    from accmocap.storage.db import make_engine, make_sessionmaker
    from accmocap.storage.migrate import upgrade

    logging.basicConfig(level=args.log_level.upper(), format="%(levelname)s %(name)s: %(message)s")
    settings = Settings(**({"data_dir": args.data} if args.data is not None else {}))
    sqlite = settings.data_dir / "accmocap.sqlite3"
    if not settings.database_url and not sqlite.exists():
        # a mistyped --data would otherwise make an empty database and wait on it for ever
        raise UserError(
            f"no server database in {settings.data_dir} (no accmocap.sqlite3): give the "
            "folder `accmocap serve` uses (--data), or DATABASE_URL for PostgreSQL"
        )
    check_data_dir(settings.data_dir)
    wait_for_database(settings)
    if settings.migrate_on_start:
        upgrade(settings.sqlalchemy_url)
    engine = make_engine(settings.sqlalchemy_url)
    worker = Worker(settings, make_sessionmaker(engine), LocalBlobStore(settings.blob_dir))
    try:
        if args.once:
            while worker.run_once():
                pass
            return 0
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, lambda *_: worker.stop_event.set())
        worker.run_forever()
        return 0
    finally:
        engine.dispose()
