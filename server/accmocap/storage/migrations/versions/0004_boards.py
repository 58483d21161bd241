"""boards: a board's name, its five sensors' serials and its profile; recordings name theirs

Every stored board profile becomes a board of the same id and name (no serials yet), so what
was stored before keeps its place.

Revision ID: 0004
Revises: 0003
"""

import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "boards",
        sa.Column("id", sa.String(length=32), nullable=False),
        sa.Column("workspace_id", sa.String(length=32), nullable=False),
        sa.Column("created_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("updated_at", sa.DateTime(timezone=True), nullable=False),
        sa.Column("name", sa.String(length=80), nullable=False),
        sa.Column("sensors", sa.JSON(), nullable=False),
        sa.Column("profile_id", sa.String(length=32), nullable=True),
        sa.ForeignKeyConstraint(["workspace_id"], ["workspaces.id"], ondelete="CASCADE"),
        sa.ForeignKeyConstraint(["profile_id"], ["board_profiles.id"], ondelete="SET NULL"),
        sa.PrimaryKeyConstraint("id"),
    )
    op.create_index("ix_boards_workspace_id", "boards", ["workspace_id"], unique=False)
    with op.batch_alter_table("recordings") as batch:
        batch.add_column(sa.Column("board_id", sa.String(length=32), nullable=True))
        batch.create_foreign_key(
            "fk_recordings_board_id", "boards", ["board_id"], ["id"], ondelete="SET NULL"
        )
        batch.create_index("ix_recordings_board_id", ["board_id"], unique=False)
    conn = op.get_bind()
    empty = "CAST('{}' AS JSON)" if conn.dialect.name == "postgresql" else "'{}'"
    conn.execute(
        sa.text(
            "INSERT INTO boards (id, workspace_id, created_at, updated_at, name, sensors, "
            f"profile_id) SELECT id, workspace_id, created_at, created_at, name, {empty}, id "
            "FROM board_profiles"
        )
    )


def downgrade() -> None:
    with op.batch_alter_table("recordings") as batch:
        batch.drop_index("ix_recordings_board_id")
        batch.drop_constraint("fk_recordings_board_id", type_="foreignkey")
        batch.drop_column("board_id")
    op.drop_index("ix_boards_workspace_id", table_name="boards")
    op.drop_table("boards")
