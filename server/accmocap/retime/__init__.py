"""Retiming an animation to a take acted at real speed (DESIGN.md section 2 item 6, section 5)."""
