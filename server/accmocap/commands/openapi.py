"""`accmocap openapi`: print the API's OpenAPI spec (the committed shared/openapi.json).

Regenerate the contract with: ``.venv/bin/python -m accmocap.commands.openapi > shared/openapi.json``
"""

from __future__ import annotations

import argparse
import json
import sys

HELP = "print the server's OpenAPI spec as JSON (the contract in shared/openapi.json)"
REGENERATE = ".venv/bin/python -m accmocap.commands.openapi > shared/openapi.json"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    del parser  # no options


def spec_json() -> str:
    from accmocap.api.app import create_app
    from accmocap.settings import Settings

    app = create_app(Settings(in_process_worker=False, migrate_on_start=False))
    return json.dumps(app.openapi(), indent=2, sort_keys=True) + "\n"


def run(args: argparse.Namespace | None = None) -> int:
    sys.stdout.write(spec_json())
    return 0


if __name__ == "__main__":
    sys.exit(run())
