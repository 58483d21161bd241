"""workspaces: every recording, upload, range calibration and session belongs to one

Rows from before workspaces go into one workspace of kind "legacy", made here without a token;
the first start of the server mints its token and tells the operator where the link is
(accmocap.api.workspaces.claim_legacy_workspace).

Revision ID: 0003
Revises: 0002
"""

import secrets
from datetime import UTC, datetime

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None

TABLES = ("recordings", "uploads", "range_calibrations", "board_profiles", "sessions")


def upgrade() -> None:
    op.create_table(
        "workspaces",
        sa.Column("id", sa.String(length=32), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("name", sa.String(length=255), nullable=False),
        sa.Column("kind", sa.String(length=16), nullable=False),
        sa.Column("token_hash", sa.String(length=64), nullable=True),
        sa.PrimaryKeyConstraint("id"),
        sa.UniqueConstraint("token_hash"),
    )
    for table in TABLES:
        with op.batch_alter_table(table) as batch:
            batch.add_column(sa.Column("workspace_id", sa.String(length=32), nullable=True))
    with op.batch_alter_table("recordings") as batch:
        batch.add_column(sa.Column("content_sha256", sa.String(length=64), nullable=True))
    with op.batch_alter_table("uploads") as batch:
        batch.add_column(sa.Column("updated_at", sa.DateTime(timezone=True), nullable=True))

    conn = op.get_bind()
    conn.execute(sa.text("UPDATE uploads SET updated_at = created_at"))
    existing = sum(
        conn.execute(sa.text(f"SELECT count(*) FROM {table}")).scalar_one() for table in TABLES
    )
    if existing:
        ws_id = secrets.token_hex(16)
        now = datetime.now(UTC)
        conn.execute(
            sa.text(
                "INSERT INTO workspaces (id, created_at, name, kind, token_hash) "
                "VALUES (:id, :t, :name, 'legacy', NULL)"
            ),
            {
                "id": ws_id,
                "t": now.replace(tzinfo=None) if conn.dialect.name == "sqlite" else now,
                "name": "Recordings from before workspaces",
            },
        )
        for table in TABLES:
            conn.execute(sa.text(f"UPDATE {table} SET workspace_id = :id"), {"id": ws_id})

    for table in TABLES:
        with op.batch_alter_table(table) as batch:
            batch.alter_column("workspace_id", existing_type=sa.String(length=32), nullable=False)
            batch.create_foreign_key(
                f"fk_{table}_workspace_id",
                "workspaces",
                ["workspace_id"],
                ["id"],
                ondelete="CASCADE",
            )
            batch.create_index(f"ix_{table}_workspace_id", ["workspace_id"], unique=False)
    with op.batch_alter_table("uploads") as batch:
        batch.alter_column("updated_at", existing_type=sa.DateTime(timezone=True), nullable=False)
    with op.batch_alter_table("range_calibrations") as batch:
        batch.create_index(
            "ix_range_calibrations_ws_serial", ["workspace_id", "serial"], unique=False
        )


def downgrade() -> None:
    with op.batch_alter_table("range_calibrations") as batch:
        batch.drop_index("ix_range_calibrations_ws_serial")
    for table in TABLES:
        with op.batch_alter_table(table) as batch:
            batch.drop_index(f"ix_{table}_workspace_id")
            batch.drop_constraint(f"fk_{table}_workspace_id", type_="foreignkey")
            batch.drop_column("workspace_id")
    with op.batch_alter_table("recordings") as batch:
        batch.drop_column("content_sha256")
    with op.batch_alter_table("uploads") as batch:
        batch.drop_column("updated_at")
    op.drop_table("workspaces")
