"""Storage (DESIGN.md section 3): the database (SQLAlchemy 2 + Alembic) and the blob store."""
