"""`python -m voice.build`: rebuild the shipped domain language model from templates/ (~1 s).

Run it after editing templates/ (tests/voice checks the shipped model is not stale).
"""

from __future__ import annotations

import sys

from voice.sphinx import MODEL_DIR, build


def main() -> int:
    record = build(MODEL_DIR)
    print(f"voice model: {record['sentences']} sentences, {record['words']} words, {record['seconds']} s -> {MODEL_DIR}")
    if record["unpronounceable"]:
        print(f"left out (not in the pronouncing dictionary): {', '.join(record['unpronounceable'])}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
