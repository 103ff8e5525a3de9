"""Count the corpus's cases by class: ``python tests/corpus``."""

import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # cases import ``corpus``

from corpus import CLASSES, load_cases  # noqa: E402

cases = load_cases()
counts = Counter(c.kind for c in cases)
for kind, title in CLASSES.items():
    print(f"{counts[kind]:4d}  {title}")
print(f"{len(cases):4d}  in all ({sum(c.root for c in cases)} need root, "
      f"{sum(c.tier == 'bpy' for c in cases)} need bpy)")
