"""Durable decode jobs (DESIGN.md section 3): a queue in the database and the worker loop."""
