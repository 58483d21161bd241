"""The HTTP API (FastAPI): routers in api/routes, one per resource; the app in api/app.py."""
