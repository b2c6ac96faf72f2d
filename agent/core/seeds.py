"""Stable keys for seeding random generators from names (relation ids, demonstration ids)."""

from __future__ import annotations

import hashlib


def stable_key(text: str) -> int:
    """A 64-bit integer from a string that, unlike hash(), is the same in every process and Python version."""
    return int.from_bytes(hashlib.sha256(text.encode("utf-8")).digest()[:8], "little")
