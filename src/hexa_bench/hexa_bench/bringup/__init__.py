"""Bring-up: scenarios, the suite of node processes, its launcher and its flight summary."""
